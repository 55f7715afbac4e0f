#include "analysis/io/landmarks.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>

#include "analysis/core/errors.h"
#include "test_support.h"

namespace ledvae {
namespace {

std::filesystem::path write_text(const std::filesystem::path& file, const std::string& text) {
  testing::write_text(file, text);
  return file;
}

using testing::input_error_of;

TEST(Landmarks, TemplateLandmarksRoundTripAndBadRowsNameTheirLine) {
  const testing::ScratchDir dir;
  TemplateLandmarks l;
  l.names = {"pronasale", "sellion, soft"};
  l.vertices = {3, 0};
  write_template_landmarks(dir.path() / "t.csv", l);
  const TemplateLandmarks back = read_template_landmarks(dir.path() / "t.csv", 4);
  EXPECT_EQ(back.names, l.names);
  EXPECT_EQ(back.vertices, l.vertices);
  EXPECT_NE(input_error_of([&] { read_template_landmarks(dir.path() / "t.csv", 3); }).find("t.csv: line 2"), std::string::npos);
  const auto twice = write_text(dir.path() / "twice.csv", "name,vertex\na,1\nb,2\na,3\n");
  EXPECT_NE(input_error_of([&] { read_template_landmarks(twice, 10); }).find("twice.csv: line 4"), std::string::npos);
  const auto fraction = write_text(dir.path() / "fraction.csv", "name,vertex\na,1.5\n");
  EXPECT_NE(input_error_of([&] { read_template_landmarks(fraction, 10); }).find("fraction.csv: line 2"), std::string::npos);
  const auto no_column = write_text(dir.path() / "nocolumn.csv", "name,index\na,1\n");
  EXPECT_NE(input_error_of([&] { read_template_landmarks(no_column, 10); }).find("vertex"), std::string::npos);
  const auto empty = write_text(dir.path() / "empty.csv", "name,vertex\n");
  EXPECT_NE(input_error_of([&] { read_template_landmarks(empty, 10); }), "");
}

TEST(Landmarks, ScanLandmarksBySubjectOrForOneScan) {
  const testing::ScratchDir dir;
  const auto many = write_text(dir.path() / "many.csv", "subject,name,x,y,z\ns1,a,1,2,3\ns2,a,4,5,6\ns1,b,7,8,9\n");
  const auto by_subject = read_scan_landmarks(many);
  ASSERT_EQ(by_subject.size(), 2u);
  EXPECT_EQ(by_subject.at("s1").names, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(by_subject.at("s1").points.row(1), Eigen::RowVector3d(7, 8, 9));
  const auto one = write_text(dir.path() / "one.csv", "name,x,y,z\na,1,2,3\n");
  EXPECT_EQ(read_scan_landmarks(one).count(""), 1u);
  const auto repeated = write_text(dir.path() / "repeated.csv", "subject,name,x,y,z\ns1,a,1,2,3\ns2,a,1,2,3\ns1,a,1,2,3\n");
  EXPECT_NE(input_error_of([&] { read_scan_landmarks(repeated); }).find("repeated.csv: line 4"), std::string::npos);
  const auto not_a_number = write_text(dir.path() / "nan.csv", "name,x,y,z\na,1,two,3\n");
  EXPECT_NE(input_error_of([&] { read_scan_landmarks(not_a_number); }).find("nan.csv: line 2"), std::string::npos);
  ScanLandmarks written;
  written.names = {"a"};
  written.points = Eigen::RowVector3d(0.125, -2, 1e-7);
  write_scan_landmarks(dir.path() / "w.csv", "s 1", written);
  EXPECT_EQ(read_scan_landmarks(dir.path() / "w.csv").at("s 1").points, written.points);
}

TEST(Landmarks, PairsFollowTheTemplatesOrderAndSkipNamesOnlyOneSideHas) {
  TemplateLandmarks t;
  t.names = {"a", "b", "c"};
  t.vertices = {10, 20, 30};
  ScanLandmarks s;
  s.names = {"c", "x", "a"};
  s.points.resize(3, 3);
  s.points << 3, 3, 3, 9, 9, 9, 1, 1, 1;
  const LandmarkPairs p = pair_landmarks(t, s);
  EXPECT_EQ(p.names, (std::vector<std::string>{"a", "c"}));
  EXPECT_EQ(p.template_vertices, (std::vector<int>{10, 30}));
  EXPECT_EQ(p.scan_points.row(0), Eigen::RowVector3d(1, 1, 1));
  EXPECT_EQ(p.scan_points.row(1), Eigen::RowVector3d(3, 3, 3));
}

TEST(Landmarks, LjsonPointsAreNamedByTheirIbugPositionAndBadFilesNameTheFile) {
  const testing::ScratchDir dir;
  std::string points;
  for (int k = 0; k < 68; ++k) points += std::string(k ? "," : "") + "[" + std::to_string(k) + ", -1.5, 2e-3]";
  const auto face = write_text(dir.path() / "face.ljson", R"({"groups": {"LJSON": {"landmarks": {"points": [)" + points +
                                                              R"(]}, "labels": []}}, "version": 2})");
  const ScanLandmarks l = read_ljson_landmarks(face);
  ASSERT_EQ(l.names.size(), 68u);
  EXPECT_EQ(l.names.front(), "ibug1");
  EXPECT_EQ(l.names.back(), "ibug68");
  EXPECT_EQ(l.points.row(30), Eigen::RowVector3d(30, -1.5, 2e-3));
  // read_scan_landmarks reads an .ljson as one scan's landmarks.
  EXPECT_EQ(read_scan_landmarks(face).at("").points, l.points);
  const auto three = write_text(dir.path() / "three.ljson", R"({"groups": {"g": {"landmarks": {"points": [[0,0,0],[1,0,0],[0,1,0]]}}}})");
  EXPECT_EQ(read_ljson_landmarks(three).names, (std::vector<std::string>{"point1", "point2", "point3"}));
  const auto flat = write_text(dir.path() / "flat.ljson", R"({"groups": {"g": {"landmarks": {"points": [[0,0],[1,0]]}}}})");
  EXPECT_NE(input_error_of([&] { read_ljson_landmarks(flat); }).find("flat.ljson: landmark 1 is not a 3D point"), std::string::npos);
  const auto broken = write_text(dir.path() / "broken.ljson", "{\"groups\": ");
  EXPECT_NE(input_error_of([&] { read_ljson_landmarks(broken); }).find("broken.ljson: not JSON"), std::string::npos);
  const auto none = write_text(dir.path() / "none.ljson", R"({"groups": {}})");
  EXPECT_NE(input_error_of([&] { read_ljson_landmarks(none); }).find("none.ljson: no landmarks"), std::string::npos);
}

TEST(Landmarks, IbugGroupsFollowTheSixtyEightPointScheme) {
  EXPECT_EQ(ibug_landmark_group("ibug1"), "jaw");
  EXPECT_EQ(ibug_landmark_group("ibug17"), "jaw");
  EXPECT_EQ(ibug_landmark_group("ibug18"), "brows");
  EXPECT_EQ(ibug_landmark_group("ibug27"), "brows");
  EXPECT_EQ(ibug_landmark_group("ibug28"), "nose");
  EXPECT_EQ(ibug_landmark_group("ibug36"), "nose");
  EXPECT_EQ(ibug_landmark_group("ibug37"), "eyes");
  EXPECT_EQ(ibug_landmark_group("ibug48"), "eyes");
  EXPECT_EQ(ibug_landmark_group("ibug49"), "mouth");
  EXPECT_EQ(ibug_landmark_group("ibug68"), "mouth");
  for (const char* other : {"ibug0", "ibug69", "ibug07", "ibug", "ibug3x", "pronasale", "IBUG30"}) EXPECT_EQ(ibug_landmark_group(other), "other") << other;
}

}  // namespace
}  // namespace ledvae
