#include "analysis/geometry/normals.h"

#include <gtest/gtest.h>

#include <cmath>

#include "analysis/io/csv.h"
#include "analysis/core/errors.h"

namespace ledvae {
namespace {

TEST(VertexNormals, UnweightedSumOfUnitFaceNormalsFollowsTheWinding) {
  // Two triangles sharing the edge 0-1: one in the z = 0 plane (normal +z, large), one in the
  // x = 0 plane (normal +x, small). Without area weighting vertex 0's normal is (1, 0, 1)/sqrt 2.
  Vertices V(4, 3);
  V << 0, 0, 0, 0, 1, 0, 5, 0, 0, 0, 0, 0.1;
  Faces F(2, 3);
  F << 0, 2, 1, 0, 1, 3;
  const Vertices N = vertex_normals(V, F);
  // (5,0,0) x (0,1,0) = +5 z for face 0; (0,1,0) x (0,0,0.1) = +0.1 x for face 1.
  EXPECT_NEAR(N(0, 0), 1 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(N(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(N(0, 2), 1 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(N(2, 2), 1.0, 1e-12);
  EXPECT_NEAR(N(3, 0), 1.0, 1e-12);
  Faces flipped = F;
  flipped.col(1).swap(flipped.col(2));
  EXPECT_LT((vertex_normals(V, flipped) + N).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Csv, QuotedFieldsLineNumbersAndNumberErrors) {
  const CsvTable t = parse_csv("a,b\r\n\"x,\"\"y\"\"\",2\n\n\"multi\nline\",3\nz,oops\n", "t.csv");
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.rows[0][0], "x,\"y\"");
  EXPECT_EQ(t.rows[1][0], "multi\nline");
  EXPECT_EQ(t.line_numbers[0], 2);
  EXPECT_EQ(t.line_numbers[1], 4);
  EXPECT_EQ(t.line_numbers[2], 6);
  EXPECT_EQ(t.number(1, 1), 3.0);
  try {
    t.number(2, 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "t.csv: line 6, column 'b': expected a finite number, found 'oops'");
  }
  EXPECT_THROW(parse_csv("a,b\n1,2,3\n", "t.csv"), InputError);
  EXPECT_EQ(csv_escape("a,b"), "\"a,b\"");
}

}  // namespace
}  // namespace ledvae
