// Monte Carlo campaigns without the CLI: the statistics against closed forms,
// the dispersions' draws against their distributions, the dispersion
// errors, and the aggregation of run folders.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "core/errors.h"
#include "core/output.h"
#include "core/rng.h"
#include "sensors/imu.h"
#include "sim/dispersion.h"
#include "sim/montecarlo/campaign.h"
#include "sim/montecarlo/statistics.h"
#include "sim/scenario.h"
#include "tests/sensors/stats_util.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

// --- statistics ---

TEST(McStatistics, PercentilesInterpolateBetweenOrderStatistics) {
  std::vector<double> x;
  for (int i = 100; i >= 0; --i) x.push_back(i);  // unsorted on purpose
  EXPECT_DOUBLE_EQ(CalcPercentile(x, 50.0), 50.0);
  EXPECT_DOUBLE_EQ(CalcPercentile(x, 99.0), 99.0);
  EXPECT_DOUBLE_EQ(CalcPercentile(x, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(CalcPercentile(x, 100.0), 100.0);
  // (n - 1) q / 100 = 3 * 0.99 = 2.97: 3 + 0.97 * (4 - 3).
  EXPECT_DOUBLE_EQ(CalcPercentile({4.0, 1.0, 3.0, 2.0}, 99.0), 3.97);
  EXPECT_DOUBLE_EQ(CalcPercentile({4.0, 1.0, 3.0, 2.0}, 50.0), 2.5);
  EXPECT_TRUE(std::isnan(CalcPercentile({}, 50.0)));
}

TEST(McStatistics, SampleStatsMatchClosedForms) {
  const SampleStats s = CalcSampleStats({2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0});
  EXPECT_EQ(s.count, 8);
  EXPECT_DOUBLE_EQ(s.mean, 5.0);
  EXPECT_NEAR(s.sigma, std::sqrt(32.0 / 7.0), 1e-12);  // sum of squares 32, n - 1 = 7
  EXPECT_DOUBLE_EQ(s.min, 2.0);
  EXPECT_DOUBLE_EQ(s.max, 9.0);
  EXPECT_DOUBLE_EQ(s.p50, 4.5);
  const SampleStats one = CalcSampleStats({3.0});
  EXPECT_DOUBLE_EQ(one.sigma, 0.0);
  EXPECT_TRUE(std::isnan(CalcSampleStats({}).mean));
}

TEST(McStatistics, EllipseOfSymmetricPointsIsClosedForm) {
  // c +- a u and c +- b v: covariance (2 a^2 u u^T + 2 b^2 v v^T) / 3.
  const double a = 30.0, b = 10.0, theta = 30.0 * M_PI / 180.0;
  const Eigen::Vector2d c(5.0, -2.0);
  const Eigen::Vector2d u(std::cos(theta), std::sin(theta));
  const Eigen::Vector2d v(-std::sin(theta), std::cos(theta));
  const ErrorEllipse e = CalcErrorEllipse({c + a * u, c - a * u, c + b * v, c - b * v}, 3.0);
  EXPECT_NEAR(e.mean.x(), c.x(), 1e-12);
  EXPECT_NEAR(e.mean.y(), c.y(), 1e-12);
  EXPECT_NEAR(e.semi_major_m, 3.0 * std::sqrt(2.0 * a * a / 3.0), 1e-9);
  EXPECT_NEAR(e.semi_minor_m, 3.0 * std::sqrt(2.0 * b * b / 3.0), 1e-9);
  EXPECT_NEAR(e.angle_deg, 30.0, 1e-9);
  const Eigen::Matrix2d cov = (2 * a * a * u * u.transpose() + 2 * b * b * v * v.transpose()) / 3.0;
  EXPECT_TRUE(testing::CompareMatrices(e.covariance, cov, 1e-9));
  // The major axis at -60 deg is reported as such (range (-90, 90]).
  const Eigen::Vector2d u2(std::cos(-M_PI / 3), std::sin(-M_PI / 3));
  EXPECT_NEAR(CalcErrorEllipse({a * u2, -a * u2, b * v, -b * v}).angle_deg, -60.0, 1e-9);
}

TEST(McStatistics, EllipseOfGaussianPointsHasTheirSigmas) {
  // 20000 draws with sigma 40 m along 120 deg and 15 m across: the squared
  // semi-axes / 9 are sample variances along the principal axes (chi-square
  // 99 % intervals), and about 98.9 % of the points lie inside.
  Rng rng(7);
  const double s1 = 40.0, s2 = 15.0, th = 120.0 * M_PI / 180.0;
  const Eigen::Vector2d u(std::cos(th), std::sin(th)), v(-std::sin(th), std::cos(th));
  std::vector<Eigen::Vector2d> p;
  const size_t n = 20000;
  for (size_t i = 0; i < n; ++i) p.push_back(s1 * rng.Normal() * u + s2 * rng.Normal() * v);
  const ErrorEllipse e = CalcErrorEllipse(p, 3.0);
  const auto i1 = testing::SampleStdInterval99(s1, n);
  const auto i2 = testing::SampleStdInterval99(s2, n);
  EXPECT_GT(e.semi_major_m / 3.0, i1.lo);
  EXPECT_LT(e.semi_major_m / 3.0, i1.hi);
  EXPECT_GT(e.semi_minor_m / 3.0, i2.lo);
  EXPECT_LT(e.semi_minor_m / 3.0, i2.hi);
  EXPECT_NEAR(e.angle_deg, 120.0 - 180.0, 1.0);
  // Inside fraction: binomial, 99 % interval around 1 - exp(-4.5).
  const Eigen::Matrix2d inv = e.covariance.inverse();
  int inside = 0;
  for (const auto& q : p) inside += (q - e.mean).dot(inv * (q - e.mean)) <= 9.0;
  const double pin = 1.0 - std::exp(-4.5);
  const double sd = std::sqrt(pin * (1 - pin) / n);
  EXPECT_NEAR(static_cast<double>(inside) / n, pin, testing::kZ99 * sd + 1e-3);
}

TEST(McStatistics, NeesBandMatchesTheReference) {
  // REFERENCE.md "Filter consistency": n = 6, M = 50: [5.08, 7.00]; n = 3: [2.36, 3.72].
  const NeesBand b6 = CalcNeesBand(50, 6, 0.95);
  EXPECT_NEAR(b6.lo, 5.08, 0.01);
  EXPECT_NEAR(b6.hi, 7.00, 0.01);
  const NeesBand b3 = CalcNeesBand(50, 3, 0.95);
  EXPECT_NEAR(b3.lo, 2.36, 0.01);
  EXPECT_NEAR(b3.hi, 3.72, 0.01);
}

TEST(McStatistics, MeanNeesOfARecord) {
  const fs::path dir = testing::MakeTempDir("nees");
  const fs::path csv = dir / "estimate.csv";
  {
    std::ofstream o(csv);
    o << "t_s,phase,px_m,py_m,pz_m,vx_mps,vy_mps,vz_mps,px_3sigma_m,py_3sigma_m,pz_3sigma_m,"
         "vx_3sigma_mps,vy_3sigma_mps,vz_3sigma_mps,valid,err_px_m,err_py_m,err_pz_m,"
         "err_vx_mps,err_vy_mps,err_vz_mps\n";
    // sigma 1 everywhere, errors 1: NEES 6; errors 2 on x only with sigma 2: NEES 1 + 5.
    o << "0,braking,0,0,0,0,0,0,3,3,3,3,3,3,1,1,1,1,1,1,1\n";
    o << "1,braking,0,0,0,0,0,0,6,3,3,3,3,3,1,2,1,1,1,1,-1\n";
    o << "2,braking,0,0,0,0,0,0,3,3,3,3,3,3,0,9,9,9,9,9,9\n";  // invalid: skipped
    o << "3,braking,0,0,0,0,0,0,0,0,0,0,0,0,1,0,0,0,0,0,0\n";  // no covariance: skipped
    // sigma 0.5 on vz, error 1.5: 9 + 5.
    o << "4,braking,0,0,0,0,0,0,3,3,3,3,3,1.5,1,1,1,1,1,1,1.5\n";
  }
  EXPECT_NEAR(CalcMeanNees(csv), (6.0 + 6.0 + 14.0) / 3.0, 1e-12);
  {
    std::ofstream o(csv);
    o << "t_s,phase,px_m,py_m,pz_m,vx_mps,vy_mps,vz_mps,px_3sigma_m,py_3sigma_m,pz_3sigma_m,"
         "vx_3sigma_mps,vy_3sigma_mps,vz_3sigma_mps,valid,err_px_m,err_py_m,err_pz_m,"
         "err_vx_mps,err_vy_mps,err_vz_mps\n";
    o << "3,braking,0,0,0,0,0,0,0,0,0,0,0,0,1,0,0,0,0,0,0\n";
  }
  EXPECT_TRUE(std::isnan(CalcMeanNees(csv)));  // perfect navigation
}

// --- dispersions ---

ConfigNode ScenarioWith(const std::string& dispersions) {
  std::string text = ReadTextFile(testing::SourceDir() / "data/scenarios/nominal_lsam.yaml");
  text += "dispersions:\n" + dispersions;
  return ConfigNode::LoadString(text, "test.yaml", testing::SourceDir() / "data/scenarios");
}

std::string ErrorOf(const std::string& dispersions) {
  try {
    const ConfigNode root = ScenarioWith(dispersions);
    const auto d = LoadDispersions(root);
    (void)LoadScenario(ApplyDispersions(root, d, 0));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(McDispersions, BadInputIsAConfigErrorNamingTheKey) {
  EXPECT_NE(ErrorOf("  vehicle.mass_kg: {normal: {mean: 1, sigma: -1}}\n")
                .find("dispersions.vehicle.mass_kg.normal.sigma"),
            std::string::npos);
  EXPECT_NE(ErrorOf("  site.lat_deg: {uniform: {min: 1, max: 0}}\n")
                .find("dispersions.site.lat_deg.uniform.max"),
            std::string::npos);
  EXPECT_NE(ErrorOf("  nosuch.thing: {fixed: 1}\n").find("dispersions.nosuch.thing"),
            std::string::npos);
  // A new key in an existing mapping reaches the loader, which rejects it.
  EXPECT_NE(ErrorOf("  vehicle.mass_kgg: {fixed: 1}\n").find("vehicle.mass_kgg"),
            std::string::npos);
  EXPECT_NE(ErrorOf("  site.lat_deg: {normal: {mean: 0, sigma: 1}, fixed: 2}\n")
                .find("dispersions.site.lat_deg"),
            std::string::npos);
  EXPECT_NE(ErrorOf("  site.lat_deg: {gauss: {mean: 0, sigma: 1}}\n").find("site.lat_deg"),
            std::string::npos);
  EXPECT_NE(ErrorOf("  site: {fixed: 1}\n").find("dispersions.site"), std::string::npos);
  EXPECT_EQ(ErrorOf("  site.lat_deg: {normal: {mean: 0, sigma: 0.01}}\n"), "no error");
}

TEST(McDispersions, RunIsAPureFunctionOfSeedAndIndex) {
  const ConfigNode root = ScenarioWith(
      "  vehicle.mass_kg: {normal: {mean: 42284, sigma: 100}}\n"
      "  terrain.layers.0.procedural.seed: {uniform: {min: 1, max: 1000}}\n"
      "  sensors.altimeter.bias_sigma_m: {fixed: 2.5}\n"
      "  orbit.initial_phase_deg: {uniform: {min: 239.9, max: 240.1}}\n");
  const auto d = LoadDispersions(root);
  ASSERT_EQ(d.size(), 4u);
  std::vector<DrawnValue> a, b, c;
  const std::string t3 = ApplyDispersions(root, d, 3, &a).Dump();
  EXPECT_EQ(ApplyDispersions(root, d, 3, &b).Dump(), t3);
  EXPECT_NE(ApplyDispersions(root, d, 4, &c).Dump(), t3);
  ASSERT_EQ(a.size(), 4u);
  for (size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k].text, b[k].text);
  // The root is untouched: vehicle is still the file path.
  std::string veh;
  EXPECT_TRUE(root.FindScalar("vehicle", &veh));
  EXPECT_EQ(veh, "../vehicles/lsam.yaml");
  // The draws reach the loaded scenario (the vehicle file is read into the tree).
  const ScenarioConfig sc = LoadScenario(ApplyDispersions(root, d, 3));
  EXPECT_EQ(sc.run_index, 3u);
  EXPECT_DOUBLE_EQ(sc.vehicle.mass_kg, a[0].value);
  EXPECT_EQ(a[1].value, std::floor(a[1].value));  // the seed is an integer
  EXPECT_EQ(sc.terrain.layers.at(0).procedural.seed, static_cast<uint64_t>(a[1].value));
  EXPECT_NEAR(sc.orbit.initial_phase_rad * 180.0 / M_PI, a[3].value, 1e-9);
  EXPECT_EQ(a[2].text, "2.5");
  ASSERT_TRUE(sc.sensors.has_value());
  std::string alt_bias;
  EXPECT_TRUE(ApplyDispersions(root, d, 3).FindScalar("sensors.altimeter.bias_sigma_m", &alt_bias));
  EXPECT_EQ(alt_bias, "2.5");
}

TEST(McDispersions, SensorSpecificationFilesAreReadIntoTheTree) {
  std::string text = ReadTextFile(testing::SourceDir() / "data/scenarios/nominal_lsam.yaml");
  const size_t pos = text.find("sensors:\n");
  ASSERT_NE(pos, std::string::npos);
  text.insert(pos + 9, "  imu:\n    sensor: ../sensors/imu.yaml\n");
  text += "dispersions:\n  sensors.imu.sensor.accel_bias_ug: {fixed: 123}\n";
  const ConfigNode root =
      ConfigNode::LoadString(text, "test.yaml", testing::SourceDir() / "data/scenarios");
  const ConfigNode tree = ApplyDispersions(root, LoadDispersions(root), 0);
  const ScenarioConfig sc = LoadScenario(tree);
  ASSERT_TRUE(sc.sensors.has_value());
  const ConfigNode imu = sc.sensors->Child("imu");
  ASSERT_TRUE(imu.HasMap("sensor"));
  EXPECT_DOUBLE_EQ(LoadImuConfig(imu.Child("sensor")).accel_bias_ug, 123.0);
}

// Kolmogorov-Smirnov statistic of a sample against a CDF.
template <typename Cdf>
double KsStatistic(std::vector<double> x, Cdf cdf) {
  std::sort(x.begin(), x.end());
  const double n = static_cast<double>(x.size());
  double d = 0.0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double f = cdf(x[i]);
    d = std::max({d, (i + 1) / n - f, f - i / n});
  }
  return d;
}
constexpr double kKs99 = 1.6276;  // the 99 % point of the Kolmogorov distribution

TEST(McDispersions, NormalDrawsFollowTheirDistribution) {
  Dispersion d;
  d.key = "vehicle.mass_kg";
  d.kind = DispersionKind::kNormal;
  d.a = 42284.0;
  d.b = 100.0;
  const size_t n = 4000;
  std::vector<double> x;
  for (size_t i = 0; i < n; ++i) x.push_back(DrawDispersion(d, 1, i));
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= n;
  EXPECT_NEAR(mean, d.a, testing::kZ99 * d.b / std::sqrt(static_cast<double>(n)));
  const auto iv = testing::SampleStdInterval99(d.b, n);
  EXPECT_GT(testing::SampleStd(x), iv.lo);
  EXPECT_LT(testing::SampleStd(x), iv.hi);
  const double ks = KsStatistic(
      x, [&](double v) { return 0.5 * std::erfc(-(v - d.a) / (d.b * std::sqrt(2.0))); });
  EXPECT_LT(ks * std::sqrt(static_cast<double>(n)), kKs99);
  // Another key is another stream.
  Dispersion other = d;
  other.key = "vehicle.main_engine.thrust_n";
  EXPECT_NE(DrawDispersion(other, 1, 0), DrawDispersion(d, 1, 0));
}

TEST(McDispersions, UniformDrawsFollowTheirDistribution) {
  Dispersion d;
  d.key = "site.lat_deg";
  d.kind = DispersionKind::kUniform;
  d.a = -2.0;
  d.b = 3.0;
  const size_t n = 5000;
  const int bins = 10;
  std::vector<double> x;
  std::vector<int> count(bins, 0);
  for (size_t i = 0; i < n; ++i) {
    const double v = DrawDispersion(d, 5, i);
    ASSERT_GE(v, d.a);
    ASSERT_LT(v, d.b);
    x.push_back(v);
    ++count[std::min(bins - 1, static_cast<int>((v - d.a) / (d.b - d.a) * bins))];
  }
  double chi2 = 0.0;
  const double expected = static_cast<double>(n) / bins;
  for (int c : count) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, testing::ChiSquareQuantile(bins - 1, 2.3263));  // one-sided 99 %
  EXPECT_LT(KsStatistic(x, [&](double v) { return (v - d.a) / (d.b - d.a); }) *
                std::sqrt(static_cast<double>(n)),
            kKs99);
}

TEST(McDispersions, IntegerUniformDrawsCoverTheRange) {
  Dispersion d;
  d.key = "terrain.layers.0.procedural.seed";
  d.kind = DispersionKind::kUniform;
  d.integer = true;
  d.a = 10.0;
  d.b = 14.0;
  std::vector<int> count(5, 0);
  const size_t n = 5000;
  for (size_t i = 0; i < n; ++i) {
    const double v = DrawDispersion(d, 1, i);
    ASSERT_EQ(v, std::floor(v));
    ASSERT_GE(v, 10.0);
    ASSERT_LE(v, 14.0);
    ++count[static_cast<int>(v) - 10];
  }
  double chi2 = 0.0;
  for (int c : count) chi2 += (c - n / 5.0) * (c - n / 5.0) / (n / 5.0);
  EXPECT_LT(chi2, testing::ChiSquareQuantile(4, 2.3263));
}

// --- aggregation ---

TEST(McAggregate, HdaBlocksArePooledAcrossRuns) {
  const fs::path dir = testing::MakeTempDir("mc_aggregate_hda");
  WriteFileAtomically(dir / "campaign.json",
                      R"({"scenario": "s.yaml", "seed": 3, "runs": 3, "dispersions": []})");
  auto run = [&](int i, const std::string& hda) {
    fs::create_directories(dir / "runs" / CampaignRunName(i));
    WriteFileAtomically(dir / "runs" / CampaignRunName(i) / "summary.json",
                        R"({"outcome": "landed", "hda": )" + hda + "}");
  };
  auto cells = [](int tp, int fn, int fp, int tn) {
    return R"("cells": {"true_positive": )" + std::to_string(tp) + R"(, "false_negative": )" +
           std::to_string(fn) + R"(, "false_positive": )" + std::to_string(fp) +
           R"(, "true_negative": )" + std::to_string(tn) + R"(, "no_data": 0})";
  };
  run(0, R"({"status": "ok", "site_truly_safe": true, "false_negative_rate": 0.010989, )"
         R"("false_positive_rate": 0.011, )" +
             cells(90, 1, 10, 899) + "}");
  run(1, R"({"status": "ok", "site_truly_safe": false, "false_negative_rate": 0.0909, )"
         R"("false_positive_rate": 0.0, )" +
             cells(50, 5, 0, 945) + "}");
  run(2, R"({"status": "failed", "site_truly_safe": false})");
  AggregateCampaign(dir);
  const nlohmann::json j = nlohmann::json::parse(ReadTextFile(dir / "mc_summary.json"));
  const nlohmann::json& h = j.at("hda");
  EXPECT_EQ(h["runs"], 3);
  EXPECT_EQ(h["ok"], 2);
  EXPECT_EQ(h["failed"], 1);
  EXPECT_EQ(h["site_truly_safe"], 1);
  EXPECT_NEAR(h["site_truly_safe_fraction"].get<double>(), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(h["ok_site_truly_safe_fraction"].get<double>(), 0.5, 1e-12);
  EXPECT_EQ(h["ok_runs_with_an_unsafe_site"], nlohmann::json::array({1}));
  EXPECT_NEAR(h["false_negative_rate"]["pooled"].get<double>(), 6.0 / 146.0, 1e-12);
  EXPECT_EQ(h["false_negative_rate"]["runs_above_1pct"], 2);
  EXPECT_NEAR(h["false_positive_rate"]["pooled"].get<double>(), 10.0 / 1854.0, 1e-12);
  // A campaign without HDA has no block.
  const fs::path plain = testing::MakeTempDir("mc_aggregate_plain");
  WriteFileAtomically(plain / "campaign.json",
                      R"({"scenario": "s.yaml", "seed": 3, "runs": 1, "dispersions": []})");
  fs::create_directories(plain / "runs" / CampaignRunName(0));
  WriteFileAtomically(plain / "runs" / CampaignRunName(0) / "summary.json",
                      R"({"outcome": "crashed"})");
  AggregateCampaign(plain);
  EXPECT_FALSE(nlohmann::json::parse(ReadTextFile(plain / "mc_summary.json")).contains("hda"));
}

}  // namespace
}  // namespace trnsim
