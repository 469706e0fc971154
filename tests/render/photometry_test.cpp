#include "render/photometry.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/frames.h"

namespace trnsim {
namespace {

constexpr double kTight = 1e-12;

TEST(Photometry, McEwenLMatchesReferenceValues) {
  // REFERENCE.md: L(30 deg) ~ 0.608, L(60 deg) ~ 0.416.
  EXPECT_NEAR(CalcMcEwenL(0.0), 1.0, kTight);
  EXPECT_NEAR(CalcMcEwenL(30.0), 0.608, 5e-4);
  EXPECT_NEAR(CalcMcEwenL(30.0), 0.60838, 1e-12);
  EXPECT_NEAR(CalcMcEwenL(60.0), 0.416, 5e-4);
  EXPECT_NEAR(CalcMcEwenL(60.0), 1 - 0.019 * 60 + 2.42e-4 * 3600 - 1.46e-6 * 216000, kTight);
  // Past the cubic's root (~103 deg) L is clamped to 0: reflectance stays >= 0.
  EXPECT_EQ(CalcMcEwenL(130.0), 0.0);
  PhotometryConfig c;
  EXPECT_GE(CalcReflectance(c, 0.4, 0.1, 140.0 * kDegToRad), 0.0);
}

TEST(Photometry, EveryModelIsOneAtStandardGeometry) {
  for (PhotometricModel m : {PhotometricModel::kLambert, PhotometricModel::kLommelSeeliger,
                             PhotometricModel::kLunarLambert, PhotometricModel::kHapke}) {
    PhotometryConfig c;
    c.model = m;
    EXPECT_NEAR(CalcNormalizedReflectance(c, std::cos(30 * kDegToRad), 1.0, 30 * kDegToRad), 1.0,
                kTight)
        << PhotometricModelToString(m);
  }
}

TEST(Photometry, LunarLambertClosedForm) {
  PhotometryConfig c;  // lunar_lambert is the default
  ASSERT_EQ(c.model, PhotometricModel::kLunarLambert);
  const double mu0 = std::cos(30 * kDegToRad), mu = 1.0, L = CalcMcEwenL(30.0);
  EXPECT_NEAR(CalcReflectance(c, mu0, mu, 30 * kDegToRad), mu0 * ((1 - L) + 2 * L / (mu0 + mu)),
              kTight);
  // i = 60, e = 0, g = 60: R / R_std from the closed form.
  const double mu0b = 0.5, Lb = CalcMcEwenL(60.0);
  const double expected =
      mu0b * ((1 - Lb) + 2 * Lb / (mu0b + 1.0)) / (mu0 * ((1 - L) + 2 * L / (mu0 + 1.0)));
  EXPECT_NEAR(CalcNormalizedReflectance(c, mu0b, 1.0, 60 * kDegToRad), expected, kTight);
  // Self-shadowed facets are dark.
  EXPECT_EQ(CalcReflectance(c, -0.1, 0.5, 1.0), 0.0);
}

TEST(Photometry, LommelSeeligerIsIndependentOfEmissionAtNormalIncidenceLimit) {
  PhotometryConfig c;
  c.model = PhotometricModel::kLommelSeeliger;
  // mu0 / (mu0 + mu) at mu0 = mu: 1/2 whatever the angle.
  EXPECT_NEAR(CalcReflectance(c, 0.3, 0.3, 0.2), 0.5, kTight);
  EXPECT_NEAR(CalcReflectance(c, 0.9, 0.9, 0.2), 0.5, kTight);
}

TEST(Photometry, HapkeShowsOppositionSurge) {
  PhotometryConfig c;
  c.model = PhotometricModel::kHapke;
  // At equal mu0, mu the opposition surge makes g = 0 brighter than g = 20 deg.
  EXPECT_GT(CalcReflectance(c, 0.8, 0.8, 0.0), 1.3 * CalcReflectance(c, 0.8, 0.8, 20 * kDegToRad));
  c.hapke.single_scattering_albedo = 1.5;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
}

TEST(Photometry, RadianceFactorUsesAlbedoAmbientAndVisibility) {
  PhotometryConfig c;
  c.ambient = 0.01;
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d sun(std::sin(30 * kDegToRad), 0, std::cos(30 * kDegToRad));
  EXPECT_NEAR(CalcRadianceFactor(c, 0.2, n, sun, n, 1.0), 0.2 * (1.0 + 0.01), 1e-12);
  EXPECT_NEAR(CalcRadianceFactor(c, 0.2, n, sun, n, 0.0), 0.2 * 0.01, 1e-12);
}

TEST(Photometry, ModelNamesRoundTrip) {
  for (PhotometricModel m : {PhotometricModel::kLambert, PhotometricModel::kLommelSeeliger,
                             PhotometricModel::kLunarLambert, PhotometricModel::kHapke}) {
    EXPECT_EQ(StringToPhotometricModel(PhotometricModelToString(m)), m);
  }
  EXPECT_THROW(StringToPhotometricModel("phong"), std::invalid_argument);
}

TEST(Photometry, GlslTextCarriesTheSharedConstants) {
  const std::string glsl = PhotometryGlsl();
  EXPECT_NE(glsl.find("trnsimReflectance"), std::string::npos);
  EXPECT_NE(glsl.find("-1.900000000e-02"), std::string::npos);
  EXPECT_NE(glsl.find("2.420000000e-04"), std::string::npos);
  EXPECT_NE(glsl.find("-1.460000000e-06"), std::string::npos);
}

TEST(Photometry, AlbedoMapIsBilinearAndClamped) {
  AlbedoMap m;
  m.east0_m = -10;
  m.north0_m = 0;
  m.spacing_m = 10;
  m.cols = 2;
  m.rows = 2;
  m.values = {0.1f, 0.2f, 0.3f, 0.4f};
  m.Validate();
  EXPECT_NEAR(m.CalcAlbedo(-5, 5), 0.25, 1e-7);
  EXPECT_NEAR(m.CalcAlbedo(-100, -100), 0.1, 1e-7);
  m.values.pop_back();
  EXPECT_THROW(m.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace trnsim
