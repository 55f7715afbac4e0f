#include "analysis/io/sumstats.h"

#include <gtest/gtest.h>

#include <cmath>

#include "analysis/core/files.h"
#include "test_support.h"

namespace ledvae {
namespace {

TEST(Sumstats, PValuesArePrintedDownToBelowTheSmallestDouble) {
  EXPECT_EQ(format_p_value(-std::log10(0.05)), "0.05");
  EXPECT_EQ(format_p_value(-std::log10(3.21e-8)), "3.21e-08");
  EXPECT_EQ(format_p_value(412 - std::log10(4.5)), "4.5e-412");
  EXPECT_EQ(format_p_value(1000), "1e-1000");
  EXPECT_EQ(format_p_value(std::nan("")), "NA");
}

TEST(Sumstats, PlainAndBgzfFilesHoldTheSameText) {
  testing::ScratchDir dir;
  const std::string line = "1\t100\trs1\tG\tA\tA\t0.25\t300\t0.1\t2.5\t5\t290\t0.03\t1.52288\n";
  for (const bool gzip : {false, true}) {
    const auto path = dir / (gzip ? "s.tsv.gz" : "s.tsv");
    SumstatsWriter w(path, gzip);
    w.write(line);
    w.close();
    EXPECT_EQ(read_sumstats_text(path), std::string(kSumstatsHeader) + line);
    const std::string bytes = read_file_bytes(path);
    if (gzip) {
      ASSERT_GE(bytes.size(), 2u);
      EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0x1f);  // the gzip magic: gzip -d reads it
      EXPECT_EQ(static_cast<unsigned char>(bytes[1]), 0x8b);
    }
  }
}

}  // namespace
}  // namespace ledvae
