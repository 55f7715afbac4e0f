#include "encoder/train_world.h"

#include <cctype>

#include "analysis/core/errors.h"

namespace ledvae {

namespace {

bool parse_non_negative(const std::string& text, long long& value) {
  if (text.empty() || text.size() > 9) return false;
  for (char c : text)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  value = std::stoll(text);
  return true;
}

}  // namespace

void parse_master_address(const std::string& text, const std::string& option, TrainWorld& world) {
  const size_t colon = text.rfind(':');
  long long port = 0;
  std::string host = colon == std::string::npos ? "" : text.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  if (host.empty() || !parse_non_negative(text.substr(colon + 1), port) || port < 1 || port > 65535)
    throw UsageError(option + ": expected HOST:PORT (e.g. node01:29500 or 10.0.0.1:29500), got \"" + text + "\"");
  world.master_host = host;
  world.master_port = static_cast<std::uint16_t>(port);
}

std::string first_slurm_host(const std::string& node_list) {
  const size_t comma = node_list.find(','), bracket = node_list.find('[');
  if (bracket == std::string::npos || (comma != std::string::npos && comma < bracket)) return node_list.substr(0, comma);
  const std::string prefix = node_list.substr(0, bracket);
  const size_t end = node_list.find_first_of(",-]", bracket + 1);
  return prefix + node_list.substr(bracket + 1, end == std::string::npos ? std::string::npos : end - bracket - 1);
}

TrainWorld train_world_from_environment(const std::function<const char*(const char*)>& lookup,
                                        const std::function<std::string()>& mpi_master_host) {
  static const char* const kPairs[][2] = {
      {"WORLD_SIZE", "RANK"}, {"OMPI_COMM_WORLD_SIZE", "OMPI_COMM_WORLD_RANK"}, {"PMI_SIZE", "PMI_RANK"}, {"SLURM_NTASKS", "SLURM_PROCID"}};
  TrainWorld world;
  const char* const* found = nullptr;
  for (const auto& pair : kPairs)
    if (lookup(pair[0]) && lookup(pair[1])) {
      found = pair;
      break;
    }
  if (!found)
    throw UsageError("--distributed: no launcher's world in the environment (WORLD_SIZE and RANK, OMPI_COMM_WORLD_SIZE and "
                     "OMPI_COMM_WORLD_RANK, PMI_SIZE and PMI_RANK, or SLURM_NTASKS and SLURM_PROCID); start it with mpirun or "
                     "srun, or give --world-size, --rank and --master");
  long long size = 0, rank = 0;
  if (!parse_non_negative(lookup(found[0]), size) || !parse_non_negative(lookup(found[1]), rank) || size < 1 || rank >= size)
    throw UsageError(std::string("--distributed: ") + found[0] + "=" + lookup(found[0]) + " and " + found[1] + "=" + lookup(found[1]) +
                     " are not a world size and a rank below it");
  world.size = static_cast<int>(size);
  world.rank = static_cast<int>(rank);
  const char* port = lookup("MASTER_PORT");
  if (const char* address = lookup("MASTER_ADDR")) {
    parse_master_address(std::string(address) + ":" + (port ? port : "29500"), "MASTER_ADDR and MASTER_PORT", world);
  } else if (const char* nodes = lookup("SLURM_STEP_NODELIST") ? lookup("SLURM_STEP_NODELIST") : lookup("SLURM_JOB_NODELIST")) {
    parse_master_address(first_slurm_host(nodes) + ":" + (port ? port : "29500"), "SLURM_STEP_NODELIST and MASTER_PORT", world);
  } else if (world.size > 1) {
    parse_master_address(mpi_master_host() + ":" + (port ? port : "29500"), "rank 0's host name and MASTER_PORT", world);
  }
  return world;
}

}  // namespace ledvae
