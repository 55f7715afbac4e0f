#include "analysis/shape/dataset.h"

#include <gtest/gtest.h>

#include "analysis/shape/coordinate_cache.h"
#include "analysis/core/errors.h"
#include "analysis/io/mesh_io.h"
#include "analysis/io/npy.h"
#include "test_support.h"

namespace ledvae {
namespace {

using testing::ScratchDir;

TEST(Split, ReferenceRuleOnTenThousandMeshes) {
  const auto parts = assign_split(10000, SplitPercentages{});
  int counts[3] = {0, 0, 0};
  for (auto p : parts) ++counts[static_cast<int>(p)];
  EXPECT_EQ(counts[0], 8900);
  EXPECT_EQ(counts[1], 500);
  EXPECT_EQ(counts[2], 600);
  EXPECT_EQ(parts[0], SplitPart::Test);
  EXPECT_EQ(parts[5], SplitPart::Test);
  EXPECT_EQ(parts[6], SplitPart::Val);
  EXPECT_EQ(parts[10], SplitPart::Val);
  EXPECT_EQ(parts[11], SplitPart::Train);
  EXPECT_EQ(parts[105], SplitPart::Test);
  const auto s = parse_split("80/10/10");
  EXPECT_EQ(s.train, 80);
  EXPECT_THROW(parse_split("90/5/6"), UsageError);
  EXPECT_THROW(parse_split("a/b/c"), UsageError);
}

Mesh triangle(double shift) {
  Mesh m;
  m.V.resize(3, 3);
  m.V << 0, 0, shift, 1, 0, 2 * shift, 0, 1, 0;
  m.F.resize(1, 3);
  m.F << 0, 1, 2;
  return m;
}

TEST(Dataset, FolderIsListedRecursivelyAndSortedAsStrings) {
  ScratchDir dir;
  std::filesystem::create_directories(dir / "b");
  for (const char* name : {"10.ply", "9.ply", "b/1.obj", "a.txt", ".hidden.ply"}) testing::write_text(dir / name, "x");
  const Dataset d = list_mesh_folder(dir.path());
  ASSERT_EQ(d.entries.size(), 3u);
  EXPECT_EQ(d.entries[0].relative, "10.ply");
  EXPECT_EQ(d.entries[1].relative, "9.ply");
  EXPECT_EQ(d.entries[2].relative, "b/1.obj");
  EXPECT_EQ(d.entries[2].subject, "b/1");
  std::filesystem::create_directories(dir / "empty");
  EXPECT_THROW(list_mesh_folder(dir / "empty"), InputError);
  EXPECT_THROW(list_mesh_folder(dir / "missing"), InputError);
}

// A folder of links to scans kept elsewhere (a data store): each link is listed under its own name.
// fs::relative resolved them, giving ids like "../store/a" under which register wrote its meshes out of
// its output folder, over the scans.
TEST(Dataset, ALinkedFileIsListedUnderTheLinksOwnName) {
  ScratchDir dir;
  std::filesystem::create_directories(dir / "store");
  std::filesystem::create_directories(dir / "links");
  testing::write_text(dir / "store" / "a.ply", "x");
  std::filesystem::create_symlink(dir / "store" / "a.ply", dir / "links" / "visit1.ply");
  const Dataset d = list_mesh_folder(dir / "links");
  ASSERT_EQ(d.entries.size(), 1u);
  EXPECT_EQ(d.entries[0].subject, "visit1");
  EXPECT_EQ(d.entries[0].relative, "visit1.ply");
  EXPECT_EQ(d.entries[0].file, dir / "links" / "visit1.ply");
  // A subjects CSV cannot give ids that lead out of a folder either.
  testing::write_text(dir / "out.csv", "subject,file\n../../etc/x,store/a.ply\n");
  try {
    read_subjects_csv(dir / "out.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2: subject id '../../etc/x' is a path out of the folder"), std::string::npos) << e.what();
  }
  testing::write_text(dir / "absolute.csv", "subject,file\n/tmp/x,store/a.ply\n");
  EXPECT_THROW(read_subjects_csv(dir / "absolute.csv"), InputError);
}

TEST(Dataset, SubjectsCsvErrorsNameTheLine) {
  ScratchDir dir;
  testing::write_text(dir / "m.ply", "x");
  testing::write_text(dir / "ok.csv", "subject,file,age\ns1,m.ply,30\n\"s,2\",m.ply,31\n");
  const Dataset d = read_subjects_csv(dir / "ok.csv");
  ASSERT_EQ(d.entries.size(), 2u);
  EXPECT_EQ(d.entries[1].subject, "s,2");
  testing::write_text(dir / "dup.csv", "subject,file\ns1,m.ply\ns1,m.ply\n");
  try {
    read_subjects_csv(dir / "dup.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3: subject 's1' appears twice"), std::string::npos) << e.what();
  }
  testing::write_text(dir / "missing.csv", "subject,file\ns1,nope.ply\n");
  EXPECT_THROW(read_subjects_csv(dir / "missing.csv"), InputError);
  testing::write_text(dir / "nocol.csv", "id,file\ns1,m.ply\n");
  EXPECT_THROW(read_subjects_csv(dir / "nocol.csv"), InputError);
}

TEST(CoordinateCache, StreamingStatisticsMatchTwoPassValues) {
  ScratchDir dir;
  Dataset d;
  const double shifts[] = {0.0, 1.0, 3.0, 4.0, 10.0};
  for (int i = 0; i < 5; ++i) {
    write_ply(dir / (std::to_string(i) + ".ply"), triangle(shifts[i]));
    d.entries.push_back({std::to_string(i), dir / (std::to_string(i) + ".ply"), std::to_string(i) + ".ply"});
  }
  // The last mesh is left out of the statistics (as a test-split mesh would be).
  const VertexStatistics s = build_coordinate_cache(d, 3, {1, 1, 1, 1, 0}, dir / "c.npy", 2);
  EXPECT_EQ(s.count, 4);
  EXPECT_DOUBLE_EQ(s.mean(0, 2), 2.0);   // mean of 0, 1, 3, 4
  EXPECT_DOUBLE_EQ(s.mean(1, 2), 4.0);
  EXPECT_NEAR(s.std(0, 2), std::sqrt(10.0 / 3.0), 1e-12);  // unbiased
  EXPECT_DOUBLE_EQ(s.std(0, 0), 1e-8);  // constant coordinate -> floor
  const CoordinateCache cache(dir / "c.npy");
  EXPECT_EQ(cache.subject_count(), 5);
  EXPECT_EQ(cache.vertex_count(), 3);
  EXPECT_EQ(cache.subject(4)(1, 2), 20.0);
  const NpyArray a = read_npy(dir / "c.npy");
  EXPECT_EQ(a.dtype, "<f4");
  EXPECT_EQ(a.shape, (std::vector<std::int64_t>{5, 3, 3}));
}

TEST(CoordinateCache, BadMeshesNameTheFile) {
  ScratchDir dir;
  Mesh nan = triangle(0);
  nan.V(2, 1) = std::nan("");
  write_ply(dir / "nan.ply", nan);
  Dataset d;
  d.entries.push_back({"nan", dir / "nan.ply", "nan.ply"});
  try {
    build_coordinate_cache(d, 3, {1}, dir / "c.npy", 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nan.ply: vertex 2 has a non-finite coordinate"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "c.npy"));
  try {
    build_coordinate_cache(d, 4, {1}, dir / "c.npy", 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("has 3 vertices, the template has 4"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ledvae
