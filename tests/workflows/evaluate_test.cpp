// `ledvae evaluate` on the trained phantom model: units, shares, MIG and DCI.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <Eigen/Geometry>
#include <cmath>
#include <csignal>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>

#include "analysis/geometry/alignment.h"
#include "analysis/io/codes.h"
#include "analysis/io/csv.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/eigenprojection_codes.h"
#include "analysis/shape/model_directory.h"
#include "encoder/model_config.h"
#include "encoder/network.h"
#include "encoder/tiny_model.h"
#include "phantom_model.h"
#include "encoder/trained_model.h"
#include "encoder/training_step.h"
#include "analysis/core/parallel.h"
#include "encoder/torch_io.h"
#include "encoder/trainer.h"
#include "test_support.h"
#include "workflows/evaluate.h"
#include "workflows/populations.h"
#include "workflows/prepare.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::run_ledvae;
using testing::TinyModel;

// The paper's evaluation: a unit scales every distance by itself (Chamfer by its square) and leaves
// the shares alone; the authors' protocol stays in raw units; the factors give MIG and DCI in [0, 1].
TEST_F(TinyModel, EvaluationReportsMillimetresWhenTheUnitIsKnown) {
  EvaluateOptions e;
  e.model_dir = model();
  e.diversity_pairs = 300;
  e.specificity_samples = 20;
  e.generation = true;
  e.generation_options.points = 256;
  e.generation_options.progress = false;
  e.factors = dir_->path() / "pop" / "factors.csv";
  const EvaluateResult units = run_evaluate(e);
  e.mm_per_unit = 7.0;
  const EvaluateResult mm = run_evaluate(e);
  EXPECT_EQ(units.unit, "units");
  EXPECT_EQ(mm.unit, "mm");
  for (auto [a, b] : {std::pair{units.reconstruction_error, mm.reconstruction_error}, {units.reconstruction_max, mm.reconstruction_max},
                      {units.diversity, mm.diversity}, {units.train_diversity, mm.train_diversity}, {units.specificity, mm.specificity}})
    EXPECT_NEAR(b, 7 * a, 1e-9 * b);
  EXPECT_NEAR(mm.generation->mmd, 49 * units.generation->mmd, 1e-5 * mm.generation->mmd);
  EXPECT_EQ(mm.generation->coverage, units.generation->coverage);
  EXPECT_LE(units.reconstruction_median, units.reconstruction_max);
  EXPECT_GT(units.diversity, 0);
  EXPECT_GT(units.specificity, 0);
  ASSERT_TRUE(units.disentanglement);
  for (double score : {units.disentanglement->mig, units.disentanglement->dci_disentanglement, units.disentanglement->region_completeness}) {
    EXPECT_GE(score, 0);
    EXPECT_LE(score, 1);
  }
  e.generation_options.reference_protocol = true;
  const EvaluateResult code = run_evaluate(e);
  e.mm_per_unit.reset();
  EXPECT_NEAR(code.generation->mmd, run_evaluate(e).generation->mmd, 1e-12);
  EXPECT_EQ(code.generation->chamfer_unit, "units^2");
}

}  // namespace
}  // namespace ledvae
