#include "studies/study_data.h"

#include <gtest/gtest.h>

#include "analysis/io/csv.h"
#include "analysis/core/errors.h"
#include "test_support.h"

namespace ledvae {
namespace {

using testing::ScratchDir;
using testing::write_text;

using testing::input_error_of;

TEST(StudyData, BlocksFollowTheColumnNames) {
  const auto blocks = blocks_from_column_names({"nose_1", "nose_2", "age", "jaw_1", "nose_3", "left_eye_10", "x_"});
  ASSERT_EQ(blocks.size(), 5u);
  EXPECT_EQ(blocks[0].name, "nose");
  EXPECT_EQ(blocks[0].columns, (std::vector<int>{0, 1, 4}));
  EXPECT_EQ(blocks[1].name, "age");
  EXPECT_EQ(blocks[2].name, "jaw");
  EXPECT_EQ(blocks[3].name, "left_eye");
  EXPECT_EQ(blocks[4].name, "x_");
}

TEST(StudyData, NumericTableNamesTheBadCellAndSkipsTextColumns) {
  ScratchDir dir;
  write_text(dir / "a.csv", "subject,file,nose_1,nose_2,nose_1_sigma\ns1,a.ply,1,2,0.1\ns2,b.ply,3,x4,0.1\n");
  const std::string e = input_error_of([&] { read_numeric_table(dir / "a.csv", {}, true); });
  EXPECT_NE(e.find("line 3"), std::string::npos) << e;
  EXPECT_NE(e.find("nose_2"), std::string::npos) << e;
  write_text(dir / "b.csv", "subject,file,nose_1,nose_2,nose_1_sigma\ns1,a.ply,1,2,0.1\ns2,b.ply,3,4,0.1\n");
  const NumericTable t = read_numeric_table(dir / "b.csv", {}, true);
  EXPECT_EQ(t.columns, (std::vector<std::string>{"nose_1", "nose_2"}));
  EXPECT_EQ(t.skipped, (std::vector<std::string>{"file", "nose_1_sigma"}));
  EXPECT_DOUBLE_EQ(t.values(1, 1), 4.0);
}

TEST(StudyData, SubjectMismatchesAreCountedAndNamedBothWays) {
  const CsvTable subjects = parse_csv("subject,group\na,x\nb,y\nc,x\n", "subjects.csv");
  const std::string missing = input_error_of([&] { match_subjects(subjects, {"a", "b", "z1", "z2"}, "codes.csv"); });
  EXPECT_NE(missing.find("2 subject(s) of codes.csv are not in subjects.csv: z1, z2"), std::string::npos) << missing;
  const std::string extra = input_error_of([&] { match_subjects(subjects, {"a", "b"}, "codes.csv"); });
  EXPECT_NE(extra.find("1 subject(s) of subjects.csv are not in codes.csv: c"), std::string::npos) << extra;
  EXPECT_EQ(match_subjects(subjects, {"c", "a"}, "codes.csv", true), (std::vector<size_t>{2, 0}));
}

TEST(StudyData, CategoricalCovariatesAreDummyCoded) {
  const CsvTable subjects = parse_csv("subject,sex,age\na,M,30\nb,F,40\nc,M,50\nd,X,60\n", "subjects.csv");
  const CovariateDesign d = covariate_design(subjects, {0, 1, 2, 3}, {"age", "sex"});
  EXPECT_EQ(d.names, (std::vector<std::string>{"age", "sex=M", "sex=X"}));
  Eigen::MatrixXd expected(4, 3);
  expected << 30, 1, 0, 40, 0, 0, 50, 1, 0, 60, 0, 1;
  EXPECT_EQ(d.columns, expected);
  const CsvTable gap = parse_csv("subject,sex\na,M\nb,\n", "s.csv");
  EXPECT_NE(input_error_of([&] { covariate_design(gap, {0, 1}, {"sex"}); }).find("line 3"), std::string::npos);
}

TEST(StudyData, ANumericCovariateWithAStrayWordIsRefusedNamingTheLine) {
  const CsvTable subjects = parse_csv("subject,age\na,30\nb,41\nc,thirty\nd,60\n", "subjects.csv");
  const std::string e = input_error_of([&] { covariate_design(subjects, {0, 1, 2, 3}, {"age"}); });
  EXPECT_NE(e.find("subjects.csv: line 4, column 'age': 'thirty' is not a number"), std::string::npos) << e;
}

}  // namespace
}  // namespace ledvae
