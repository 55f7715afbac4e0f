// The processes of one run: the ranks of an mpirun job when the program was started by mpirun and
// built with MPI (LEDVAE_MPI), otherwise this process alone, without touching MPI at all. Messages are
// byte strings between two ranks, in order; a wait for one ends with Interrupted on SIGINT or SIGTERM
// (`where` is added to its message).
#pragma once
#include <string>

namespace ledvae {

class ProcessGroup {
 public:
  // Initialises MPI on first use when started by mpirun (OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK
  // set); finalised at exit.
  static ProcessGroup& world();
  // After an error on one rank: ends every rank of a running MPI job with `exit_code` (no-op otherwise).
  static void abort_if_distributed(int exit_code);
  // Whether this process is one rank of an mpirun job of several.
  static bool in_distributed_job();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool distributed() const { return size_ > 1; }
  void send(int to, const std::string& bytes, const std::string& where = "") const;
  std::string receive(int from, const std::string& where = "") const;

  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;
  ~ProcessGroup();

 private:
  ProcessGroup();
  int rank_ = 0, size_ = 1;
  bool initialised_ = false;
};

bool launched_by_mpirun();
bool built_with_mpi();

}  // namespace ledvae
