#include "render/photometry.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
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
  try {
    c.Validate();
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "photometry.hapke.w");  // the camera YAML's key
  }
}

// Reference values computed independently of this code (numpy, not the C++ or
// GLSL): tests/render/hapke_reference.py evaluates Hapke's equations (1981,
// eqs. 16 and 44; 1993, eq. 8.89 without roughness) and solves Chandrasekhar's
// exact H-function integral equation (1960, eq. V.14).
TEST(Photometry, HapkeMatchesAnIndependentEvaluationOfItsEquations) {
  struct Case {
    double w, b0, h, b, mu0, mu, g_deg, radiance_factor;
  };
  const Case cases[] = {
      {0.25, 1.0, 0.06, -0.3, 0.8, 0.9, 20.0, 0.093588894658117261},
      {0.25, 1.0, 0.06, -0.3, 0.5, 1.0, 60.0, 0.033227204134599155},
      {0.25, 1.0, 0.06, -0.3, 0.3, 0.7, 100.0, 0.016366950315703149},
      {0.25, 1.0, 0.06, -0.3, 0.9, 0.9, 0.0, 0.17198409456920832},
      {0.6, 0.5, 0.1, 0.2, 0.8, 0.9, 20.0, 0.096354190206787094},
      {0.6, 0.5, 0.1, 0.2, 0.5, 1.0, 60.0, 0.068467198329588988},
      {0.6, 0.5, 0.1, 0.2, 0.3, 0.7, 100.0, 0.068368866620351201},
      {0.6, 0.5, 0.1, 0.2, 0.9, 0.9, 0.0, 0.11608530166995666},
  };
  constexpr double kRelTol = 1e-12;
  for (const Case& k : cases) {
    PhotometryConfig c;
    c.model = PhotometricModel::kHapke;
    c.hapke = {k.w, k.b0, k.h, k.b};
    const double R = CalcReflectance(c, k.mu0, k.mu, k.g_deg * kDegToRad);
    EXPECT_NEAR(R, k.radiance_factor, kRelTol * k.radiance_factor)
        << "w " << k.w << " mu0 " << k.mu0 << " mu " << k.mu << " g " << k.g_deg;
  }
}

TEST(Photometry, HapkeHFunctionIsWithinFourPercentOfChandrasekhar) {
  // With B0 = 0 and b = 0 (P = 1), R = (w / 4) mu0 / (mu0 + mu) H(mu0) H(mu),
  // so at mu0 = mu: H(mu) = sqrt(8 R / w). Exact H for isotropic scatterers
  // (tests/render/hapke_reference.py); Hapke's approximation stays within 4 %
  // of it (Hapke 1981, Fig. 2), (1 - w) in place of sqrt(1 - w) does not.
  struct Case {
    double w, mu, h_exact;
  };
  const Case cases[] = {
      {0.25, 0.2, 1.0497626391}, {0.25, 0.5, 1.0787911850}, {0.25, 1.0, 1.1018435294},
      {0.6, 0.2, 1.1451645119},  {0.6, 0.5, 1.2458071595},  {0.6, 1.0, 1.3354066729},
      {0.9, 0.2, 1.2914337281},  {0.9, 0.5, 1.5560338020},  {0.9, 1.0, 1.8500985168},
  };
  constexpr double kApproximationTol = 0.04;
  for (const Case& k : cases) {
    PhotometryConfig c;
    c.model = PhotometricModel::kHapke;
    c.hapke = {k.w, 0.0, 0.06, 0.0};
    const double R = CalcReflectance(c, k.mu, k.mu, 0.3);
    const double h = std::sqrt(8.0 * R / k.w);
    EXPECT_NEAR(h / k.h_exact, 1.0, kApproximationTol) << "w " << k.w << " mu " << k.mu;
  }
}

TEST(Photometry, RadianceFactorUsesAlbedoAmbientAndVisibility) {
  PhotometryConfig c;
  c.ambient = 0.01;
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d sun(std::sin(30 * kDegToRad), 0, std::cos(30 * kDegToRad));
  EXPECT_NEAR(CalcRadianceFactor(c, 0.2, n, sun, n, 1.0), 0.2 * (1.0 + 0.01), 1e-12);
  EXPECT_NEAR(CalcRadianceFactor(c, 0.2, n, sun, n, 0.0), 0.2 * 0.01, 1e-12);
}

// The renderers' per-pixel evaluator computes the standard reflectance once;
// its I/F is CalcRadianceFactor's, bit for bit, for every model.
TEST(Photometry, RadianceModelGivesCalcRadianceFactorsBits) {
  for (PhotometricModel m : {PhotometricModel::kLambert, PhotometricModel::kLommelSeeliger,
                             PhotometricModel::kLunarLambert, PhotometricModel::kHapke}) {
    PhotometryConfig c;
    c.model = m;
    const RadianceModel model(c);
    for (double inc : {0.0, 20.0, 55.0, 85.0, 95.0}) {
      for (double emi : {0.0, 40.0, 80.0}) {
        const Eigen::Vector3d n = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
        const Eigen::Vector3d sun(std::sin(inc * kDegToRad), 0, std::cos(inc * kDegToRad));
        const Eigen::Vector3d eye(0, std::sin(emi * kDegToRad), std::cos(emi * kDegToRad));
        for (double vis : {0.0, 0.5, 1.0}) {
          EXPECT_EQ(model.CalcRadianceFactor(0.13, n, sun, eye, vis),
                    CalcRadianceFactor(c, 0.13, n, sun, eye, vis))
              << PhotometricModelToString(m) << " i " << inc << " e " << emi;
        }
      }
    }
  }
}

TEST(Photometry, ModelNamesRoundTrip) {
  for (PhotometricModel m : {PhotometricModel::kLambert, PhotometricModel::kLommelSeeliger,
                             PhotometricModel::kLunarLambert, PhotometricModel::kHapke}) {
    EXPECT_EQ(StringToPhotometricModel(PhotometricModelToString(m)), m);
  }
  try {
    (void)StringToPhotometricModel("phong");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "photometry.model");
    EXPECT_NE(e.message().find("phong"), std::string::npos);
  }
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
  EXPECT_THROW(m.Validate(), DataError);
}

}  // namespace
}  // namespace trnsim
