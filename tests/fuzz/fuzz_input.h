// Fuzz targets: each feeds one reader of user files with arbitrary bytes and lets through only its
// refusals (InputError). Anything else — another exception, a crash, a sanitizer report — is a finding.
// Built as libFuzzer executables by scripts/fuzz.sh and replayed over tests/fuzz/corpus/ by the tests.
#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "analysis/core/errors.h"

namespace ledvae::fuzz {

// The bytes as a file `name` in a folder of this process's own (readers take paths); removed on destruction.
class InputFile {
 public:
  InputFile(const std::uint8_t* data, std::size_t size, const std::string& name);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

template <class Read>
int only_refusals(Read&& read) {
  try {
    read();
  } catch (const InputError&) {
    // the reader refused bad input, naming it: what it should do
  }
  return 0;
}

// The targets; each is tests/fuzz/<name>_fuzzer.cpp with its seed corpus in tests/fuzz/corpus/<name>/.
int ply(const std::uint8_t* data, std::size_t size);
int obj(const std::uint8_t* data, std::size_t size);
int vtk(const std::uint8_t* data, std::size_t size);
int vtp(const std::uint8_t* data, std::size_t size);
int csv(const std::uint8_t* data, std::size_t size);
int npy(const std::uint8_t* data, std::size_t size);
int codes(const std::uint8_t* data, std::size_t size);
int subjects(const std::uint8_t* data, std::size_t size);
int dosage(const std::uint8_t* data, std::size_t size);
int manifest(const std::uint8_t* data, std::size_t size);
int stl(const std::uint8_t* data, std::size_t size);
int landmarks(const std::uint8_t* data, std::size_t size);
int plink(const std::uint8_t* data, std::size_t size);
int vcf(const std::uint8_t* data, std::size_t size);
using Target = int (*)(const std::uint8_t*, std::size_t);

}  // namespace ledvae::fuzz

// Defines target `name` and, in a libFuzzer build, the entry point calling it.
#ifdef LEDVAE_LIBFUZZER
#define LEDVAE_FUZZ_TARGET(name)                                                         \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {   \
    return ledvae::fuzz::name(data, size);                                               \
  }                                                                                      \
  int ledvae::fuzz::name(const std::uint8_t* data, std::size_t size)
#else
#define LEDVAE_FUZZ_TARGET(name) int ledvae::fuzz::name(const std::uint8_t* data, std::size_t size)
#endif
