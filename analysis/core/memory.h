// What a run may hold and has held: the address-space limit (ulimit -v, RLIMIT_AS) and this process's
// peak resident memory; and the recognition of a failed allocation, so that it reads as a resource fault.
#pragma once
#include <cstdint>
#include <optional>
#include <string>

namespace ledvae {

// RLIMIT_AS in bytes, or nothing when unlimited.
std::optional<std::uint64_t> address_space_limit_bytes();
// This process's peak resident set size so far (getrusage), in bytes.
std::uint64_t peak_resident_bytes();
// "1.5 GiB", "632 MiB", "12 KiB".
std::string format_bytes(std::uint64_t bytes);

// Whether an exception's message is an allocator's refusal: std::bad_alloc's, or LibTorch's
// "DefaultCPUAllocator: can't allocate memory: you tried to allocate N bytes". `requested` gets N when
// the message says it.
bool is_allocation_failure(const std::string& message, std::uint64_t* requested = nullptr);

// The user's one-line explanation of an allocation that failed (requested: 0 when unknown): how much
// was asked for, the peak so far, the address-space limit if any, and what to do.
std::string out_of_memory_message(std::uint64_t requested);

}  // namespace ledvae
