// The commands' option tables default to what the library's options structs default to, so that a
// command, a library call and a Python call with nothing set agree (cli/command_options.h).
#include <gtest/gtest.h>

#include "analysis/core/errors.h"
#include "cli/command_options.h"

namespace ledvae {
namespace {

po::variables_map parse(const po::options_description& table, const std::vector<std::string>& args) {
  po::variables_map vm;
  po::store(po::command_line_parser(args).options(table).run(), vm);
  po::notify(vm);
  return vm;
}

TEST(CommandDefaults, RegisterDefaultsToTheLibrarysOptions) {
  const RegisterOptions cli = register_options(parse(register_option_table(), {"--model", "m", "--out", "o"}));
  const RegisterOptions lib;
  EXPECT_EQ(cli.fit.stages, lib.fit.stages);
  EXPECT_EQ(cli.fit.fit_scale, lib.fit.fit_scale);
  EXPECT_EQ(cli.noise_mm, lib.noise_mm);
  EXPECT_EQ(cli.max_distance_mm, lib.max_distance_mm);
  EXPECT_EQ(cli.fit.prior_weight, lib.fit.prior_weight);
  EXPECT_EQ(cli.fit.prior_iterations, lib.fit.prior_iterations);
  EXPECT_EQ(cli.fit.nicp.stiffness, lib.fit.nicp.stiffness);
  EXPECT_EQ(cli.fit.features, lib.fit.features);
  EXPECT_EQ(cli.feature_radii_mm, lib.feature_radii_mm);
  EXPECT_EQ(cli.feature_search_mm, lib.feature_search_mm);
  EXPECT_EQ(cli.fit.feature.smoothness, lib.fit.feature.smoothness);
  EXPECT_EQ(cli.fit.feature.temperature, lib.fit.feature.temperature);
  EXPECT_EQ(cli.fit.scan_points, lib.fit.scan_points);
  EXPECT_EQ(cli.flag_distance_mm, lib.flag_distance_mm);
  EXPECT_EQ(cli.flag_support, lib.flag_support);
  EXPECT_EQ(cli.fit_regions, lib.fit_regions);
  EXPECT_EQ(cli.skip_bad, lib.skip_bad);
  EXPECT_EQ(cli.write_posed_scans, lib.write_posed_scans);
}

TEST(CommandDefaults, EncodeDefaultsToTheLibrarysOptions) {
  const EncodeOptions cli = encode_options(parse(encode_option_table(), {"--model", "m", "--out", "o"}));
  const EncodeOptions lib;
  EXPECT_EQ(cli.codes, lib.codes);
  EXPECT_EQ(cli.align, lib.align);
  EXPECT_EQ(cli.with_sigma, lib.with_sigma);
  EXPECT_EQ(cli.skip_bad, lib.skip_bad);
  EXPECT_EQ(cli.allow_outliers, lib.allow_outliers);
  EXPECT_EQ(cli.registration.has_value(), lib.registration.has_value());
}

TEST(CommandDefaults, CompareDefaultsToTheLibrarysOptions) {
  const CompareOptions cli = compare_options(parse(compare_option_table(), {"--codes", "c", "--subjects", "s", "--group", "g"}), "");
  const CompareOptions lib;
  EXPECT_EQ(cli.permutations, lib.permutations);
  EXPECT_EQ(cli.seed, lib.seed);
  EXPECT_EQ(cli.shrinkage, lib.shrinkage);
  EXPECT_EQ(cli.adjustment, lib.adjustment);
  EXPECT_EQ(cli.covariates, lib.covariates);
  EXPECT_EQ(cli.reference, lib.reference);
  EXPECT_EQ(cli.max_unreliable_share, lib.max_unreliable_share);
  EXPECT_EQ(cli.out, lib.out);
  EXPECT_EQ(cli.force, lib.force);
  EXPECT_EQ(cli.model.has_value(), lib.model.has_value());
  EXPECT_EQ(cli.mm_per_unit, lib.mm_per_unit);
  EXPECT_EQ(cli.device, lib.device);
}

TEST(CommandDefaults, ProfileDefaultsToTheLibrarysOptions) {
  const ProfileOptions cli = profile_options(parse(profile_option_table(), {"--model", "m", "--reference", "r", "--scan", "s"}), "");
  const ProfileOptions lib;
  EXPECT_EQ(cli.align, lib.align);
  EXPECT_EQ(cli.match.size(), lib.match.size());
  EXPECT_EQ(cli.registration.has_value(), lib.registration.has_value());
  EXPECT_EQ(cli.mm_per_unit, lib.mm_per_unit);
  EXPECT_EQ(cli.allow_outliers, lib.allow_outliers);
  EXPECT_EQ(cli.out, lib.out);
  EXPECT_EQ(cli.force, lib.force);
  EXPECT_EQ(cli.device, lib.device);
}

// An option pair the command refused is refused by the library, before the model is read.
TEST(CommandDefaults, ProfileOfARegisteredScanRefusesAnAlignmentInTheLibrary) {
  ProfileOptions o = profile_options(parse(profile_option_table(), {"--model", "/nonexistent", "--reference", "r", "--scan", "s",
                                                                    "--register", "--align", "rigid"}), "");
  try {
    run_profile(o);
    FAIL() << "accepted";
  } catch (const UsageError& e) {
    EXPECT_STREQ(e.what(), "--register brings the scan into the model's frame itself; drop --align");
  }
}

}  // namespace
}  // namespace ledvae
