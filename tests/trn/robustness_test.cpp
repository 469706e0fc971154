// Registration robustness with the default method (auto): the image shows
// the map's terrain under another sun (azimuth +-30 deg, elevation +-10 deg),
// rotated by up to +-40 deg, at 0.6 to 1.25 map px per image px, with noise,
// blur and partial overlap; every case must be recovered to < 1 map pixel.

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "tests/trn/trn_test_scene.h"
#include "trn/registration.h"

namespace trnsim::trn {
namespace {

constexpr double kMaxErrorPx = 1.0;
constexpr int kN = 256;

struct Suns {
  std::unique_ptr<MapDatabase> map;  // sun az 90, el 25
  std::vector<std::unique_ptr<MapDatabase>> images;
};

const Suns& GetSuns() {
  static const Suns s = [] {
    Suns out;
    const auto terrain = testing::MakeTestTerrain(21);
    out.map = std::make_unique<MapDatabase>(
        RenderMapDatabase(*terrain, testing::TestMapConfig(2048.0, 4.0, 90, 25)));
    for (auto [az, el] : {std::pair{120.0, 15.0}, std::pair{60.0, 35.0}, std::pair{120.0, 35.0},
                          std::pair{60.0, 15.0}, std::pair{90.0, 25.0}}) {
      out.images.push_back(std::make_unique<MapDatabase>(
          RenderMapDatabase(*terrain, testing::TestMapConfig(2048.0, 4.0, az, el))));
    }
    return out;
  }();
  return s;
}

struct Case {
  std::string name;
  int sun;
  double theta_deg, scale, noise;
  int blur;
  double cx, cy;
};

class Robustness : public ::testing::TestWithParam<Case> {};

TEST_P(Robustness, DefaultMethodRecoversTheWarp) {
  const Suns& s = GetSuns();
  const Case& c = GetParam();
  static ImageRegistrar reg(s.map->CalcMapImage());
  const Eigen::Matrix3d H =
      testing::MakeHomography(kN, kN, {c.cx, c.cy}, c.theta_deg * kDegToRad, c.scale);
  GrayImage img = testing::WarpFromMap(s.images[c.sun]->CalcMapImage(), H, kN, kN, c.noise, 17);
  img = testing::Blur(img, c.blur);
  const RegistrationResult r = reg.Register(img);
  ASSERT_TRUE(r.ok()) << c.name << ": " << r.BriefReport();
  EXPECT_LT(testing::MaxHomographyError(r.H_map_image, H, kN, kN), kMaxErrorPx) << c.name;
}

INSTANTIATE_TEST_SUITE_P(
    SunRotationScaleNoiseBlurOverlap, Robustness,
    ::testing::Values(Case{"sun_az_plus30_el_minus10", 0, 0, 1.0, 0, 0, 256, 256},
                      Case{"sun_az_minus30_el_plus10", 1, 0, 1.0, 0, 0, 256, 256},
                      Case{"sun_az_plus30_el_plus10", 2, 0, 1.0, 0, 0, 256, 256},
                      Case{"sun_az_minus30_el_minus10", 3, 0, 1.0, 0, 0, 256, 256},
                      Case{"rotation_plus40", 4, 40, 1.0, 0, 0, 256, 256},
                      Case{"rotation_minus40", 4, -40, 1.0, 0, 0, 256, 256},
                      Case{"scale_0_6", 4, 10, 0.6, 0, 0, 256, 256},
                      Case{"scale_1_25", 4, -10, 1.25, 0, 0, 256, 256},
                      Case{"noise", 4, 15, 1.0, 0.006, 0, 256, 256},
                      Case{"blur", 4, 15, 1.0, 0, 1, 256, 256},
                      Case{"overlap_half", 4, 0, 1.0, 0, 0, 511, 256},
                      Case{"sun_rotation_scale_noise", 0, 30, 0.8, 0.004, 1, 256, 256}),
    [](const ::testing::TestParamInfo<Case>& i) { return i.param.name; });

}  // namespace
}  // namespace trnsim::trn
