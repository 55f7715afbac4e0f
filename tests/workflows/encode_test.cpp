// encode_scans' checks that need no model: refused before the model is read, by the library as by the command.
#include "workflows/encode.h"

#include <gtest/gtest.h>

#include "analysis/core/errors.h"
#include "test_support.h"

namespace ledvae {
namespace {

std::string usage_error_of(const EncodeOptions& o) {
  try {
    encode_scans(o);
  } catch (const UsageError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not a UsageError: ") + e.what();
  }
  return "accepted";
}

TEST(Encode, RequestsThatNeedNoModelAreRefusedBeforeItIsRead) {
  EncodeOptions o;
  o.model_dir = "/nonexistent/model";
  o.with_sigma = true;
  o.codes = CodeKind::Eigenprojection;
  EXPECT_EQ(usage_error_of(o), "--with-sigma needs --codes mu (eigenprojections have no sigma)");
  o = EncodeOptions();
  o.model_dir = "/nonexistent/model";
  o.registration = RegisterOptions();
  o.align = AlignMode::Rigid;
  EXPECT_EQ(usage_error_of(o), "--register brings the scans into the model's frame itself; drop --align");
  o.align.reset();  // the model's own alignment: with a registration, none
  EXPECT_EQ(usage_error_of(o).rfind("not a UsageError", 0), 0u);  // it goes on to read the model
  const testing::CommandResult r =
      testing::run_ledvae("encode --model /nonexistent/model --register --align rigid /nonexistent/scan.ply --out /tmp/never.csv");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("drop --align"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace ledvae
