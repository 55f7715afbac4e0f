// The world of a data-parallel run as the options and the launchers describe it (train_world.h).
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "analysis/core/errors.h"
#include "encoder/train_world.h"

namespace ledvae {
namespace {

std::function<const char*(const char*)> environment(const std::map<std::string, std::string>& variables) {
  return [variables](const char* name) -> const char* {
    const auto it = variables.find(name);
    return it == variables.end() ? nullptr : it->second.c_str();
  };
}

std::string no_mpi() { throw UsageError("no MPI here"); }

TEST(TrainWorld, MasterAddressIsHostColonPort) {
  TrainWorld w;
  parse_master_address("node01:29612", "--master", w);
  EXPECT_EQ(w.master_host, "node01");
  EXPECT_EQ(w.master_port, 29612);
  parse_master_address("[fe80::1]:1024", "--master", w);
  EXPECT_EQ(w.master_host, "fe80::1");
  for (const char* bad : {"node01", "node01:", ":29500", "node01:0", "node01:65536", "node01:29x00", "node01:-1"})
    EXPECT_THROW(parse_master_address(bad, "--master", w), UsageError) << bad;
}

TEST(TrainWorld, FirstHostOfASlurmNodeList) {
  EXPECT_EQ(first_slurm_host("node[03-07,9],gpu1"), "node03");
  EXPECT_EQ(first_slurm_host("node[12,14]"), "node12");
  EXPECT_EQ(first_slurm_host("a01,b[1-2]"), "a01");
  EXPECT_EQ(first_slurm_host("single"), "single");
}

TEST(TrainWorld, LaunchersDescribeTheWorldInTheEnvironment) {
  // Open MPI's mpirun with MASTER_ADDR given
  TrainWorld w = train_world_from_environment(
      environment({{"OMPI_COMM_WORLD_SIZE", "4"}, {"OMPI_COMM_WORLD_RANK", "3"}, {"MASTER_ADDR", "10.0.0.7"}}), no_mpi);
  EXPECT_EQ(w.size, 4);
  EXPECT_EQ(w.rank, 3);
  EXPECT_EQ(w.master_host, "10.0.0.7");
  EXPECT_EQ(w.master_port, 29500);
  // srun: the node list's first host, MASTER_PORT honoured
  w = train_world_from_environment(
      environment({{"SLURM_NTASKS", "8"}, {"SLURM_PROCID", "5"}, {"SLURM_JOB_NODELIST", "cn[101-104]"}, {"MASTER_PORT", "40000"}}), no_mpi);
  EXPECT_EQ(w.size, 8);
  EXPECT_EQ(w.rank, 5);
  EXPECT_EQ(w.master_host, "cn101");
  EXPECT_EQ(w.master_port, 40000);
  // torchrun's variables come first when several launchers' are set (srun starting torchrun)
  w = train_world_from_environment(environment({{"WORLD_SIZE", "2"}, {"RANK", "1"}, {"SLURM_NTASKS", "1"}, {"SLURM_PROCID", "0"},
                                                {"MASTER_ADDR", "h"}, {"MASTER_PORT", "1234"}}),
                                   no_mpi);
  EXPECT_EQ(w.size, 2);
  EXPECT_EQ(w.rank, 1);
  // mpirun without MASTER_ADDR: rank 0's host name over MPI
  w = train_world_from_environment(environment({{"PMI_SIZE", "2"}, {"PMI_RANK", "0"}}), [] { return std::string("head"); });
  EXPECT_EQ(w.master_host, "head");
  // none, or not a world
  EXPECT_THROW(train_world_from_environment(environment({}), no_mpi), UsageError);
  EXPECT_THROW(train_world_from_environment(environment({{"WORLD_SIZE", "2"}, {"RANK", "2"}, {"MASTER_ADDR", "h"}}), no_mpi), UsageError);
  EXPECT_THROW(train_world_from_environment(environment({{"WORLD_SIZE", "two"}, {"RANK", "0"}, {"MASTER_ADDR", "h"}}), no_mpi), UsageError);
  EXPECT_THROW(train_world_from_environment(environment({{"PMI_SIZE", "2"}, {"PMI_RANK", "1"}}), no_mpi), UsageError);
}

}  // namespace
}  // namespace ledvae
