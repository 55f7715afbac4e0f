#include "analysis/core/process_group.h"

#include <cstdint>
#include <cstdlib>
#include <stdexcept>

#ifdef LEDVAE_WITH_MPI
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace ledvae {

namespace {
ProcessGroup* g_world = nullptr;
}

bool launched_by_mpirun() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
}

bool built_with_mpi() {
#ifdef LEDVAE_WITH_MPI
  return true;
#else
  return false;
#endif
}

ProcessGroup::ProcessGroup() {
#ifdef LEDVAE_WITH_MPI
  if (launched_by_mpirun()) {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    initialised_ = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
#endif
}

ProcessGroup::~ProcessGroup() {
#ifdef LEDVAE_WITH_MPI
  if (initialised_) MPI_Finalize();
#endif
}

ProcessGroup& ProcessGroup::world() {
  static ProcessGroup group;
  g_world = &group;
  return group;
}

void ProcessGroup::abort_if_distributed(int exit_code) {
#ifdef LEDVAE_WITH_MPI
  if (g_world && g_world->initialised_ && g_world->size_ > 1) MPI_Abort(MPI_COMM_WORLD, exit_code);
#else
  (void)exit_code;
#endif
}

void ProcessGroup::send(int to, const std::string& bytes) const {
#ifdef LEDVAE_WITH_MPI
  if (!initialised_) throw std::logic_error("send without an MPI job");
  const std::uint64_t size = bytes.size();
  MPI_Send(&size, 1, MPI_UINT64_T, to, 0, MPI_COMM_WORLD);
  constexpr std::uint64_t chunk = 1u << 30;
  for (std::uint64_t at = 0; at < size; at += chunk)
    MPI_Send(bytes.data() + at, static_cast<int>(std::min(chunk, size - at)), MPI_BYTE, to, 1, MPI_COMM_WORLD);
#else
  (void)to;
  (void)bytes;
  throw std::logic_error("send without MPI");
#endif
}

std::string ProcessGroup::receive(int from) const {
#ifdef LEDVAE_WITH_MPI
  if (!initialised_) throw std::logic_error("receive without an MPI job");
  std::uint64_t size = 0;
  MPI_Recv(&size, 1, MPI_UINT64_T, from, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  std::string bytes(size, '\0');
  constexpr std::uint64_t chunk = 1u << 30;
  for (std::uint64_t at = 0; at < size; at += chunk)
    MPI_Recv(bytes.data() + at, static_cast<int>(std::min(chunk, size - at)), MPI_BYTE, from, 1, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return bytes;
#else
  (void)from;
  throw std::logic_error("receive without MPI");
#endif
}

}  // namespace ledvae
