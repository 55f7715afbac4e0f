// What one block of variants contributes to `study associate` (its summary-statistics lines, -log10 p,
// candidates), and its wire format between MPI processes: plain bytes, lengths as uint64, host order.
#pragma once
#include <string>
#include <vector>

#include "analysis/stats/gwas_summary.h"
#include "studies/associate_study.h"
#include "studies/gwas_figures.h"

namespace ledvae {

// A candidate for the lead table and the top list.
struct BlockHit {
  int test = 0;
  Association a;
};

// What one block contributes: per test its summary-statistics lines and -log10 p of its tested
// variants; the hits below the suggestive threshold, and the block's 20 strongest region tests.
struct BlockOutput {
  std::vector<std::string> text;
  std::vector<std::vector<double>> minus_log10_p;
  std::vector<BlockHit> hits, strongest;
  std::vector<ManhattanPoint> omnibus_points;
  VariantCounts counts;
};

// The block as bytes and back; deserialise_block throws std::runtime_error on a truncated message.
std::string serialise_block(const BlockOutput& block);
BlockOutput deserialise_block(const std::string& bytes);

}  // namespace ledvae
