#include "analysis/core/process_group.h"

#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <thread>

#include "analysis/core/interruption.h"

#ifdef LEDVAE_WITH_MPI
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace ledvae {

namespace {
ProcessGroup* g_world = nullptr;

#ifdef LEDVAE_WITH_MPI
// Completes a request by polling, so that a SIGTERM stops the wait: mpirun ends the other ranks with
// SIGTERM (and SIGKILL soon after) when one fails, and a rank blocked in MPI_Recv or MPI_Send would
// never unwind, leaving its staged output behind.
void wait_interruptibly(MPI_Request& request, const std::string& waiting_for) {
  int done = 0;
  for (;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    throw_if_interrupted(waiting_for);
    std::this_thread::yield();
  }
}

void send_interruptibly(const void* data, int count, MPI_Datatype type, int to, int tag, const std::string& where) {
  MPI_Request request;
  MPI_Isend(data, count, type, to, tag, MPI_COMM_WORLD, &request);
  wait_interruptibly(request, "while sending to rank " + std::to_string(to) + where);
}

void receive_interruptibly(void* data, int count, MPI_Datatype type, int from, int tag, const std::string& where) {
  MPI_Request request;
  MPI_Irecv(data, count, type, from, tag, MPI_COMM_WORLD, &request);
  wait_interruptibly(request, "while waiting for rank " + std::to_string(from) + where);
}
#endif
}  // namespace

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

bool ProcessGroup::in_distributed_job() { return g_world && g_world->distributed(); }

void ProcessGroup::send(int to, const std::string& bytes, const std::string& where) const {
#ifdef LEDVAE_WITH_MPI
  if (!initialised_) throw std::logic_error("send without an MPI job");
  const std::uint64_t size = bytes.size();
  send_interruptibly(&size, 1, MPI_UINT64_T, to, 0, where);
  constexpr std::uint64_t chunk = 1u << 30;
  for (std::uint64_t at = 0; at < size; at += chunk)
    send_interruptibly(bytes.data() + at, static_cast<int>(std::min(chunk, size - at)), MPI_BYTE, to, 1, where);
#else
  (void)to;
  (void)bytes;
  (void)where;
  throw std::logic_error("send without MPI");
#endif
}

std::string ProcessGroup::receive(int from, const std::string& where) const {
#ifdef LEDVAE_WITH_MPI
  if (!initialised_) throw std::logic_error("receive without an MPI job");
  std::uint64_t size = 0;
  receive_interruptibly(&size, 1, MPI_UINT64_T, from, 0, where);
  std::string bytes(size, '\0');
  constexpr std::uint64_t chunk = 1u << 30;
  for (std::uint64_t at = 0; at < size; at += chunk)
    receive_interruptibly(bytes.data() + at, static_cast<int>(std::min(chunk, size - at)), MPI_BYTE, from, 1, where);
  return bytes;
#else
  (void)from;
  (void)where;
  throw std::logic_error("receive without MPI");
#endif
}

}  // namespace ledvae
