// Every file of the fuzzers' corpus (the seeds and every input a fuzzing run kept, findings included)
// through its target, as scripts/fuzz.sh runs them but without libFuzzer: a reader that crashes or
// throws anything but a refusal on one of them fails here.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <ostream>
#include <vector>

#include "fuzz_input.h"

namespace fs = std::filesystem;

namespace {

struct NamedTarget {
  const char* name;
  ledvae::fuzz::Target run;
};

// The target's name in test listings (instead of the struct's bytes, which hold addresses).
void PrintTo(const NamedTarget& target, std::ostream* out) { *out << target.name; }

class CorpusReplay : public testing::TestWithParam<NamedTarget> {};

TEST_P(CorpusReplay, EveryInputIsReadOrRefused) {
  const fs::path folder = fs::path(LEDVAE_FUZZ_CORPUS) / GetParam().name;
  ASSERT_TRUE(fs::is_directory(folder)) << folder;
  std::vector<fs::path> inputs;
  for (const auto& entry : fs::directory_iterator(folder))
    if (entry.is_regular_file()) inputs.push_back(entry.path());
  ASSERT_GE(inputs.size(), 3u) << folder << ": a seed corpus of at least three inputs";
  for (const fs::path& input : inputs) {
    std::ifstream in(input, std::ios::binary);
    const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    EXPECT_NO_THROW(GetParam().run(bytes.data(), bytes.size())) << input;
  }
}

INSTANTIATE_TEST_SUITE_P(Readers, CorpusReplay,
                         testing::Values(NamedTarget{"ply", ledvae::fuzz::ply}, NamedTarget{"obj", ledvae::fuzz::obj},
                                         NamedTarget{"vtk", ledvae::fuzz::vtk}, NamedTarget{"vtp", ledvae::fuzz::vtp},
                                         NamedTarget{"csv", ledvae::fuzz::csv}, NamedTarget{"npy", ledvae::fuzz::npy},
                                         NamedTarget{"codes", ledvae::fuzz::codes}, NamedTarget{"subjects", ledvae::fuzz::subjects},
                                         NamedTarget{"dosage", ledvae::fuzz::dosage}, NamedTarget{"manifest", ledvae::fuzz::manifest},
                                         NamedTarget{"stl", ledvae::fuzz::stl}, NamedTarget{"landmarks", ledvae::fuzz::landmarks},
                                         NamedTarget{"plink", ledvae::fuzz::plink}, NamedTarget{"vcf", ledvae::fuzz::vcf}),
                         [](const testing::TestParamInfo<NamedTarget>& info) { return std::string(info.param.name); });

}  // namespace
