// The closed loop: the flight software flies on the navigation estimate,
// takes its onboard decisions on it, diverts on request, and receives the
// models' measurements; the scheduler's clocks tick exactly.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "env/gravity.h"
#include "env/terrain.h"
#include "sim/flight.h"
#include "sim/nav_tee.h"
#include "sim/targeter.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

constexpr double kDegToRadLocal = kPi / 180.0;

// The LSAM over the bare ellipsoid under point-mass gravity, approach
// azimuth 90 deg (East), the site at (0, 23.5) deg.
class LoopTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    gravity_ = MakeGravityModel("point-mass", 0).release();
    vehicle_ = new VehicleConfig(LoadVehicleFile(testing::SourceDir() / "data/vehicles/lsam.yaml"));
    L_ = new LandingFrame(0.0, 23.5 * kDegToRadLocal);
    FlightSimulator tsim(World(), OrbitConfig{}, DescentGuidanceConfig{}, TargetingOptions());
    TargetingConfig tc;
    const FlightPlan guess = CalcInitialGuess(tsim, tc, *vehicle_, FlightOptions{}.pdi_altitude_m,
                                              gravity_->gm(), OrbitConfig{}.initial_phase_rad,
                                              DescentGuidanceConfig{}.approach.gate_range_m);
    plan_ = new TargetingResult(SolveFlightPlan(tsim, tc, guess, [](const std::string&) {}));
  }
  static void TearDownTestSuite() {
    delete plan_;
    delete L_;
    delete vehicle_;
    delete gravity_;
  }
  static FlightWorld World() {
    FlightWorld w;
    w.gravity = gravity_;
    w.terrain = &terrain_;
    w.landing_frame = L_;
    w.site_height_m = 0.0;
    w.vehicle = vehicle_;
    return w;
  }
  static FlightOptions TargetingOptions() {
    FlightOptions o;
    o.stop_after = FlightPhase::kBraking;
    o.measure_periapsis = true;
    o.limit_propellant = false;
    return o;
  }
  static FlightResult FlyWith(const std::function<void(FlightSimulator&)>& configure,
                              const DescentGuidanceConfig& guidance = DescentGuidanceConfig{}) {
    EXPECT_TRUE(plan_->success) << plan_->message;
    FlightSimulator sim(World(), OrbitConfig{}, guidance, FlightOptions{});
    configure(sim);
    return sim.Fly(plan_->plan);
  }
  // A vector given in L, expressed in M.
  static Eigen::Vector3d InM(const Eigen::Vector3d& v_L) { return L_->R_ML() * v_L; }

  static inline GravityModel* gravity_ = nullptr;
  static inline VehicleConfig* vehicle_ = nullptr;
  static inline LandingFrame* L_ = nullptr;
  static inline TargetingResult* plan_ = nullptr;
  static inline const EllipsoidTerrain terrain_{};
};

TEST_F(LoopTest, PerfectNavigationEstimateIsTruthAtEveryStep) {
  std::vector<double> times;
  double max_error = 0.0;
  bool all_valid = true;
  double max_sigma = 0.0;
  const FlightResult r = FlyWith([&](FlightSimulator& sim) {
    sim.set_estimate_recorder([&](const NavEstimate& e, const SimState& truth, FlightPhase) {
      times.push_back(e.t_s);
      max_error = std::max(
          max_error, (e.p_MB_M - truth.head<3>()).norm() + (e.v_MB_M - truth.segment<3>(3)).norm());
      all_valid = all_valid && e.valid;
      max_sigma = std::max(max_sigma, e.CalcThreeSigma().maxCoeff());
    });
  });
  ASSERT_EQ(r.outcome, Outcome::kLanded) << r.reason;
  EXPECT_EQ(max_error, 0.0);
  EXPECT_EQ(max_sigma, 0.0);
  EXPECT_TRUE(all_valid);
  ASSERT_GT(times.size(), 100u);
  EXPECT_TRUE(std::is_sorted(times.begin(), times.end()));
  // One step per guidance tick (10 Hz) over the powered descent, plus one at each phase start.
  const double powered_s = r.FindEvent("touchdown")->t_s - r.FindEvent("pdi")->t_s;
  EXPECT_NEAR(static_cast<double>(times.size()), powered_s * 10.0, 5.0);
}

TEST_F(LoopTest, GatesAndGuidanceUseTheEstimate) {
  // The estimate is 10 m too high and 20 m too far East: the flight software
  // starts the vertical descent when it believes it is at 97 m (truth: 87 m)
  // and lands where it believes the site is (truth: 20 m West of it).
  const FlightResult r = FlyWith([&](FlightSimulator& sim) {
    sim.set_nav_error(InM(Eigen::Vector3d(20.0, 0.0, 10.0)), Eigen::Vector3d::Zero());
  });
  ASSERT_EQ(r.outcome, Outcome::kLanded) << r.reason;
  const EventRecord* ap = r.FindEvent("approach");
  const EventRecord* vd = r.FindEvent("vertical_descent");
  const EventRecord* td = r.FindEvent("touchdown");
  ASSERT_TRUE(ap && vd && td);
  // Checked at the 10 Hz steps: within one step of descent (< 10 m at the gate, < 1 m at 97 m).
  EXPECT_NEAR(r.FindEvent("pdi")->altitude_m, 19290.0, 5.0);  // PDI decided on the estimate
  EXPECT_NEAR(ap->altitude_m, 1190.0, 10.0);
  EXPECT_NEAR(vd->altitude_m, 87.0, 1.0);
  EXPECT_NEAR(td->p_L.x(), -20.0, 1.0);
  EXPECT_NEAR(td->p_L.y(), 0.0, 1.0);
  // The estimate is 10 m high, so the engine is never cut before the truth touchdown.
  EXPECT_TRUE(std::isnan(r.engine_cutoff_time_s));
}

TEST_F(LoopTest, ContactSensingLandsAtTheDesignSpeedWhateverTheHeightError) {
  // The estimate is 1.5 m (and 6 m) low: below an estimated height of zero
  // the vertical descent holds the touchdown speed until the legs touch.
  for (double low_m : {1.5, 6.0}) {
    const FlightResult r = FlyWith([&](FlightSimulator& sim) {
      sim.set_nav_error(InM(Eigen::Vector3d(0.0, 0.0, -low_m)), Eigen::Vector3d::Zero());
    });
    ASSERT_EQ(r.outcome, Outcome::kLanded) << r.reason;
    const EventRecord* td = r.FindEvent("touchdown");
    ASSERT_NE(td, nullptr);
    EXPECT_TRUE(std::isnan(r.engine_cutoff_time_s)) << low_m;
    EXPECT_NEAR(std::abs(td->v_L.z()), 0.8, 0.05) << low_m;
  }
}

TEST_F(LoopTest, EngineIsCutAtTouchdownDetection) {
  // Detection on the estimate: the estimate is 1.5 m low, the estimated
  // height reaches the cut-off height (-1 m) 0.5 m above the ground, the
  // engine is cut and the vehicle falls the rest: v = sqrt(0.8^2 + 2 g 0.5).
  DescentGuidanceConfig guidance;
  guidance.vertical_descent.touchdown_detection = TouchdownDetection::kEstimate;
  const FlightResult r = FlyWith(
      [&](FlightSimulator& sim) {
        sim.set_nav_error(InM(Eigen::Vector3d(0.0, 0.0, -1.5)), Eigen::Vector3d::Zero());
      },
      guidance);
  const EventRecord* td = r.FindEvent("touchdown");
  ASSERT_NE(td, nullptr) << r.reason;
  ASSERT_TRUE(std::isfinite(r.engine_cutoff_time_s));
  EXPECT_LT(r.engine_cutoff_time_s, td->t_s);
  const double g = gravity_->gm() / std::pow(Ellipsoid::Moon().a(), 2);
  // Detection at a step (0.1 s, 8 cm of descent) after the crossing: the drop
  // is 0.4-0.5 m, from a descent speed at or below the 0.8 m/s design.
  EXPECT_GT(std::abs(td->v_L.z()), std::sqrt(0.6 * 0.6 + 2.0 * g * 0.4));
  EXPECT_LT(std::abs(td->v_L.z()), std::sqrt(0.8 * 0.8 + 2.0 * g * 0.5) + 0.01);
}

TEST_F(LoopTest, DivertsCrossRangeAndLandsOnTheNewSite) {
  // 100 m cross-range (North, the approach flies East) at 500 m.
  const FlightResult nominal = FlyWith([](FlightSimulator&) {});
  const FlightResult r = FlyWith([](FlightSimulator& sim) {
    sim.set_divert(DivertRequest{500.0, Eigen::Vector2d(0.0, 100.0)});
  });
  ASSERT_EQ(r.outcome, Outcome::kLanded) << r.reason;
  ASSERT_EQ(r.diverts.size(), 1u);
  const RetargetResult& d = r.diverts[0];
  EXPECT_TRUE(d.accepted) << d.BriefReport();
  EXPECT_GT(d.delta_v_required_mps, 0.0);
  EXPECT_LT(d.delta_v_required_mps, d.delta_v_available_mps);
  EXPECT_GT(d.propellant_available_kg, d.propellant_required_kg);
  const EventRecord* td = r.FindEvent("touchdown");
  ASSERT_NE(td, nullptr);
  EXPECT_NEAR(td->p_L.x(), 0.0, 1.0);
  EXPECT_NEAR(td->p_L.y(), 100.0, 1.0);
  // The divert costs propellant.
  EXPECT_LT(r.final_state.y[6], nominal.final_state.y[6]);
}

TEST_F(LoopTest, DivertDeltaVPredictsTheFlownDescent) {
  // A divert to the same site right after the gate changes nothing; its
  // predicted delta-V is that of the approach and vertical descent flown.
  const FlightResult r = FlyWith([](FlightSimulator& sim) {
    sim.set_divert(DivertRequest{1199.0, Eigen::Vector2d::Zero()});
  });
  ASSERT_EQ(r.outcome, Outcome::kLanded) << r.reason;
  ASSERT_EQ(r.diverts.size(), 1u);
  const double flown = r.FindPhase(FlightPhase::kApproach)->delta_v_mps +
                       r.FindPhase(FlightPhase::kVerticalDescent)->delta_v_mps;
  EXPECT_NEAR(r.diverts[0].delta_v_required_mps, flown, 0.05 * flown);
}

TEST_F(LoopTest, UnreachableDivertIsRejectedAndTheOriginalSiteKept) {
  const FlightResult r = FlyWith([](FlightSimulator& sim) {
    sim.set_divert(DivertRequest{500.0, Eigen::Vector2d(0.0, 20000.0)});
  });
  ASSERT_EQ(r.outcome, Outcome::kLanded) << r.reason;
  ASSERT_EQ(r.diverts.size(), 1u);
  EXPECT_FALSE(r.diverts[0].accepted);
  EXPECT_FALSE(r.diverts[0].reason.empty());
  EXPECT_LT(r.FindEvent("touchdown")->p_L.head<2>().norm(), 1.0);
}

// A model that records its ticks and publishes an altimeter-like measurement.
class ClockModel final : public ScheduledModel {
 public:
  ClockModel(std::string name, double rate_hz, ModelSampling sampling)
      : name_(std::move(name)), period_(SimTime::PeriodOfRate(rate_hz)), sampling_(sampling) {}
  std::string name() const override { return name_; }
  SimTime period() const override { return period_; }
  bool RunsInPhase(FlightPhase p) const override {
    return p == FlightPhase::kBraking || p == FlightPhase::kApproach ||
           p == FlightPhase::kVerticalDescent;
  }
  ModelSampling sampling() const override { return sampling_; }
  std::vector<Measurement> Update(SimTime t, const KinematicState& truth, const TruthExtras& x,
                                  const ModelContext& ctx) override {
    ticks.push_back(t);
    phases.push_back(ctx.phase);
    state_time_error_s = std::max(state_time_error_s, std::abs(truth.t.seconds() - t.seconds()));
    specific_force.push_back(x.f_B_mps2.norm());
    AltimeterMeasurement m;
    m.sensor = name_;
    m.t = t;
    m.valid = true;
    return {m};
  }
  void Finish() override { finished = true; }
  long samples() const override { return static_cast<long>(ticks.size()); }

  std::vector<SimTime> ticks;
  std::vector<FlightPhase> phases;
  std::vector<double> specific_force;
  double state_time_error_s = 0.0;
  bool finished = false;

 private:
  std::string name_;
  SimTime period_;
  ModelSampling sampling_;
};

TEST_F(LoopTest, CoprimeRatesTickExactlyAndRestartAtPhaseBoundaries) {
  ClockModel a("a", 3.0, ModelSampling::kTick);  // period 333333 us
  ClockModel b("b", 7.0, ModelSampling::kTick);  // period 142857 us
  const FlightResult r = FlyWith([&](FlightSimulator& sim) { sim.set_models({&a, &b}); });
  ASSERT_EQ(r.outcome, Outcome::kLanded) << r.reason;
  for (const ClockModel* m : {&a, &b}) {
    ASSERT_GT(m->ticks.size(), 100u);
    const int64_t p = m->period().us();
    for (size_t i = 0; i < m->ticks.size(); ++i) {
      EXPECT_EQ(m->ticks[i].us() % p, 0) << m->name() << " tick " << i;
      if (i > 0 && m->phases[i] == m->phases[i - 1]) {
        EXPECT_EQ((m->ticks[i] - m->ticks[i - 1]).us(), p) << m->name() << " tick " << i;
      }
    }
    // The first tick of each phase is the first multiple after the phase start.
    for (const char* ev : {"pdi", "approach", "vertical_descent"}) {
      const double t0 = r.FindEvent(ev)->t_s;
      const auto first = std::find_if(m->ticks.begin(), m->ticks.end(),
                                      [&](SimTime t) { return t.seconds() > t0; });
      ASSERT_NE(first, m->ticks.end());
      EXPECT_LE(first->seconds() - t0, p * 1e-6 + 1e-9) << m->name() << " after " << ev;
    }
    // The integrator stops at the ticks: the state is at the tick time.
    EXPECT_LT(m->state_time_error_s, 1e-9);
  }
  // Every published measurement reaches the flight software, except those
  // after its last step.
  EXPECT_GE(r.measurements_delivered, static_cast<long>(a.ticks.size() + b.ticks.size()) - 2);
}

TEST_F(LoopTest, DenseOutputModelsDoNotCutTheSteps) {
  const FlightResult plain = FlyWith([](FlightSimulator&) {});
  ClockModel imu("imu", 100.0, ModelSampling::kDenseOutput);
  const FlightResult r = FlyWith([&](FlightSimulator& sim) { sim.set_models({&imu}); });
  ASSERT_EQ(r.outcome, Outcome::kLanded) << r.reason;
  // Same integration, same result, and 100 samples a second over the powered descent.
  EXPECT_EQ(r.steps, plain.steps);
  EXPECT_EQ(r.final_state.y, plain.final_state.y);
  const double powered_s = r.FindEvent("touchdown")->t_s - r.FindEvent("pdi")->t_s;
  EXPECT_NEAR(static_cast<double>(imu.ticks.size()), powered_s * 100.0, 2.0);
  for (size_t i = 0; i < imu.ticks.size(); ++i) EXPECT_EQ(imu.ticks[i].us() % 10000, 0);
  // Thrust acceleration seen in the powered phases: between 10 % and 100 %
  // of the rated thrust over the mass.
  for (double f : imu.specific_force) {
    EXPECT_GT(f, 0.1 * vehicle_->thrust_at(1.0) / vehicle_->mass_kg);
    EXPECT_LT(f, vehicle_->thrust_at(1.0) / vehicle_->dry_mass_kg());
  }
}

// The tee (nav.baseline): both estimators get every measurement in order and
// every estimate request at the same time; the flight software gets the
// flying one's estimate.
class RecordingNav final : public NavSource {
 public:
  explicit RecordingNav(double offset_m) : offset_m_(offset_m) {}
  std::string name() const override { return "recording"; }
  void Process(const Measurement& m) override {
    seen.push_back(std::visit([](const auto& x) { return x.t.seconds(); }, m));
  }
  NavEstimate CalcEstimate(double t_s) override {
    asked.push_back(t_s);
    NavEstimate e;
    e.t_s = t_s;
    e.valid = true;
    e.p_MB_M = Eigen::Vector3d::Constant(offset_m_);
    return e;
  }
  std::vector<double> seen, asked;

 private:
  double offset_m_;
};

TEST(NavTee, BothSeeEverythingAndTheFlyingOneFlies) {
  RecordingNav flying(1.0), baseline(2.0);
  NavTee tee(flying, baseline);
  for (int i = 0; i < 5; ++i) {
    AltimeterMeasurement a;
    a.t = SimTime::FromSeconds(0.2 * i);
    a.valid = true;
    tee.Process(a);
    const NavEstimate e = tee.CalcEstimate(0.2 * i + 0.1);
    EXPECT_EQ(e.p_MB_M.x(), 1.0);
    EXPECT_EQ(tee.last_baseline_estimate().p_MB_M.x(), 2.0);
    EXPECT_EQ(tee.last_baseline_estimate().t_s, 0.2 * i + 0.1);
  }
  EXPECT_EQ(flying.seen, baseline.seen);
  EXPECT_EQ(flying.asked, baseline.asked);
  EXPECT_EQ(flying.seen.size(), 5u);
  EXPECT_FALSE(tee.is_continuous());
}

}  // namespace
}  // namespace trnsim
