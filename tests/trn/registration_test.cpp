// Image-to-map registration: synthetic warps of a rendered map recovered by
// every method, and the cases that must fail.

#include "trn/registration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "core/errors.h"
#include "tests/trn/trn_test_scene.h"

namespace trnsim::trn {
namespace {

using testing::MakeHomography;
using testing::MaxHomographyError;
using testing::WarpFromMap;

constexpr double kMaxErrorPx = 0.5;  // map pixels, over the inner 80 % of the image
constexpr int kW = 256;
constexpr int kH = 240;

class Registration : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto terrain = testing::MakeTestTerrain(7);
    map_ = std::make_unique<MapDatabase>(RenderMapDatabase(*terrain, testing::TestMapConfig()));
    const auto other = testing::MakeTestTerrain(99);
    other_ = std::make_unique<MapDatabase>(RenderMapDatabase(*other, testing::TestMapConfig()));
  }
  static void TearDownTestSuite() {
    map_.reset();
    other_.reset();
  }
  static std::unique_ptr<MapDatabase> map_;
  static std::unique_ptr<MapDatabase> other_;
};
std::unique_ptr<MapDatabase> Registration::map_;
std::unique_ptr<MapDatabase> Registration::other_;

struct WarpCase {
  const char* name;
  double cx, cy, theta_deg, scale, px, py;
};

const std::vector<WarpCase>& Cases() {
  static const std::vector<WarpCase> cases = {
      {"shift", 300.3, 200.7, 0, 1.0, 0, 0},
      {"rotation", 250.0, 280.0, 30, 1.0, 0, 0},
      {"scale_down", 220.0, 300.0, -12, 0.7, 0, 0},
      {"scale_up", 320.0, 260.0, 8, 1.25, 0, 0},
      {"perspective", 280.0, 240.0, -20, 0.9, 4e-4, -3e-4},
  };
  return cases;
}

void ExpectRecovers(ImageRegistrar& reg, RegistrationMethod method) {
  for (const WarpCase& c : Cases()) {
    const Eigen::Matrix3d H =
        MakeHomography(kW, kH, {c.cx, c.cy}, c.theta_deg * kDegToRad, c.scale, c.px, c.py);
    const GrayImage img = WarpFromMap(reg.map(), H, kW, kH);
    const RegistrationResult r = reg.Register(img, {}, method);
    ASSERT_TRUE(r.ok()) << c.name << ": " << r.BriefReport();
    EXPECT_EQ(r.method, method);
    EXPECT_LT(MaxHomographyError(r.H_map_image, H, kW, kH), kMaxErrorPx)
        << c.name << " " << RegistrationMethodToString(method);
    EXPECT_GE(r.inliers, reg.config().min_inliers);
    EXPECT_GT(r.score, 0.8) << c.name;
    EXPECT_NEAR(r.image_center_in_map_px.x(), c.cx, kMaxErrorPx);
    EXPECT_NEAR(r.image_center_in_map_px.y(), c.cy, kMaxErrorPx);
  }
}

TEST_F(Registration, OrbRecoversSyntheticWarps) {
  ImageRegistrar reg(map_->CalcMapImage());
  ExpectRecovers(reg, RegistrationMethod::kOrb);
}

TEST_F(Registration, AkazeRecoversSyntheticWarps) {
  ImageRegistrar reg(map_->CalcMapImage());
  ExpectRecovers(reg, RegistrationMethod::kAkaze);
}

TEST_F(Registration, SiftRecoversSyntheticWarps) {
  ImageRegistrar reg(map_->CalcMapImage());
  ExpectRecovers(reg, RegistrationMethod::kSift);
}

TEST_F(Registration, NccRecoversSyntheticWarps) {
  ImageRegistrar reg(map_->CalcMapImage());
  ExpectRecovers(reg, RegistrationMethod::kNcc);
}

TEST_F(Registration, NccFromAPriorHomography) {
  ImageRegistrar reg(map_->CalcMapImage());
  const Eigen::Matrix3d H = MakeHomography(kW, kH, {260.0, 250.0}, 25 * kDegToRad, 0.8, 2e-4, 0);
  const GrayImage img = WarpFromMap(reg.map(), H, kW, kH);
  RegistrationPrior prior;
  prior.has_homography = true;
  // The prior: 14 px off, 2 deg and 3 % wrong.
  prior.H_map_image = MakeHomography(kW, kH, {270.0, 240.0}, 27 * kDegToRad, 0.824, 2e-4, 0);
  prior.has_center = true;
  prior.center_in_map_px = {270.0, 240.0};
  prior.center_sigma_px = 10.0;
  const RegistrationResult r = reg.Register(img, prior, RegistrationMethod::kNcc);
  ASSERT_TRUE(r.ok()) << r.BriefReport();
  EXPECT_LT(MaxHomographyError(r.H_map_image, H, kW, kH), kMaxErrorPx);
}

TEST_F(Registration, AutoUsesTheFirstMethodThatSucceeds) {
  ImageRegistrar reg(map_->CalcMapImage());
  const Eigen::Matrix3d H = MakeHomography(kW, kH, {300.0, 310.0}, 0.3, 1.0);
  const RegistrationResult r = reg.Register(WarpFromMap(reg.map(), H, kW, kH));
  ASSERT_TRUE(r.ok()) << r.BriefReport();
  EXPECT_EQ(r.method, RegistrationMethod::kOrb);
}

GrayImage Constant(int w, int h, float v) {
  GrayImage g;
  g.width = w;
  g.height = h;
  g.pixels.assign(static_cast<size_t>(w) * h, v);
  return g;
}

// auto tries orb, akaze, sift and ncc in turn and fails only when every one
// of them fails; its reason lists each method's.
const std::vector<RegistrationMethod>& FailureMethods() {
  static const std::vector<RegistrationMethod> m = {RegistrationMethod::kAuto};
  return m;
}

const std::vector<RegistrationMethod>& AllMethods() {
  static const std::vector<RegistrationMethod> m = {
      RegistrationMethod::kOrb, RegistrationMethod::kAkaze, RegistrationMethod::kSift,
      RegistrationMethod::kNcc, RegistrationMethod::kAuto};
  return m;
}

TEST_F(Registration, BlankImageFails) {
  ImageRegistrar reg(map_->CalcMapImage());
  for (RegistrationMethod m : AllMethods()) {
    const RegistrationResult r = reg.Register(Constant(kW, kH, 0.05f), {}, m);
    EXPECT_FALSE(r.ok()) << RegistrationMethodToString(m);
    EXPECT_NE(r.reason.find("no texture"), std::string::npos) << r.reason;
  }
}

TEST_F(Registration, FeaturelessImageFails) {
  ImageRegistrar reg(map_->CalcMapImage());
  GrayImage g = Constant(kW, kH, 0.0f);
  for (int r = 0; r < kH; ++r) {
    for (int c = 0; c < kW; ++c) {
      g.pixels[static_cast<size_t>(r) * kW + c] = 0.02f + 0.0004f * c + 0.0002f * r;
    }
  }
  for (RegistrationMethod m : FailureMethods()) {
    const RegistrationResult r = reg.Register(g, {}, m);
    EXPECT_FALSE(r.ok()) << RegistrationMethodToString(m) << ": " << r.BriefReport();
    EXPECT_NE(r.reason.find("ncc: "), std::string::npos) << r.reason;  // all four tried
    EXPECT_FALSE(r.reason.empty());
  }
}

TEST_F(Registration, MirroredMapFails) {
  ImageRegistrar reg(map_->CalcMapImage());
  const Eigen::Matrix3d H = MakeHomography(kW, kH, {300.0, 260.0}, 0.0, 1.0);
  Eigen::Matrix3d flip = Eigen::Matrix3d::Identity();
  flip(0, 0) = -1;
  flip(0, 2) = kW - 1;
  const GrayImage img = WarpFromMap(reg.map(), H * flip, kW, kH);
  for (RegistrationMethod m : FailureMethods()) {
    const RegistrationResult r = reg.Register(img, {}, m);
    EXPECT_FALSE(r.ok()) << RegistrationMethodToString(m) << ": " << r.BriefReport();
    EXPECT_NE(r.reason.find("ncc: "), std::string::npos) << r.reason;  // all four tried
  }
}

TEST_F(Registration, OtherRegionFails) {
  ImageRegistrar reg(map_->CalcMapImage());
  const Eigen::Matrix3d H = MakeHomography(kW, kH, {280.0, 250.0}, 0.2, 1.0);
  const GrayImage img = WarpFromMap(other_->CalcMapImage(), H, kW, kH);
  for (RegistrationMethod m : FailureMethods()) {
    const RegistrationResult r = reg.Register(img, {}, m);
    EXPECT_FALSE(r.ok()) << RegistrationMethodToString(m) << ": " << r.BriefReport();
    EXPECT_NE(r.reason.find("ncc: "), std::string::npos) << r.reason;  // all four tried
  }
}

TEST_F(Registration, FixInconsistentWithThePriorFails) {
  ImageRegistrar reg(map_->CalcMapImage());
  const Eigen::Matrix3d H = MakeHomography(kW, kH, {300.0, 260.0}, 0.1, 1.0);
  RegistrationPrior prior;
  prior.has_center = true;
  prior.center_in_map_px = {200.0, 360.0};  // 141 px away
  prior.center_sigma_px = 10.0;
  const RegistrationResult r =
      reg.Register(WarpFromMap(reg.map(), H, kW, kH), prior, RegistrationMethod::kOrb);
  EXPECT_FALSE(r.ok()) << r.BriefReport();
}

TEST_F(Registration, FixOutsideThePriorIsKeptAndFlaggedWhenAsked) {
  // The same view and prior as above, with the filter downstream to judge.
  RegistrationConfig cfg;
  cfg.reject_outside_prior = false;
  ImageRegistrar reg(map_->CalcMapImage(), cfg);
  const Eigen::Matrix3d H = MakeHomography(kW, kH, {300.0, 260.0}, 0.1, 1.0);
  const GrayImage img = WarpFromMap(reg.map(), H, kW, kH);
  RegistrationPrior prior;
  prior.has_center = true;
  prior.center_in_map_px = {200.0, 360.0};  // 141 px away, the limit 32 px
  prior.center_sigma_px = 10.0;
  const RegistrationResult far = reg.Register(img, prior, RegistrationMethod::kOrb);
  ASSERT_TRUE(far.ok()) << far.BriefReport();
  EXPECT_TRUE(far.outside_prior);
  EXPECT_LT((far.image_center_in_map_px - Eigen::Vector2d(300.0, 260.0)).norm(), 1.0)
      << far.BriefReport();
  prior.center_in_map_px = {310.0, 250.0};  // 14 px away: inside
  const RegistrationResult near = reg.Register(img, prior, RegistrationMethod::kOrb);
  ASSERT_TRUE(near.ok()) << near.BriefReport();
  EXPECT_FALSE(near.outside_prior);
  EXPECT_LT((near.image_center_in_map_px - far.image_center_in_map_px).norm(), 0.1);
}

TEST_F(Registration, IdenticalInputsGiveIdenticalResults) {
  const Eigen::Matrix3d H = MakeHomography(kW, kH, {290.0, 270.0}, 0.4, 0.9, 1e-4, 0);
  for (RegistrationMethod m : {RegistrationMethod::kOrb, RegistrationMethod::kNcc}) {
    ImageRegistrar a(map_->CalcMapImage());
    ImageRegistrar b(map_->CalcMapImage());
    const GrayImage img = WarpFromMap(a.map(), H, kW, kH, 0.002, 3);
    const RegistrationResult ra = a.Register(img, {}, m);
    const RegistrationResult rb = b.Register(img, {}, m);
    const RegistrationResult ra2 = a.Register(img, {}, m);
    ASSERT_TRUE(ra.ok()) << ra.BriefReport();
    EXPECT_EQ(ra.H_map_image, rb.H_map_image);
    EXPECT_EQ(ra.H_map_image, ra2.H_map_image);
    EXPECT_EQ(ra.inliers, rb.inliers);
    EXPECT_EQ(ra.score, rb.score);
  }
}

TEST(RegistrationConfig, RejectsBadValuesNamingTheKey) {
  RegistrationConfig c;
  c.min_inliers = 4;
  try {
    c.Validate();
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "min_inliers");
  }
  EXPECT_THROW(StringToRegistrationMethod("surf"), ConfigError);
  for (RegistrationMethod m : AllMethods()) {
    EXPECT_EQ(StringToRegistrationMethod(RegistrationMethodToString(m)), m);
  }
}

}  // namespace
}  // namespace trnsim::trn
