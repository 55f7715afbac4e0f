#include "workflows/scan_screening.h"

#include <gtest/gtest.h>

#include "analysis/core/random.h"

namespace ledvae {
namespace {

// A reference whose mean shape is a unit-ish blob and whose training meshes lie within RMS 0.05 of it.
ScreeningReference blob_reference(Vertices* mean) {
  Rng rng(3);
  Vertices m(500, 3);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.normal();
  *mean = m;
  ScreeningReference r;
  r.mean_shape = m;
  r.mean_size = vertex_spread(m);
  r.largest_training_rms = 0.05;
  r.training_rms_q99 = 0.04;
  return r;
}

TEST(ScanScreening, ATrainingLikeScanIsOk) {
  Vertices mean;
  const ScreeningReference r = blob_reference(&mean);
  const Vertices scan = mean.array() + 0.01;
  const Screening s = screen_scan(r, vertex_spread(scan), scan, false, Eigen::RowVectorXd::Constant(10, 1.5));
  EXPECT_EQ(s.verdict, ScreeningVerdict::Ok);
  EXPECT_NEAR(s.rms_to_mean, 0.01 * std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(s.size_ratio, 1.0, 1e-12);
  EXPECT_EQ(screening_note(s, false), "ok");
}

TEST(ScanScreening, MillimetresAgainstMetresIsRefusedNamingTheFactor) {
  Vertices mean;
  const ScreeningReference r = blob_reference(&mean);
  const Vertices scan = 1000 * mean;
  const Screening s = screen_scan(r, vertex_spread(scan), scan, false, Eigen::RowVectorXd::Zero(10));
  EXPECT_EQ(s.verdict, ScreeningVerdict::Outlier);
  EXPECT_NE(s.reason.find("x1000 (millimetres against metres?)"), std::string::npos) << s.reason;
  // The other way round, and in inches.
  EXPECT_NE(screen_scan(r, vertex_spread(mean) / 1000, mean / 1000, false, Eigen::RowVectorXd::Zero(10)).reason.find("x1/1000"),
            std::string::npos);
  EXPECT_NE(screen_scan(r, 25.4 * vertex_spread(mean), mean, false, Eigen::RowVectorXd::Zero(10)).reason.find("inches"), std::string::npos);
  // A similarity alignment absorbs the factor: the size is not held against the scan.
  EXPECT_EQ(screen_scan(r, vertex_spread(scan), mean, true, Eigen::RowVectorXd::Zero(10)).verdict, ScreeningVerdict::Ok);
}

TEST(ScanScreening, AFarCoordinateAndHugeCodesAreRefused) {
  Vertices mean;
  const ScreeningReference r = blob_reference(&mean);
  Vertices scan = mean;
  scan(7, 1) = 1e30;
  const Screening far = screen_scan(r, vertex_spread(scan), scan, false, Eigen::RowVectorXd::Zero(10));
  EXPECT_EQ(far.verdict, ScreeningVerdict::Outlier);
  EXPECT_NE(far.reason.find("a coordinate far out"), std::string::npos) << far.reason;
  EXPECT_NE(far.reason.find("RMS distance to the mean shape"), std::string::npos) << far.reason;
  Eigen::RowVectorXd code = Eigen::RowVectorXd::Zero(10);
  code[3] = -12;
  EXPECT_EQ(screen_scan(r, vertex_spread(mean), mean, false, code).verdict, ScreeningVerdict::Outlier);
  code[3] = 6;
  const Screening unusual = screen_scan(r, vertex_spread(mean), mean, false, code);
  EXPECT_EQ(unusual.verdict, ScreeningVerdict::Unusual);
  EXPECT_EQ(screening_note(unusual, false), "unusual: code reaches |mu| = 6");
  // Between one and three times the largest training distance: unusual, not refused.
  const Vertices off = mean.array() + 0.1 / std::sqrt(3.0);
  EXPECT_EQ(screen_scan(r, vertex_spread(off), off, false, Eigen::RowVectorXd::Zero(10)).verdict, ScreeningVerdict::Unusual);
}

}  // namespace
}  // namespace ledvae
