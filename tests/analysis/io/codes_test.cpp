#include "analysis/io/codes.h"

#include <gtest/gtest.h>

#include "analysis/core/errors.h"
#include "analysis/io/csv.h"
#include "test_support.h"

namespace ledvae {
namespace {

// The code kind travels with the codes: written as the code_kind column, read back; a file that mixes
// two kinds is refused naming the line; a file without the column (older encodes) has no kind.
TEST(CodesCsv, CodeKindColumnRoundTripsAndMixedKindsAreRefused) {
  testing::ScratchDir dir;
  Codes c;
  c.subjects = {"a", "b"};
  c.files = {"a.ply", "b.ply"};
  c.regions = {"nose"};
  c.kappa = 2;
  c.mu = (Eigen::MatrixXd(2, 2) << 0.5, -1, 2, 0.25).finished();
  c.kind = CodeKind::Eigenprojection;
  write_codes_csv(dir.path() / "codes.csv", c);
  const Codes back = read_codes_csv(dir.path() / "codes.csv", {"nose"}, 2);
  EXPECT_EQ(back.kind, CodeKind::Eigenprojection);
  EXPECT_EQ(back.mu, c.mu);
  testing::write_text(dir.path() / "mixed.csv", "subject,file,nose_1,nose_2,code_kind\na,a.ply,1,2,mu\nb,b.ply,3,4,eigenprojection\n");
  try {
    read_codes_csv(dir.path() / "mixed.csv", {"nose"}, 2);
    FAIL() << "mixed code kinds were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  testing::write_text(dir.path() / "old.csv", "subject,file,nose_1,nose_2\na,a.ply,1,2\n");
  EXPECT_FALSE(read_codes_csv(dir.path() / "old.csv", {"nose"}, 2).kind.has_value());
  // A kind no encoder writes is refused where it is read, naming the file and the value.
  testing::write_text(dir.path() / "odd.csv", "subject,file,nose_1,nose_2,code_kind\na,a.ply,1,2,pca\n");
  const std::string odd = testing::input_error_of([&] { read_codes_csv(dir.path() / "odd.csv", {"nose"}, 2); });
  EXPECT_NE(odd.find("odd.csv: line 2: code_kind 'pca' is neither eigenprojection nor mu"), std::string::npos) << odd;
}

}  // namespace
}  // namespace ledvae
