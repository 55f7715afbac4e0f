// The processes of a data-parallel training run (training_group.h): this one's rank among `size`, and the
// master address "HOST:PORT" where rank 0 listens for the others' rendezvous. size 1: one process, no network.
#pragma once
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

namespace ledvae {

// A rank of a data-parallel run stopped, or did not answer within the timeout: the others end with this
// (exit 6; what was kept and how to restart in the message).
class PeerLostError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TrainWorld {
  int size = 1, rank = 0;
  std::string master_host = "127.0.0.1";
  std::uint16_t master_port = 29500;
  // The rendezvous, or a collective, waiting longer than this ends the run: a rank did not start or hangs.
  double timeout_minutes = 10;
  bool distributed() const { return size > 1; }
};

// "HOST:PORT" (HOST a name, an IPv4 address or [IPv6]); UsageError naming `option` otherwise.
void parse_master_address(const std::string& text, const std::string& option, TrainWorld& world);

// The first host of a SLURM node list: "node[03-07,9],gpu1" -> "node03"; "a,b" -> "a".
std::string first_slurm_host(const std::string& node_list);

// The world a launcher describes in the environment (`lookup` returns a variable's value or nullptr):
//   size and rank: WORLD_SIZE/RANK (torchrun and most launchers), OMPI_COMM_WORLD_SIZE/RANK (Open MPI's
//   mpirun), PMI_SIZE/PMI_RANK (MPICH, Intel MPI), SLURM_NTASKS/SLURM_PROCID (srun), the first found;
//   master: MASTER_ADDR and MASTER_PORT, else under SLURM the first host of SLURM_STEP_NODELIST (or
//   SLURM_JOB_NODELIST); under mpirun without either, `mpi_master_host()` (rank 0's host name, which this
//   rank learns from rank 0 over MPI). UsageError naming the variables when none describes a world, or when
//   they are not numbers with 0 <= rank < size.
TrainWorld train_world_from_environment(const std::function<const char*(const char*)>& lookup,
                                        const std::function<std::string()>& mpi_master_host);

}  // namespace ledvae
