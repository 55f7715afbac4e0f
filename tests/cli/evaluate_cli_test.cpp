// evaluate --samples DIR --reference DIR: two folders of meshes scored against each other.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "analysis/io/mesh_io.h"
#include "test_support.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;

void write_folder(const fs::path& folder, int n, double scale_low, double step, const Eigen::RowVector3d& shift = Eigen::RowVector3d::Zero()) {
  fs::create_directories(folder);
  for (int i = 0; i < n; ++i) {
    Mesh m = testing::octahedron_sphere(scale_low + step * i, shift, 2);
    write_ply(folder / ("m" + std::to_string(i) + ".ply"), m);
  }
}

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

TEST(EvaluateCli, IdenticalFoldersScoreMmdZeroAndFullCoverage) {
  testing::ScratchDir dir;
  write_folder(dir / "a", 6, 1.0, 0.1);
  const auto r = testing::run_ledvae("evaluate --samples " + (dir / "a").string() + " --reference " + (dir / "a").string() +
                                     " --points all --mm-per-unit 1000 --json " + (dir / "s.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = read_json(dir / "s.json");
  EXPECT_EQ(j.at("mmd_cd").get<double>(), 0.0);
  EXPECT_EQ(j.at("coverage").get<double>(), 1.0);
  EXPECT_NEAR(j.at("jsd").get<double>(), 0.0, 1e-12);
  EXPECT_EQ(j.at("points"), "all");
  EXPECT_EQ(j.at("chamfer_unit"), "mm^2");
}

TEST(EvaluateCli, SeparatedFoldersAreToldApart) {
  testing::ScratchDir dir;
  write_folder(dir / "a", 6, 1.0, 0.1);
  write_folder(dir / "b", 6, 1.0, 0.1, {5, 0, 0});
  const auto r = testing::run_ledvae("evaluate --samples " + (dir / "b").string() + " --reference " + (dir / "a").string() +
                                     " --points 500 --json " + (dir / "s.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = read_json(dir / "s.json");
  EXPECT_EQ(j.at("one_nna").get<double>(), 1.0);
  EXPECT_EQ(j.at("one_nna_delta_percent").get<double>(), 50.0);
  EXPECT_GT(j.at("mmd_cd").get<double>(), 2 * 3.0 * 3.0);  // the facing sides are at least 5 - 2 x 1.5 apart
}

TEST(EvaluateCli, BadPointsAndMixedTopologiesAreRefused) {
  testing::ScratchDir dir;
  write_folder(dir / "a", 3, 1.0, 0.1);
  fs::create_directories(dir / "b");
  write_ply(dir / "b" / "x.ply", testing::octahedron_sphere(1.0, Eigen::RowVector3d::Zero(), 1));
  write_ply(dir / "b" / "y.ply", testing::octahedron_sphere(1.0, Eigen::RowVector3d::Zero(), 1));
  const std::string folders = " --samples " + (dir / "b").string() + " --reference " + (dir / "a").string();
  EXPECT_EQ(testing::run_ledvae("evaluate" + folders + " --points 0").exit_code, 2);
  EXPECT_EQ(testing::run_ledvae("evaluate" + folders + " --points 12x").exit_code, 2);
  EXPECT_EQ(testing::run_ledvae("evaluate --samples " + (dir / "a").string()).exit_code, 2);
  const auto mixed = testing::run_ledvae("evaluate" + folders);
  EXPECT_EQ(mixed.exit_code, 2) << mixed.output;
  EXPECT_NE(mixed.output.find("one template's correspondence"), std::string::npos) << mixed.output;
}

}  // namespace
}  // namespace ledvae
