#include "analysis/shape/model_directory.h"

#include <gtest/gtest.h>

#include "analysis/core/errors.h"
#include "analysis/io/npy.h"
#include "analysis/synthetic/phantom.h"
#include "test_support.h"
#include "workflows/populations.h"
#include "workflows/prepare.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;

fs::path prepare_phantom(const testing::ScratchDir& dir, SignedDistance variant) {
  write_phantom(dir / "ph", 1300, true);
  TemplateOptions palette;
  palette.palette = dir / "ph" / "palette.csv";
  SynthOptions population;
  population.subjects = 30;
  population.factors_per_region = 3;
  write_synthetic_population(load_template(dir / "ph" / "phantom.ply", palette), population, dir / "pop", true, 2);
  PrepareOptions p;
  p.template_file = dir / "ph" / "phantom.ply";
  p.template_options = palette;
  p.subjects_csv = dir / "pop" / "subjects.csv";
  p.selection.kappa = 3;
  p.eigen_k = 6;
  p.sampling = {4, 4};
  p.signed_distance = variant;
  p.out = dir / "model";
  p.force = true;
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

}  // namespace
}  // namespace ledvae
