#include "analysis/shape/model_directory.h"

#include <gtest/gtest.h>

#include "analysis/core/errors.h"
#include "analysis/io/npy.h"
#include "analysis/synthetic/phantom.h"
#include "phantom_model.h"
#include "test_support.h"
#include "workflows/populations.h"
#include "workflows/prepare.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;

fs::path prepare_phantom(const testing::ScratchDir& dir, SignedDistance variant) {
  SynthOptions population;
  population.subjects = 30;
  population.factors_per_region = 3;
  PrepareOptions p = testing::phantom_prepare_options(testing::write_phantom_population(dir.path(), 1300, population), dir / "model");
  p.selection.kappa = 3;
  p.eigen_k = 6;
  p.sampling = {4, 4};
  p.signed_distance = variant;
  prepare_model(p);
  return p.out;
}

// The field and each component's channel survive the round trip; a format-1 model (before the
// field was a choice) reads as the paper's field with every component on channel 0.
TEST(ModelDirectory, SignedDistanceAndChannelsRoundTripAndFormatOneReadsAsNorm) {
  testing::ScratchDir dir;
  const ModelDirectory model(prepare_phantom(dir, SignedDistance::Xyz));
  const PreparedModel xyz = read_prepared_model(model);
  EXPECT_EQ(xyz.signed_distance, SignedDistance::Xyz);
  nlohmann::json manifest = model.read_manifest();
  EXPECT_EQ(manifest["parameters"]["signed_distance"], "xyz");
  EXPECT_EQ(manifest["format_version"], kModelFormatVersion);
  bool off_channel_zero = false;
  for (size_t r = 0; r < xyz.local_bases.size(); ++r) {
    EXPECT_EQ(manifest["regions"][r]["field_channels"].get<std::vector<int>>(), xyz.local_bases[r].channels);
    for (int c : xyz.local_bases[r].channels) off_channel_zero |= c != 0;
  }
  EXPECT_TRUE(off_channel_zero);  // a synth population moves every coordinate

  manifest["parameters"].erase("signed_distance");
  manifest["format_version"] = 1;
  model.write_manifest(manifest);
  const PreparedModel old = read_prepared_model(model);
  EXPECT_EQ(old.signed_distance, SignedDistance::Norm);
  for (const LocalEigenbasis& b : old.local_bases) EXPECT_EQ(b.channels, std::vector<int>(b.selected.size(), 0));

  manifest["parameters"]["signed_distance"] = "xyz";
  model.write_manifest(manifest);
  const fs::path channels = model.local_basis_folder(xyz.region_names[0]) / "channels.npy";
  const std::vector<std::int64_t> bad = {0, 3, 1};
  write_npy<std::int64_t>(channels, bad.data(), {3});
  try {
    read_prepared_model(model);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("channels.npy does not match"), std::string::npos) << e.what();
  }
  manifest["parameters"]["signed_distance"] = "sideways";
  model.write_manifest(manifest);
  EXPECT_THROW(read_prepared_model(model), InputError);
}

// What model.json names and what the arrays index are checked before anything is built from them:
// a region name that leaves the directory, a spiral index past its level, an up-sampling entry outside
// its matrix — each an InputError naming the file, never an out-of-bounds read.
TEST(ModelDirectory, NamesAndIndicesThatLeaveTheirRangeAreRefused) {
  testing::ScratchDir dir;
  const ModelDirectory model(prepare_phantom(dir, SignedDistance::Xyz));
  const nlohmann::json good = model.read_manifest();
  auto refused_naming = [&](const std::string& needle) {
    try {
      read_prepared_model(model);
    } catch (const InputError& e) {
      return std::string(e.what()).find(needle) != std::string::npos ? std::string() : std::string(e.what());
    }
    return std::string("accepted");
  };
  nlohmann::json outside = good;
  outside["regions"][0]["name"] = "../../etc";
  model.write_manifest(outside);
  EXPECT_EQ(refused_naming("is not a file name inside the model directory"), "");
  nlohmann::json typed = good;
  typed["hierarchy"]["levels"] = "2";
  model.write_manifest(typed);
  EXPECT_EQ(refused_naming("hierarchy.levels"), "");
  typed["hierarchy"]["levels"] = 2;
  typed["format_version"] = "2";
  model.write_manifest(typed);
  EXPECT_THROW(model.read_manifest(), InputError);  // was a JSON type error: exit 1, no file named
  model.write_manifest(good);
  ASSERT_NO_THROW(read_prepared_model(model));

  const fs::path spirals = model.hierarchy_folder() / "spirals_1.npy";
  Eigen::MatrixXd s = read_npy_matrix(spirals);
  const Eigen::MatrixXd kept = s;
  s(0, 1) = static_cast<double>(s.rows());  // one past the level's last vertex
  write_npy_matrix<std::int64_t>(spirals, s);
  EXPECT_EQ(refused_naming("spirals_1.npy"), "");
  write_npy_matrix<std::int64_t>(spirals, kept);

  const fs::path up = model.hierarchy_folder() / "up_0_indices.npy";
  std::vector<std::int64_t> indices = read_npy_integers(up);
  const std::vector<std::int64_t> original = indices;
  indices[1] = 1 << 30;  // a column far outside the coarser level
  write_npy(up, indices.data(), {static_cast<std::int64_t>(indices.size() / 2), 2});
  EXPECT_EQ(refused_naming("up_0_indices.npy"), "");
  write_npy(up, original.data(), {static_cast<std::int64_t>(original.size() / 2), 2});
  EXPECT_NO_THROW(read_prepared_model(model));
}

}  // namespace
}  // namespace ledvae
