#include "env/gravity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/frames.h"
#include "core/output.h"
#include "core/rng.h"
#include "env/gravity_field.h"
#include "env/gravity_sh.h"
#include "env/moon.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

using testing::CompareMatrices;

constexpr double kGM = 4.902801056e12;
constexpr double kR = 1738000.0;
constexpr double kClosedFormRelTol = 1e-12;
constexpr double kDirectRelTol = 1e-12;

std::filesystem::path Lp165pPath() { return testing::SharedDataDir() / "moon" / "LP165P.cof"; }

// A random field with coefficients of size ~ scale / n^2 (Kaula-like), seeded.
SphericalHarmonicCoefficients RandomField(int degree, double scale, const std::string& stream) {
  SphericalHarmonicCoefficients k;
  k.name = "random";
  k.source = "test";
  k.gm_m3ps2 = kGM;
  k.reference_radius_m = kR;
  k.Resize(degree);
  Rng rng = RngStreams(7, 0).Stream(stream);
  for (int n = 1; n <= degree; ++n) {
    for (int m = 0; m <= n; ++m) {
      const double sigma = scale / (static_cast<double>(n) * n);
      k.C[SphericalHarmonicCoefficients::Index(n, m)] = rng.Normal(0.0, sigma);
      k.S[SphericalHarmonicCoefficients::Index(n, m)] = m == 0 ? 0.0 : rng.Normal(0.0, sigma);
    }
  }
  return k;
}

Eigen::Vector3d RandomPoint(Rng& rng, double r_min, double r_max) {
  Eigen::Vector3d d(rng.Normal(), rng.Normal(), rng.Normal());
  return rng.Uniform(r_min, r_max) * d.normalized();
}

TEST(Gravity, PointMassMatchesClosedForm) {
  const auto model = MakeGravityModel("point-mass", 0);
  EXPECT_EQ(model->gm(), kGM);
  EXPECT_EQ(model->degree(), 0);
  const Eigen::Vector3d p(1.2e6, -9.0e5, 7.5e5);
  const double r = p.norm();
  EXPECT_NEAR(model->CalcPotential(p), kGM / r, 1e-15 * kGM / r);
  EXPECT_TRUE(CompareMatrices(model->CalcAcceleration(p), -kGM / (r * r * r) * p, 1e-15));
  double U = 0.0;
  Eigen::Vector3d a;
  model->CalcPotentialAndAcceleration(p, &U, &a);
  EXPECT_NEAR(U, kGM / r, 1e-15 * kGM / r);
  EXPECT_NEAR(a.norm(), kGM / (r * r), 1e-15);
  // The degree-0 spherical-harmonic model is the same point mass.
  const SphericalHarmonicGravity sh0(BuiltinLp165pCoefficients(), 0);
  EXPECT_NEAR(sh0.CalcPotential(p), kGM / r, 1e-14 * kGM / r);
  EXPECT_TRUE(CompareMatrices(sh0.CalcAcceleration(p), -kGM / (r * r * r) * p, 1e-15));
}

// U = GM/r - GM R^2 J2 (3z^2 - r^2)/(2 r^5) + 3 GM R^2 (C22 (x^2 - y^2) + 2 S22 x y)/r^5
// with J2 = -sqrt(5) C̄20, C22 = sqrt(5/12) C̄22, S22 = sqrt(5/12) S̄22 (unnormalized).
TEST(Gravity, DegreeTwoMatchesClosedForm) {
  SphericalHarmonicCoefficients k;
  k.name = "deg2";
  k.source = "test";
  k.gm_m3ps2 = kGM;
  k.reference_radius_m = kR;
  k.Resize(2);
  const double c20 = -9.08901807506000e-05;
  const double c22 = 3.46354993722000e-05;
  const double s22 = 1.67294905383000e-08;
  k.C[SphericalHarmonicCoefficients::Index(2, 0)] = c20;
  k.C[SphericalHarmonicCoefficients::Index(2, 2)] = c22;
  k.S[SphericalHarmonicCoefficients::Index(2, 2)] = s22;
  const SphericalHarmonicGravity model(k, 2);
  const double J2 = -std::sqrt(5.0) * c20;
  const double C22 = std::sqrt(5.0 / 12.0) * c22;
  const double S22 = std::sqrt(5.0 / 12.0) * s22;
  // Quadratic form W = p' A p, so U = GM/r + GM R^2 W / r^5.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  A.diagonal() << 0.5 * J2, 0.5 * J2, -J2;
  A(0, 0) += 3.0 * C22;
  A(1, 1) -= 3.0 * C22;
  A(0, 1) = A(1, 0) = 3.0 * S22;
  Rng rng = RngStreams(1, 0).Stream("deg2");
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 50; ++i) points.push_back(RandomPoint(rng, 1.70e6, 3.0e6));
  points.emplace_back(0.0, 0.0, 1.75e6);   // north pole
  points.emplace_back(0.0, 0.0, -1.75e6);  // south pole
  points.emplace_back(1.8e6, 0.0, 0.0);
  for (const Eigen::Vector3d& p : points) {
    const double r = p.norm();
    const double W = p.dot(A * p);
    const double U_exact = kGM / r + kGM * kR * kR * W / std::pow(r, 5);
    const Eigen::Vector3d a_exact =
        -kGM / (r * r * r) * p +
        kGM * kR * kR * (2.0 * A * p / std::pow(r, 5) - 5.0 * W * p / std::pow(r, 7));
    double U = 0.0;
    Eigen::Vector3d a;
    model.CalcPotentialAndAcceleration(p, &U, &a);
    EXPECT_NEAR(U, U_exact, kClosedFormRelTol * std::abs(U_exact)) << p.transpose();
    EXPECT_TRUE(CompareMatrices(a, a_exact, kClosedFormRelTol * a_exact.norm())) << p.transpose();
  }
}

// Explicit normalized associated Legendre functions from the Rodrigues formula:
// P_n(t) = 2^-n Σk (-1)^k C(n,k) C(2n-2k,n) t^(n-2k), differentiated m times.
struct DirectLegendre {
  static double Binomial(int n, int k) {
    double b = 1.0;
    for (int i = 1; i <= k; ++i) b = b * (n - k + i) / i;
    return b;
  }
  // d^j/dt^j of P_n at t.
  static double DerivP(int n, int j, double t) {
    double sum = 0.0;
    for (int k = 0; 2 * k <= n; ++k) {
      const int power = n - 2 * k;
      if (power < j) continue;
      double coef =
          (k % 2 ? -1.0 : 1.0) * Binomial(n, k) * Binomial(2 * n - 2 * k, n) / std::pow(2.0, n);
      for (int i = 0; i < j; ++i) coef *= (power - i);
      sum += coef * std::pow(t, power - j);
    }
    return sum;
  }
  // P̄nm(sin φ) and d/dφ P̄nm(sin φ).
  static void Pbar(int n, int m, double phi, double* P, double* dP) {
    const double t = std::sin(phi);
    const double u = std::cos(phi);
    const double N = NormalizationFactor(n, m);
    const double D = DerivP(n, m, t);
    const double D1 = DerivP(n, m + 1, t);
    *P = N * std::pow(u, m) * D;
    // d/dφ [u^m D(t)] = -m u^(m-1) t D + u^(m+1) D', with du/dφ = -t, dt/dφ = u.
    *dP = N * ((m > 0 ? -m * std::pow(u, m - 1) * t * D : 0.0) + std::pow(u, m + 1) * D1);
  }
};

void DirectEvaluate(const SphericalHarmonicCoefficients& k, const Eigen::Vector3d& p, double* U,
                    Eigen::Vector3d* a) {
  const double r = p.norm();
  const double phi = std::asin(p.z() / r);
  const double lam = std::atan2(p.y(), p.x());
  double sum = 0.0, dr = 0.0, dphi = 0.0, dlam = 0.0;
  for (int n = 0; n <= k.degree; ++n) {
    const double rho_n = std::pow(k.reference_radius_m / r, n);
    for (int m = 0; m <= n; ++m) {
      double P = 0.0, dP = 0.0;
      DirectLegendre::Pbar(n, m, phi, &P, &dP);
      const double cs = k.Cnm(n, m) * std::cos(m * lam) + k.Snm(n, m) * std::sin(m * lam);
      const double dcs = m * (-k.Cnm(n, m) * std::sin(m * lam) + k.Snm(n, m) * std::cos(m * lam));
      sum += rho_n * P * cs;
      dr += -(n + 1.0) * rho_n * P * cs;
      dphi += rho_n * dP * cs;
      dlam += rho_n * P * dcs;
    }
  }
  const double g = k.gm_m3ps2 / r;
  *U = g * sum;
  const double a_r = g / r * dr;
  const double a_phi = g / r * dphi;
  const double a_lam = g / (r * std::cos(phi)) * dlam;
  const Eigen::Vector3d e_r(std::cos(phi) * std::cos(lam), std::cos(phi) * std::sin(lam),
                            std::sin(phi));
  const Eigen::Vector3d e_phi(-std::sin(phi) * std::cos(lam), -std::sin(phi) * std::sin(lam),
                              std::cos(phi));
  const Eigen::Vector3d e_lam(-std::sin(lam), std::cos(lam), 0.0);
  *a = a_r * e_r + a_phi * e_phi + a_lam * e_lam;
}

TEST(Gravity, RecursionMatchesDirectLegendreAtLowDegree) {
  const SphericalHarmonicCoefficients k = RandomField(6, 1e-3, "direct");
  Rng rng = RngStreams(2, 0).Stream("points");
  for (int N : {1, 2, 3, 6}) {
    const SphericalHarmonicCoefficients kN = k.Truncated(N);
    const SphericalHarmonicGravity model(k, N);
    for (int i = 0; i < 40; ++i) {
      const Eigen::Vector3d p = RandomPoint(rng, 1.6e6, 4.0e6);
      double U_direct = 0.0, U = 0.0;
      Eigen::Vector3d a_direct, a;
      DirectEvaluate(kN, p, &U_direct, &a_direct);
      model.CalcPotentialAndAcceleration(p, &U, &a);
      EXPECT_NEAR(U, U_direct, kDirectRelTol * std::abs(U_direct)) << "N=" << N;
      EXPECT_TRUE(CompareMatrices(a, a_direct, 1e-11 * a_direct.norm())) << "N=" << N;
      EXPECT_NEAR(model.CalcPotential(p), U, 1e-15 * std::abs(U));
    }
  }
}

TEST(Gravity, LowerDegreeEvaluationEqualsTruncatedModel) {
  const SphericalHarmonicCoefficients k = RandomField(40, 1e-4, "trunc");
  const SphericalHarmonicGravity full(k, 40);
  const SphericalHarmonicGravity small(k.Truncated(12), 12);
  const SphericalHarmonicGravity small2(k, 12);
  EXPECT_EQ(small2.degree(), 12);
  const Eigen::Vector3d p(1.1e6, 0.9e6, -0.8e6);
  double U1 = 0.0, U2 = 0.0;
  Eigen::Vector3d a1, a2;
  full.CalcPotentialAndAcceleration(p, 12, &U1, &a1);
  small.CalcPotentialAndAcceleration(p, &U2, &a2);
  EXPECT_EQ(U1, U2);
  EXPECT_TRUE(CompareMatrices(a1, a2, 0.0));
  EXPECT_EQ(small2.CalcPotential(p), U2);
  // The full field differs (the higher terms are there).
  EXPECT_GT(std::abs(full.CalcPotential(p) - U2), 1e-6);
  EXPECT_THROW(k.Truncated(41), DataError);
  EXPECT_THROW(SphericalHarmonicGravity(k, 41), DataError);
}

// Acceleration near the pole from several longitudes tends to the value at the pole.
void ExpectContinuousAtPoles(const SphericalHarmonicGravity& model, double alt_m) {
  const double r = model.reference_radius_m() + alt_m;
  for (double sign : {1.0, -1.0}) {
    const Eigen::Vector3d pole(0.0, 0.0, sign * r);
    double U_pole = 0.0;
    Eigen::Vector3d a_pole;
    model.CalcPotentialAndAcceleration(pole, &U_pole, &a_pole);
    ASSERT_TRUE(a_pole.allFinite());
    ASSERT_TRUE(std::isfinite(U_pole));
    for (double lon_deg : {0.0, 77.0, 190.0, 300.0}) {
      for (double colat_rad : {1e-4, 1e-7, 1e-10, 1e-13}) {
        const double lon = lon_deg * kDegToRad;
        const Eigen::Vector3d p(r * std::sin(colat_rad) * std::cos(lon),
                                r * std::sin(colat_rad) * std::sin(lon),
                                sign * r * std::cos(colat_rad));
        double U = 0.0;
        Eigen::Vector3d a;
        model.CalcPotentialAndAcceleration(p, &U, &a);
        ASSERT_TRUE(a.allFinite());
        // |da/dx| < 1e-4 s^-2 for these fields: the change is below 1e-4 * distance.
        const double distance = r * colat_rad;
        EXPECT_LT((a - a_pole).norm(), 1e-4 * distance + 1e-12)
            << "colat " << colat_rad << " lon " << lon_deg << " sign " << sign;
        EXPECT_NEAR(U, U_pole, 2.0 * distance + 1e-8);
      }
    }
  }
}

TEST(Gravity, Lp165pFiniteAndContinuousAtPoles) {
  TRNSIM_REQUIRE_SHARED_DATA("LP165P.cof");
  const auto model = MakeGravityModel(Lp165pPath().string(), -1);
  ASSERT_EQ(model->degree(), 165);
  const auto& sh = dynamic_cast<const SphericalHarmonicGravity&>(*model);
  ExpectContinuousAtPoles(sh, 10000.0);
  ExpectContinuousAtPoles(sh, -2000.0);
  // Surface gravity magnitude is the Moon's 1.62 m/s^2.
  const Eigen::Vector3d a = model->CalcAcceleration({kR, 0.0, 0.0});
  EXPECT_NEAR(a.norm(), 1.623, 0.01);
}

TEST(Gravity, Degree900SyntheticFieldHasNoOverflow) {
  constexpr int kDegree = 900;
  const SphericalHarmonicCoefficients k = RandomField(kDegree, 1e-5, "deg900");
  const SphericalHarmonicGravity model(k, kDegree);
  SphericalHarmonicOptions hf;
  hf.column_scale = 1e-280;
  const SphericalHarmonicGravity model_hf(k, kDegree, hf);
  EXPECT_EQ(model_hf.column_scale(), 1e-280);
  for (double lat_deg : {90.0, 89.99, 45.0, 0.0, -0.001, -60.0, -90.0}) {
    const double lat = lat_deg * kDegToRad;
    const double r = kR + 5000.0;
    const Eigen::Vector3d p(r * std::cos(lat) * std::cos(1.0), r * std::cos(lat) * std::sin(1.0),
                            r * std::sin(lat));
    double U = 0.0, U_hf = 0.0;
    Eigen::Vector3d a, a_hf;
    model.CalcPotentialAndAcceleration(p, &U, &a);
    model_hf.CalcPotentialAndAcceleration(p, &U_hf, &a_hf);
    ASSERT_TRUE(std::isfinite(U) && a.allFinite()) << lat_deg;
    // Small coefficients: the field is a point mass plus a small perturbation.
    EXPECT_NEAR(U / (kGM / r), 1.0, 1e-3) << lat_deg;
    EXPECT_NEAR(a.norm() / (kGM / (r * r)), 1.0, 0.05) << lat_deg;
    // HF's 1e-280 seed scaling gives the same numbers as the unscaled columns.
    EXPECT_NEAR(U_hf, U, 1e-13 * std::abs(U)) << lat_deg;
    EXPECT_TRUE(CompareMatrices(a_hf, a, 1e-12 * a.norm())) << lat_deg;
  }
}

TEST(Gravity, Degree1800ChoosesScaledColumnsAndStaysFinite) {
  // Q̄nm(1) reaches ~1e300 near degree 1500: unscaled columns would overflow.
  constexpr int kDegree = 1800;
  SphericalHarmonicCoefficients k;
  k.name = "sparse";
  k.source = "test";
  k.gm_m3ps2 = kGM;
  k.reference_radius_m = kR;
  k.Resize(kDegree);
  for (int n = 2; n <= kDegree; n += 7) {
    for (int m = 0; m <= n; m += 11) k.C[SphericalHarmonicCoefficients::Index(n, m)] = 1e-9;
  }
  const SphericalHarmonicGravity model(k, kDegree);
  EXPECT_LT(model.column_scale(), 1e-10);
  EXPECT_GE(model.column_scale(), 1e-280);
  for (double lat_deg : {90.0, 89.9, 30.0, 0.0, -90.0}) {
    const double lat = lat_deg * kDegToRad;
    const double r = kR + 20000.0;
    const Eigen::Vector3d p(r * std::cos(lat), 0.0, r * std::sin(lat));
    double U = 0.0;
    Eigen::Vector3d a;
    model.CalcPotentialAndAcceleration(p, &U, &a);
    ASSERT_TRUE(std::isfinite(U) && a.allFinite()) << lat_deg;
    EXPECT_NEAR(U / (kGM / r), 1.0, 1e-3) << lat_deg;
  }
}

void ExpectGradientMatchesFiniteDifferences(const GravityModel& model) {
  constexpr double kStep_m = 1.0;
  constexpr double kTol_mps2 = 2e-8;
  Rng rng = RngStreams(3, 0).Stream("fd");
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 12; ++i) points.push_back(RandomPoint(rng, 1.740e6, 1.84e6));
  points.emplace_back(0.0, 0.0, 1.75e6);
  for (const Eigen::Vector3d& p : points) {
    Eigen::Vector3d fd;
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector3d dp = Eigen::Vector3d::Zero();
      dp[i] = kStep_m;
      fd[i] = (model.CalcPotential(p + dp) - model.CalcPotential(p - dp)) / (2.0 * kStep_m);
    }
    EXPECT_TRUE(CompareMatrices(model.CalcAcceleration(p), fd, kTol_mps2)) << p.transpose();
  }
}

TEST(Gravity, GradientMatchesFiniteDifferencesSynthetic165) {
  const SphericalHarmonicGravity model(RandomField(165, 3e-4, "fd165"), 165);
  ExpectGradientMatchesFiniteDifferences(model);
}

TEST(Gravity, GradientMatchesFiniteDifferencesLp165p) {
  TRNSIM_REQUIRE_SHARED_DATA("LP165P.cof");
  const auto model = MakeGravityModel(Lp165pPath().string(), 165);
  ExpectGradientMatchesFiniteDifferences(*model);
}

// C and S touch when S is negative; the m = 0 line has no S.
constexpr const char* kCofFixture =
    "COMMENT   2\r\n"
    "CCCCC a tiny test field CCCCC\r\n"
    "CCCCC second comment line CCCCC\r\n"
    "POTFIELD  3  3  0 4.90280105600000e+12 1.73800000000000e+06 1.00000000000000e+00\r\n"
    "RECOEF    2  0   -9.08901807506000e-05\r\n"
    "RECOEF    2  1   -2.72203236159000e-09-7.57518292083000e-10\r\n"
    "RECOEF    2  2    3.46354993722000e-05 1.67294905383000e-08\r\n"
    "RECOEF    3  3    1.22860589447000e-05-1.78544808164000e-06\r\n"
    "END \r\n";

TEST(GravityFile, CofParsesTouchingColumns) {
  const SphericalHarmonicCoefficients k = ParseCofText(kCofFixture, "fixture.cof");
  EXPECT_EQ(k.degree, 3);
  EXPECT_EQ(k.gm_m3ps2, 4.902801056e12);
  EXPECT_EQ(k.reference_radius_m, 1.738e6);
  EXPECT_EQ(k.Cnm(0, 0), 1.0);
  EXPECT_EQ(k.Cnm(2, 0), -9.08901807506000e-05);
  EXPECT_EQ(k.Snm(2, 0), 0.0);
  EXPECT_EQ(k.Cnm(2, 1), -2.72203236159000e-09);
  EXPECT_EQ(k.Snm(2, 1), -7.57518292083000e-10);
  EXPECT_EQ(k.Snm(2, 2), 1.67294905383000e-08);
  EXPECT_EQ(k.Cnm(3, 3), 1.22860589447000e-05);
  EXPECT_EQ(k.Snm(3, 3), -1.78544808164000e-06);
  EXPECT_EQ(k.Cnm(3, 1), 0.0);  // absent terms are zero
}

TEST(GravityFile, CofBadLinesNameTheLine) {
  auto expect_error = [](const std::string& text, const std::string& needle) {
    try {
      ParseCofText(text, "bad.cof");
      ADD_FAILURE() << "no error for " << needle;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.cof"), std::string::npos) << e.what();
    }
  };
  std::string text = kCofFixture;
  std::string bad = text;
  bad.replace(bad.find("-9.089"), 6, "-9.x89");
  expect_error(bad, "line 5: bad C coefficient");
  bad = text;
  bad.replace(bad.find("1.67294"), 7, "1.6#294");
  expect_error(bad, "line 7: bad S coefficient");
  bad = text;
  bad.replace(bad.find("RECOEF    3  3"), 14, "RECOEF    4  3");
  expect_error(bad, "line 8: degree 4 exceeds");
  bad = text;
  bad.replace(bad.find("RECOEF    2  2"), 14, "RECOEF    2  1");
  expect_error(bad, "line 7: duplicate");
  bad = text;
  bad.replace(bad.find("RECOEF    2  2"), 14, "REKOEF    2  2");
  expect_error(bad, "line 7: unrecognised");
  expect_error(text.substr(0, text.find("END")), "no END");
  expect_error("RECOEF    2  0   -9.08901807506000e-05\nEND\n", "line 1: RECOEF before");
}

TEST(GravityFile, ShadrParsesCommaAndSpaceSeparated) {
  const std::string comma =
      "1.7380000000000000E+03, 4.9028010560000000E+03, 0.0, 3, 3, 1, 0.0, 0.0\n"
      "    2,    0, -9.0890180750600E-05,  0.0000000000000E+00, 1.0E-10, 0.0\n"
      "    2,    2,  3.4635499372200E-05,  1.6729490538300E-08, 1.0E-10, 1.0E-10\n"
      "    3,    3,  1.2286058944700E-05, -1.7854480816400E-06, 1.0E-10, 1.0E-10\n";
  const std::string space =
      "1738.0 4902.801056 0.0 3 3 1 0.0 0.0\n"
      "2 0 -9.0890180750600E-05 0.0 1e-10 0\n"
      "2 2 3.4635499372200E-05 1.6729490538300E-08\n"
      "3 3 1.2286058944700E-05 -1.7854480816400E-06 1e-10 1e-10\n";
  for (const std::string& text : {comma, space}) {
    const SphericalHarmonicCoefficients k = ParseShadrText(text, "fixture.tab");
    EXPECT_EQ(k.degree, 3);
    EXPECT_DOUBLE_EQ(k.gm_m3ps2, 4.902801056e12);
    EXPECT_DOUBLE_EQ(k.reference_radius_m, 1.738e6);
    EXPECT_EQ(k.Cnm(2, 0), -9.0890180750600E-05);
    EXPECT_EQ(k.Snm(2, 2), 1.6729490538300E-08);
    EXPECT_EQ(k.Snm(3, 3), -1.7854480816400E-06);
    EXPECT_EQ(k.Cnm(0, 0), 1.0);
  }
  // The same field through the file reader, by extension and by content.
  const auto dir = testing::MakeTempDir("shadr");
  WriteFileAtomically(dir / "f.tab", comma);
  WriteFileAtomically(dir / "f.sha", space);
  WriteFileAtomically(dir / "f.txt", space);
  WriteFileAtomically(dir / "f.dat", kCofFixture);
  const auto a = MakeGravityModel((dir / "f.tab").string(), -1);
  const auto b = MakeGravityModel((dir / "f.sha").string(), 2);
  const auto c = MakeGravityModel((dir / "f.txt").string(), 3);
  EXPECT_EQ(a->degree(), 3);
  EXPECT_EQ(b->degree(), 2);
  const Eigen::Vector3d p(1.75e6, 2e5, 3e5);
  EXPECT_NEAR(a->CalcPotential(p), c->CalcPotential(p), 1e-15 * a->CalcPotential(p));
  EXPECT_EQ(ReadGravityCoefficients(dir / "f.dat").Cnm(2, 1), -2.72203236159000e-09);
  EXPECT_THROW(MakeGravityModel((dir / "f.tab").string(), 4), DataError);
}

TEST(GravityFile, ShadrUnnormalizedIsNormalized) {
  // Unnormalized C20 = -J2 = sqrt(5) C̄20.
  const std::string text =
      "1738.0, 4902.801056, 0.0, 2, 2, 0, 0.0, 0.0\n"
      "2, 0, -2.0e-4, 0.0, 0.0, 0.0\n";
  const SphericalHarmonicCoefficients k = ParseShadrText(text, "u.tab");
  EXPECT_NEAR(k.Cnm(2, 0), -2.0e-4 / std::sqrt(5.0), 1e-18);
}

TEST(GravityFile, HeaderDegreeAboveTheMaximumIsRefused) {
  // A header of degree 2^31 - 1 once asked for 2^61 coefficients.
  try {
    (void)ParseShadrText("1738.0, 4902.8, 0.0, 2147483647, 0, 1\n", "huge.tab");
    ADD_FAILURE() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("line 1: degree 2147483647 above the supported maximum"),
              std::string::npos)
        << e.what();
  }
  const SphericalHarmonicCoefficients k = ParseShadrText(
      "1738.0, 4902.8, 0.0, " + std::to_string(kMaxGravityFileDegree) + ", 0, 1\n", "max.tab");
  EXPECT_EQ(k.degree, kMaxGravityFileDegree);
}

TEST(GravityFile, ShadrBadLinesNameTheLine) {
  const std::string good = "1738.0, 4902.801056, 0.0, 3, 3, 1, 0.0, 0.0\n2, 0, -9e-5, 0.0\n";
  auto error_of = [](const std::string& text) -> std::string {
    try {
      ParseShadrText(text, "bad.tab");
    } catch (const DataError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(error_of(good + "3, 1, 1.0e-6x, 0.0\n").find("bad.tab: line 3: bad C coefficient"),
            std::string::npos);
  EXPECT_NE(error_of(good + "3, 4, 1.0e-6, 0.0\n").find("line 3: bad degree/order"),
            std::string::npos);
  EXPECT_NE(error_of(good + "4, 1, 1.0e-6, 0.0\n").find("line 3: degree 4 exceeds"),
            std::string::npos);
  EXPECT_NE(error_of(good + "3, 1\n").find("line 3: expected"), std::string::npos);
  EXPECT_NE(error_of("1738.0, abc, 0.0, 3, 3, 1, 0, 0\n").find("line 1: bad GM"),
            std::string::npos);
  EXPECT_NE(error_of(good + "\n\n2, 0, 1e-5, 0\n").find("line 5: duplicate"), std::string::npos);
}

TEST(Gravity, FactoryNamesAndErrors) {
  const auto builtin = MakeGravityModel("builtin", -1);
  EXPECT_EQ(builtin->degree(), kBuiltinGravityDegree);
  EXPECT_EQ(builtin->gm(), kGM);
  EXPECT_NE(builtin->description().find("builtin"), std::string::npos);
  EXPECT_EQ(MakeGravityModel("builtin", 4)->degree(), 4);
  EXPECT_THROW(MakeGravityModel("builtin", kBuiltinGravityDegree + 1), ConfigError);
  EXPECT_THROW(MakeGravityModel("/no/such/field.cof", 10), DataError);
  // The builtin field at the surface: about 1.62 m/s^2 and J2 pulls towards the equator.
  const Eigen::Vector3d a = builtin->CalcAcceleration({0.0, 0.0, 1.738e6});
  EXPECT_NEAR(a.norm(), 1.623, 0.01);
}

TEST(Gravity, BuiltinMatchesFile) {
  TRNSIM_REQUIRE_SHARED_DATA("LP165P.cof");
  const SphericalHarmonicCoefficients file = ReadGravityCoefficients(Lp165pPath());
  const SphericalHarmonicCoefficients& builtin = BuiltinLp165pCoefficients();
  EXPECT_EQ(file.degree, 165);
  EXPECT_EQ(builtin.gm_m3ps2, file.gm_m3ps2);
  EXPECT_EQ(builtin.reference_radius_m, file.reference_radius_m);
  int compared = 0;
  for (int n = 0; n <= builtin.degree; ++n) {
    for (int m = 0; m <= n; ++m) {
      EXPECT_EQ(builtin.Cnm(n, m), file.Cnm(n, m)) << n << "," << m;
      EXPECT_EQ(builtin.Snm(n, m), file.Snm(n, m)) << n << "," << m;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 45);
  // And the models agree at degree 8.
  const auto from_file = MakeGravityModel(Lp165pPath().string(), 8);
  const Eigen::Vector3d p(1.2e6, 1.1e6, 0.5e6);
  EXPECT_EQ(from_file->CalcPotential(p), MakeGravityModel("builtin", 8)->CalcPotential(p));
}

}  // namespace
}  // namespace trnsim
