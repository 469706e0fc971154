#include "sim/flight.h"

#include "sim/flight_software.h"
#include "sim/perfect_nav.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace trnsim {
namespace {

constexpr std::array<std::pair<Outcome, const char*>, 8> kOutcomeNames{{
    {Outcome::kLanded, "landed"},
    {Outcome::kCrashed, "crashed"},
    {Outcome::kOutOfPropellant, "out_of_propellant"},
    {Outcome::kNoPdi, "no_pdi"},
    {Outcome::kGateMissed, "gate_missed"},
    {Outcome::kTargetingFailed, "targeting_failed"},
    {Outcome::kTimeout, "timeout"},
    {Outcome::kStopped, "stopped"},
}};

double Altitude(const Eigen::Vector3d& p) { return Ellipsoid::Moon().CalcGeodetic(p).alt_m; }
double Altitude(const SimState& y) { return Altitude(Eigen::Vector3d(y.head<3>())); }

// Body attitude for 3DOF: body z along the thrust axis (local up when the
// engine is off), x towards the horizontal velocity.
Eigen::Matrix3d AttitudeFrom(const Eigen::Vector3d& z_dir_M, const Eigen::Vector3d& v_M) {
  const Eigen::Vector3d z = z_dir_M.normalized();
  Eigen::Vector3d x = v_M - v_M.dot(z) * z;
  if (x.norm() < 1e-9) {
    x = z.unitOrthogonal();
  }
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

}  // namespace

std::string OutcomeToString(Outcome outcome) {
  for (const auto& [o, n] : kOutcomeNames) {
    if (o == outcome) return n;
  }
  return "unknown";
}

Outcome StringToOutcome(std::string_view name) {
  for (const auto& [o, n] : kOutcomeNames) {
    if (name == n) return o;
  }
  throw std::invalid_argument("unknown outcome '" + std::string(name) + "'");
}

std::string BurnModelToString(BurnModel model) {
  return model == BurnModel::kImpulsive ? "impulsive" : "finite";
}

BurnModel StringToBurnModel(std::string_view name) {
  if (name == "impulsive") return BurnModel::kImpulsive;
  if (name == "finite") return BurnModel::kFinite;
  throw std::invalid_argument("unknown burn model '" + std::string(name) + "' (impulsive, finite)");
}

const EventRecord* FlightResult::FindEvent(std::string_view name) const {
  for (const auto& e : events) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

const PhaseStats* FlightResult::FindPhase(FlightPhase phase) const {
  for (const auto& p : phases) {
    if (p.phase == phase) return &p;
  }
  return nullptr;
}

SimState CalcStateDerivative(const GravityModel& gravity, const SimState& s, double thrust_n,
                             const Eigen::Vector3d& u_M, double mass_flow_kgps) {
  static const Eigen::Vector3d w = MoonAngularVelocity();
  SimState d;
  const Eigen::Vector3d p = s.head<3>();
  const Eigen::Vector3d v = s.segment<3>(3);
  const double m = s[6];
  d.head<3>() = v;
  d.segment<3>(3) = gravity.CalcAcceleration(p) - 2.0 * w.cross(v) - w.cross(w.cross(p));
  if (thrust_n > 0.0) {
    d.segment<3>(3) += (thrust_n / m) * u_M;
    d[6] = -mass_flow_kgps;
    d[7] = thrust_n / m;
  } else {
    d[6] = 0.0;
    d[7] = 0.0;
  }
  return d;
}

SimState CalcInitialState(const OrbitConfig& orbit, const LandingFrame& L, double azimuth_rad,
                          double mass_kg, double gm) {
  const double r = Ellipsoid::Moon().a() + orbit.altitude_m;
  const double v_c = std::sqrt(gm / r);
  // Estimated arrival time: the mean motion of the orbit over the initial phase.
  const double n = std::sqrt(gm / (r * r * r));
  const double t_arr =
      orbit.arrival_time_s >= 0 ? orbit.arrival_time_s : orbit.initial_phase_rad / n;
  const Eigen::Matrix3d R_IM = CalcRotationIM(t_arr);
  const Eigen::Vector3d u_site_I = R_IM * L.p_ML_M().normalized();
  const Eigen::Vector3d e_dr_L(std::sin(azimuth_rad), std::cos(azimuth_rad), 0.0);
  Eigen::Vector3d e_I = R_IM * (L.R_ML() * e_dr_L);
  e_I = (e_I - e_I.dot(u_site_I) * u_site_I).normalized();
  // At t = 0 the vehicle is initial_phase_rad before the site point of the orbit.
  const double th = -orbit.initial_phase_rad;
  const Eigen::Vector3d p_I = r * (std::cos(th) * u_site_I + std::sin(th) * e_I);
  const Eigen::Vector3d v_I = v_c * (-std::sin(th) * u_site_I + std::cos(th) * e_I);
  // I and M are aligned at t = 0.
  SimState y;
  y.head<3>() = p_I;
  y.segment<3>(3) = v_I - MoonAngularVelocity().cross(p_I);
  y[6] = mass_kg;
  y[7] = 0.0;
  return y;
}

FlightSimulator::FlightSimulator(const FlightWorld& world, const OrbitConfig& orbit,
                                 const DescentGuidanceConfig& guidance,
                                 const FlightOptions& options)
    : world_(world), orbit_(orbit), guidance_config_(guidance), options_(options) {
  if (!world_.gravity || !world_.terrain || !world_.landing_frame || !world_.vehicle) {
    throw std::invalid_argument("FlightSimulator: incomplete world");
  }
  if (!world_.guidance_gravity) world_.guidance_gravity = world_.gravity;
  y0_ = CalcInitialState(orbit_, *world_.landing_frame, guidance_config_.approach.azimuth_rad,
                         world_.vehicle->mass_kg, world_.gravity->gm());
}

namespace {

// One flight: the truth state and its held command, the flight software, the
// scheduler's clocks and the result being built. FlightSimulator::Fly creates
// one per call and runs the phase sequence below.
class Flight {
 public:
  Flight(const FlightWorld& world, const DescentGuidanceConfig& gcfg, const FlightOptions& options,
         const SimState& y0, const std::vector<ScheduledModel*>& models, NavSource* nav,
         const std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& nav_error,
         const std::optional<DivertRequest>& divert,
         const std::function<void(const FlightSample&)>& recorder,
         const std::function<void(const NavEstimate&, const SimState&, FlightPhase)>&
             estimate_recorder,
         const std::function<void(double, FlightPhase)>& progress,
         const std::function<void(FlightPhase, double, const SimState&)>& phase_listener,
         const FaultConfig& faults)
      : world_(world),
        veh_(*world.vehicle),
        L_(*world.landing_frame),
        terrain_(*world.terrain),
        gcfg_(gcfg),
        options_(options),
        models_(models),
        recorder_(recorder),
        estimate_recorder_(estimate_recorder),
        progress_(progress),
        phase_listener_(phase_listener),
        faults_(faults),
        y_(y0),
        guidance_(gcfg_, L_, world.site_height_m, *world.guidance_gravity, MakeLimits(veh_)),
        perfect_(MakePerfectNav(nav_error)),
        nav_(nav ? *nav : static_cast<NavSource&>(perfect_)),
        continuous_nav_(nav_.is_continuous()),
        fsw_(nav_, guidance_, world.onboard_map ? *world.onboard_map : *world.terrain),
        coast_(options.coast_integrator),
        powered_(options.powered_integrator),
        traj_sampler_{0, SimTime::PeriodOfRate(options.output_rate_hz).us(),
                      [this](double ts, const SimState& s) { Emit(ts, s); }} {
    u_M_ = y_.head<3>().normalized();
    powered_.set_next_step_s(0.1);
    // Clock 0: the flight-software step; clocks 1..: the tick-sampled models.
    std::vector<int64_t> periods{SimTime::PeriodOfRate(gcfg_.rate_hz).us()};
    for (ScheduledModel* m : models_) {
      if (m->sampling() == ModelSampling::kTick) {
        tick_models_.push_back(m);
        periods.push_back(m->period().us());
      } else {
        dense_models_.push_back(m);
      }
    }
    schedule_ = TickSchedule(periods);
    dense_samplers_.reserve(dense_models_.size());
    for (size_t i = 0; i < dense_models_.size(); ++i) {
      ScheduledModel* m = dense_models_[i];
      dense_samplers_.push_back(
          DenseSampler{m->period().us(), m->period().us(),
                       [this, m](double ts, const SimState& s) { UpdateModel(m, ts, s); }});
    }
    samplers_.push_back(&traj_sampler_);
    for (DenseSampler& d : dense_samplers_) samplers_.push_back(&d);
    if (divert_ = divert; divert_) fsw_.RequestDivertAt(divert_->at_height_m, divert_->site_en_L);
    fsw_.set_estimate_listener([this](const NavEstimate& e) {
      if (estimate_recorder_) estimate_recorder_(e, y_, phase_);
    });
    // The onboard propellant bookkeeping: the integral of the commanded mass
    // flow, which the simulated engine follows exactly, so the state's mass.
    fsw_.set_mass_source([this] { return y_[6]; });
  }

  FlightResult Run(const FlightPlan& plan);
  FlightSoftware& flight_software() { return fsw_; }

 private:
  PerfectNav MakePerfectNav(
      const std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& nav_error) {
    PerfectNav nav([this](double /*t_s*/) { return y_; });
    if (nav_error) nav.set_error(nav_error->first, nav_error->second);
    return nav;
  }
  static ThrustLimits MakeLimits(const VehicleConfig& veh) {
    ThrustLimits limits;
    limits.rated_thrust_n = veh.thrust_at(1.0);
    limits.throttle_min = veh.main_engine.throttle_min;
    limits.throttle_max = veh.main_engine.throttle_max;
    limits.dry_mass_kg = veh.dry_mass_kg();
    limits.exhaust_velocity_mps = veh.exhaust_velocity_mps();
    return limits;
  }

  // --- truth -------------------------------------------------------------
  SimState Derivative(const SimState& s) const {
    return CalcStateDerivative(*world_.gravity, s, thrust_, u_M_,
                               thrust_ > 0.0 ? veh_.mass_flow_kgps(thrust_) : 0.0);
  }
  KinematicState TruthAt(double ts, const SimState& s) const {
    KinematicState k;
    k.t = SimTime::FromSeconds(ts);
    k.p_MB_M = s.head<3>();
    k.v_MB_M = s.segment<3>(3);
    k.R_MB = AttitudeFrom(thrust_ > 0 ? u_M_ : Eigen::Vector3d(s.head<3>()), k.v_MB_M);
    return k;
  }
  FlightSample MakeSample(double ts, const SimState& s) const {
    FlightSample fs;
    fs.t_s = ts;
    fs.phase = phase_;
    fs.y = s;
    fs.thrust_n = thrust_;
    fs.throttle = throttle_;
    return fs;
  }
  void Emit(double ts, const SimState& s) {
    if (recorder_) recorder_(MakeSample(ts, s));
  }
  void RecordEvent(const std::string& name) {
    EventRecord e;
    e.name = name;
    e.t_s = t_;
    const Geodetic g = Ellipsoid::Moon().CalcGeodetic(y_.head<3>());
    e.altitude_m = g.alt_m;
    // Over detail at every scale, at the level of detail of the height itself.
    e.height_m = terrain_.CalcHeightAboveTerrain(y_.head<3>());
    e.speed_mps = y_.segment<3>(3).norm();
    e.mass_kg = y_[6];
    e.dv_mps = y_[7];
    e.p_L = L_.ToL(y_.head<3>());
    e.v_L = L_.R_ML().transpose() * y_.segment<3>(3);
    res_.events.push_back(e);
    Emit(t_, y_);
  }
  void Accumulate(const IntegrationResult& r) {
    res_.steps += r.steps;
    res_.evaluations += r.evaluations;
    t_ = r.t;
    y_ = r.y;
  }
  IntegrationResult Integrate(DormandPrince45& integrator, double t_end,
                              const std::vector<EventFunction>& events) {
    const trnsim::Derivative f = [this](double, const SimState& s) { return Derivative(s); };
    const IntegrationResult r = integrator.Integrate(f, t_, y_, t_end, events, samplers_);
    Accumulate(r);
    return r;
  }

  // --- phases ------------------------------------------------------------
  void BeginPhase(FlightPhase p) {
    phase_ = p;
    stats_ = PhaseStats{};
    stats_.phase = p;
    stats_.start_s = t_;
    stats_.delta_v_mps = y_[7];
    stats_.propellant_kg = y_[6];
    if (phase_listener_) phase_listener_(p, t_, y_);
    fsw_.StartPhase(p, t_);
  }
  void EndPhase() {
    stats_.end_s = t_;
    stats_.delta_v_mps = y_[7] - stats_.delta_v_mps;
    stats_.propellant_kg = stats_.propellant_kg - y_[6];
    if (!std::isfinite(stats_.min_throttle_demand)) stats_.min_throttle_demand = 0.0;
    res_.phases.push_back(stats_);
  }
  FlightResult Finish(Outcome o, std::string reason) {
    res_.outcome = o;
    res_.reason = std::move(reason);
    res_.final_state = MakeSample(t_, y_);
    res_.diverts = fsw_.diverts();
    res_.engine_cutoff_time_s = fsw_.engine_cutoff_time_s();
    res_.measurements_delivered = fsw_.bus().delivered();
    return res_;
  }
  void EngineOff() {
    thrust_ = 0.0;
    throttle_ = 0.0;
    u_M_ = y_.head<3>().normalized();
  }

  // The flight-software step: the command it returns is held until the next.
  void StepFlightSoftware() {
    const GuidanceCommand cmd = fsw_.Step(t_);
    if (IsPoweredPhase(phase_) && cmd.throttle > 0.0) {
      u_M_ = cmd.thrust_dir_M;
      throttle_ = cmd.throttle;
      thrust_ = veh_.thrust_at(throttle_);
      if (std::isnan(stats_.first_throttle_demand))
        stats_.first_throttle_demand = cmd.throttle_demand;
      stats_.min_throttle_demand = std::min(stats_.min_throttle_demand, cmd.throttle_demand);
      if (cmd.throttle_demand > stats_.max_throttle_demand) {
        stats_.max_throttle_demand = cmd.throttle_demand;
        stats_.max_throttle_demand_after_s = t_ - stats_.start_s;
        stats_.min_throttle_demand_before_peak = stats_.min_throttle_demand;
      }
    } else {
      EngineOff();
    }
  }

  // A model samples at ts (the tick, or a dense-output time) and publishes.
  void UpdateModel(ScheduledModel* m, double ts, const SimState& s) {
    if (!m->RunsInPhase(phase_)) return;
    const KinematicState k = TruthAt(ts, s);
    if (!m->IsActive(phase_, k)) return;
    ModelContext ctx;
    ctx.phase = phase_;
    ctx.terrain = world_.terrain;
    ctx.ray_caster = world_.ray_caster;
    ctx.frame_scene = world_.frame_scene;
    ctx.landing_frame = world_.landing_frame;
    ctx.estimate = &fsw_.estimate();
    TruthExtras extras;
    extras.mass_kg = s[6];
    extras.f_B_mps2 = thrust_ > 0.0 ? Eigen::Vector3d(k.R_MB.transpose() * u_M_ * (thrust_ / s[6]))
                                    : Eigen::Vector3d::Zero();
    const SimTime tick = SimTime::FromSeconds(ts);
    KinematicState at_tick = k;
    at_tick.t = tick;
    for (Measurement& meas : m->Update(tick, at_tick, extras, ctx)) {
      if (!faults_.empty()) ApplyFaults(faults_, ts - pdi_t_, &meas);
      fsw_.bus().Publish(std::move(meas));
    }
  }

  // Which clocks may stop the integrator in the current phase.
  std::vector<bool> ActiveClocks(bool flight_software) const {
    std::vector<bool> active(schedule_.size(), false);
    active[0] = flight_software;
    for (size_t i = 0; i < tick_models_.size(); ++i)
      active[i + 1] = tick_models_[i]->RunsInPhase(phase_);
    return active;
  }
  // The models due at `tick` (tick-sampled) sample the state there; returns
  // whether the flight-software step is due as well.
  bool UpdateDue(int64_t tick) {
    bool fsw_due = false;
    for (size_t i : schedule_.TakeDue(tick)) {
      if (i == 0) {
        fsw_due = true;
        continue;
      }
      UpdateModel(tick_models_[i - 1], t_, y_);
    }
    return fsw_due;
  }

  // How a powered phase ended.
  static constexpr int kOverdue = -1;
  static constexpr int kOnboardGate = -2;
  // Powered flight of one phase with the scheduler. Returns the index of the
  // truth event that ended it (into `events`, with propellant_depleted
  // appended when the tanks are limited), kOnboardGate when the flight
  // software found its gate crossed at a step, or kOverdue.
  int FlyPowered(std::vector<EventFunction> events, double deadline_s) {
    StepFlightSoftware();  // event-triggered step at the phase start
    if (phase_ == FlightPhase::kBraking) res_.pdi_throttle_demand = stats_.first_throttle_demand;
    if (options_.limit_propellant) events.push_back(ev_propellant_);
    schedule_.Restart(t_);
    const std::vector<bool> active = ActiveClocks(true);
    long segments = 0;
    while (true) {
      const int64_t tick = schedule_.NextTick(active, std::numeric_limits<int64_t>::max());
      const double t_tick = static_cast<double>(tick) * 1e-6;
      if (t_tick > deadline_s) return kOverdue;
      const IntegrationResult r = Integrate(powered_, t_tick, events);
      if (r.event_index >= 0) return r.event_index;
      // Scheduled models first (they see the state at the tick), then the step.
      if (UpdateDue(tick)) {
        StepFlightSoftware();
        if (!continuous_nav_ && fsw_.phase_end_reached()) return kOnboardGate;
      }
      if (progress_ && (++segments % 500) == 0) progress_(t_, phase_);
    }
  }

  // The onboard gate of the current phase as an event on the truth state:
  // for a continuous navigation source the estimate is a function of the
  // state, so the gate can be located exactly.
  EventFunction OnboardGateEvent(const std::string& name) {
    return EventFunction{name,
                         [this](double ts, const SimState& s) {
                           return fsw_.CalcPhaseEndFunction(PerfectNav::EstimateFromState(ts, s));
                         },
                         -1};
  }
  std::vector<EventFunction> PhaseEvents(const std::string& gate_name) {
    std::vector<EventFunction> ev;
    if (continuous_nav_) ev.push_back(OnboardGateEvent(gate_name));
    ev.push_back(ev_impact_);
    return ev;
  }

  bool CoastToDeorbit(double burn_start);
  std::optional<FlightResult> FlyDeorbit(const FlightPlan& plan);
  std::optional<FlightResult> CoastToPdi();
  IntegrationResult CoastToPdiOnSteps();
  std::optional<FlightResult> FlyGatedPhase(FlightPhase phase, double deadline_s,
                                            const char* gate_name, const char* missed_reason);
  FlightResult FlyVerticalDescent();

  const FlightWorld& world_;
  const VehicleConfig& veh_;
  const LandingFrame& L_;
  const TerrainSource& terrain_;
  DescentGuidanceConfig gcfg_;
  const FlightOptions& options_;
  const std::vector<ScheduledModel*>& models_;
  const std::function<void(const FlightSample&)>& recorder_;
  const std::function<void(const NavEstimate&, const SimState&, FlightPhase)>& estimate_recorder_;
  const std::function<void(double, FlightPhase)>& progress_;
  const std::function<void(FlightPhase, double, const SimState&)>& phase_listener_;
  const FaultConfig& faults_;
  double pdi_t_ = std::numeric_limits<double>::quiet_NaN();

  FlightResult res_;
  PhaseStats stats_;
  FlightPhase phase_ = FlightPhase::kOrbit;
  double t_ = 0.0;
  SimState y_;
  // Held command.
  Eigen::Vector3d u_M_;
  double thrust_ = 0.0;
  double throttle_ = 0.0;

  DescentGuidance guidance_;
  PerfectNav perfect_;
  NavSource& nav_;
  bool continuous_nav_;
  FlightSoftware fsw_;
  std::optional<DivertRequest> divert_;

  DormandPrince45 coast_;
  DormandPrince45 powered_;
  DenseSampler traj_sampler_;
  std::vector<ScheduledModel*> tick_models_;
  std::vector<ScheduledModel*> dense_models_;
  std::vector<DenseSampler> dense_samplers_;
  std::vector<DenseSampler*> samplers_;
  TickSchedule schedule_;

  // Truth events.
  const EventFunction ev_impact_{
      "impact",
      [this](double, const SimState& s) { return terrain_.CalcHeightAboveTerrain(s.head<3>()); },
      -1};
  const EventFunction ev_propellant_{
      "propellant_depleted",
      [this](double, const SimState& s) { return s[6] - veh_.dry_mass_kg(); }, -1};
  // PDI on the estimate of a continuous source (CoastToPdiOnSteps otherwise).
  const EventFunction ev_pdi_{"pdi",
                              [this](double ts, const SimState& s) {
                                return Altitude(PerfectNav::EstimateFromState(ts, s).p_MB_M) -
                                       options_.pdi_altitude_m;
                              },
                              -1};
  const EventFunction ev_periapsis_{
      "periapsis", [](double, const SimState& s) { return s.head<3>().dot(s.segment<3>(3)); }, +1};
};

FlightResult Flight::Run(const FlightPlan& plan) {
  // --- orbit coast to the de-orbit burn ---------------------------------
  BeginPhase(FlightPhase::kOrbit);
  double burn_start = plan.deorbit_time_s;
  if (options_.burn_model == BurnModel::kFinite) {
    burn_start -= 0.5 * plan.deorbit_delta_v_mps * y_[6] / veh_.max_thrust_n();
  }
  if (!(burn_start >= 0.0)) {
    return Finish(Outcome::kTargetingFailed,
                  fmt::format("de-orbit burn at t = {:.1f} s is before the start", burn_start));
  }
  if (!CoastToDeorbit(burn_start)) return Finish(Outcome::kCrashed, "hit the terrain from orbit");
  EndPhase();
  if (progress_) progress_(t_, phase_);

  if (auto r = FlyDeorbit(plan)) return *r;
  res_.post_deorbit = MakeSample(t_, y_);
  if (options_.stop_after == FlightPhase::kDeorbitBurn) return Finish(Outcome::kStopped, "stopped");

  if (auto r = CoastToPdi()) return *r;
  EndPhase();
  RecordEvent("pdi");
  pdi_t_ = t_;

  // --- braking ------------------------------------------------------------
  BeginPhase(FlightPhase::kBraking);
  if (options_.stop_after == FlightPhase::kDescentCoast) {
    StepFlightSoftware();
    res_.pdi_throttle_demand = stats_.first_throttle_demand;
    return Finish(Outcome::kStopped, "stopped");
  }
  if (auto r = FlyGatedPhase(FlightPhase::kBraking,
                             t_ + gcfg_.braking_duration_s + options_.max_overdue_s, "approach",
                             "approach gate not reached in the braking phase")) {
    return *r;
  }
  RecordEvent("approach");
  res_.gate_position_error_L = L_.ToL(y_.head<3>()) - guidance_.braking_target().p_L;
  res_.gate_velocity_error_L =
      L_.R_ML().transpose() * y_.segment<3>(3) - guidance_.braking_target().v_L;
  if (options_.stop_after == FlightPhase::kBraking) return Finish(Outcome::kStopped, "stopped");

  // --- approach -----------------------------------------------------------
  BeginPhase(FlightPhase::kApproach);
  if (auto r = FlyGatedPhase(
          FlightPhase::kApproach, t_ + gcfg_.approach.duration_s + options_.max_overdue_s,
          "vertical_descent", "vertical-descent point not reached in the approach phase")) {
    return *r;
  }
  RecordEvent("vertical_descent");
  res_.vd_position_error_L = L_.ToL(y_.head<3>()) - guidance_.approach_target().p_L;
  res_.vd_velocity_error_L =
      L_.R_ML().transpose() * y_.segment<3>(3) - guidance_.approach_target().v_L;
  if (options_.stop_after == FlightPhase::kApproach) return Finish(Outcome::kStopped, "stopped");

  return FlyVerticalDescent();
}

bool Flight::CoastToDeorbit(double burn_start) {
  const IntegrationResult r = Integrate(coast_, burn_start, {ev_impact_});
  return r.event_index < 0;
}

std::optional<FlightResult> Flight::FlyDeorbit(const FlightPlan& plan) {
  const double dv_burn = plan.deorbit_delta_v_mps;
  BeginPhase(FlightPhase::kDeorbitBurn);
  if (options_.burn_model == BurnModel::kImpulsive) {
    const Eigen::Vector3d w = MoonAngularVelocity();
    const Eigen::Vector3d v_I = y_.segment<3>(3) + w.cross(y_.head<3>());
    y_.segment<3>(3) -= dv_burn * v_I.normalized();
    y_[6] *= std::exp(-dv_burn / veh_.exhaust_velocity_mps());
    y_[7] += dv_burn;
    stats_.first_throttle_demand = stats_.max_throttle_demand = stats_.min_throttle_demand = 1.0;
    RecordEvent("deorbit");
    EndPhase();
    return std::nullopt;
  }
  RecordEvent("deorbit");
  const double dv_target = y_[7] + dv_burn;
  const EventFunction ev_cutoff{
      "deorbit_cutoff", [dv_target](double, const SimState& s) { return dv_target - s[7]; }, -1};
  const int idx = FlyPowered({ev_cutoff, ev_impact_}, t_ + 3600.0);
  if (idx < 0) return Finish(Outcome::kGateMissed, "de-orbit burn did not end");
  if (idx == 2) return Finish(Outcome::kOutOfPropellant, "propellant used up in the de-orbit burn");
  if (idx == 1) return Finish(Outcome::kCrashed, "hit the terrain during the de-orbit burn");
  thrust_ = 0.0;
  throttle_ = 0.0;
  RecordEvent("deorbit_cutoff");
  EndPhase();
  return std::nullopt;
}

std::optional<FlightResult> Flight::CoastToPdi() {
  BeginPhase(FlightPhase::kDescentCoast);
  thrust_ = 0.0;
  throttle_ = 0.0;
  // Coast with long steps until the altitude falls through
  // coast_models_altitude_m, then tick the models that run in the coast.
  const std::vector<bool> active = ActiveClocks(false);
  bool coast_models = false;
  for (bool a : active) coast_models |= a;
  const EventFunction ev_models_on{
      "coast_models_on",
      [this](double, const SimState& s) { return Altitude(s) - options_.coast_models_altitude_m; },
      -1};
  std::vector<EventFunction> coast_events{ev_pdi_, ev_periapsis_, ev_impact_};
  IntegrationResult r;
  r.event_index = 3;  // "models on" unless the long-step coast below says otherwise
  if (!continuous_nav_) {
    r = CoastToPdiOnSteps();
  } else if (!coast_models || Altitude(y_) > options_.coast_models_altitude_m) {
    if (coast_models) coast_events.push_back(ev_models_on);
    r = Integrate(coast_, options_.max_flight_time_s, coast_events);
  }
  if (continuous_nav_ && coast_models && r.event_index == 3) {
    // Scheduled coast: integrate from tick to tick, updating the models.
    coast_events.resize(3);
    schedule_.Restart(t_);
    r.event_index = -1;
    while (r.event_index < 0 && t_ < options_.max_flight_time_s) {
      const int64_t tick = schedule_.NextTick(active, std::numeric_limits<int64_t>::max());
      const double t_tick = std::min(static_cast<double>(tick) * 1e-6, options_.max_flight_time_s);
      r = Integrate(coast_, t_tick, coast_events);
      if (r.event_index >= 0) break;
      UpdateDue(tick);
    }
  }
  if (r.event_index == 1) {
    res_.periapsis_altitude_m = Altitude(y_);
    res_.periapsis_time_s = t_;
    EndPhase();
    return Finish(
        Outcome::kNoPdi,
        fmt::format("periapsis at {:.0f} m altitude never reached the PDI altitude {:.0f} m",
                    res_.periapsis_altitude_m, options_.pdi_altitude_m));
  }
  if (r.event_index == 2) return Finish(Outcome::kCrashed, "hit the terrain before PDI");
  if (r.event_index < 0) return Finish(Outcome::kTimeout, "no PDI before max_flight_time_s");
  if (options_.measure_periapsis) {
    DormandPrince45 side(options_.coast_integrator);
    const trnsim::Derivative f = [this](double, const SimState& s) { return Derivative(s); };
    const IntegrationResult p = side.Integrate(f, t_, y_, t_ + 20000.0, {ev_periapsis_});
    res_.evaluations += p.evaluations;
    if (p.event_index == 0) {
      res_.periapsis_altitude_m = Altitude(p.y);
      res_.periapsis_time_s = p.t;
    }
  }
  return std::nullopt;
}

IntegrationResult Flight::CoastToPdiOnSteps() {
  // PDI is an onboard decision: with a navigation source that is not
  // continuous it is taken at the flight-software steps, on the estimated
  // altitude. The coast models tick below coast_models_altitude_m (truth).
  const std::vector<EventFunction> events{ev_periapsis_, ev_impact_};
  schedule_.Restart(t_);
  IntegrationResult r;
  r.event_index = -1;
  while (t_ < options_.max_flight_time_s) {
    std::vector<bool> active = ActiveClocks(true);
    if (Altitude(y_) > options_.coast_models_altitude_m) {
      std::fill(active.begin() + 1, active.end(), false);
    }
    const int64_t tick = schedule_.NextTick(active, std::numeric_limits<int64_t>::max());
    const double t_tick = std::min(static_cast<double>(tick) * 1e-6, options_.max_flight_time_s);
    r = Integrate(coast_, t_tick, events);
    if (r.event_index >= 0) {
      ++r.event_index;  // 1: periapsis, 2: impact (as in the continuous coast)
      return r;
    }
    std::vector<size_t> due = schedule_.TakeDue(tick);
    bool fsw_due = false;
    for (size_t i : due) {
      if (i == 0) {
        fsw_due = true;
      } else if (active[i]) {
        UpdateModel(tick_models_[i - 1], t_, y_);
      }
    }
    if (fsw_due) {
      StepFlightSoftware();
      if (Altitude(fsw_.estimate().p_MB_M) <= options_.pdi_altitude_m) {
        r.event_index = 0;  // PDI
        return r;
      }
    }
  }
  r.event_index = -1;
  return r;
}

std::optional<FlightResult> Flight::FlyGatedPhase(FlightPhase phase, double deadline_s,
                                                  const char* gate_name,
                                                  const char* missed_reason) {
  const std::string where =
      phase == FlightPhase::kBraking ? "the braking phase" : "the approach phase";
  std::vector<EventFunction> events = PhaseEvents(gate_name);
  const int gate = continuous_nav_ ? 0 : kOnboardGate;
  const int impact = continuous_nav_ ? 1 : 0;
  const int propellant = impact + 1;
  const int idx = FlyPowered(std::move(events), deadline_s);
  EndPhase();
  if (idx == gate) return std::nullopt;
  if (idx == impact) return Finish(Outcome::kCrashed, "hit the terrain in " + where);
  if (idx == propellant) return Finish(Outcome::kOutOfPropellant, "propellant used up in " + where);
  return Finish(Outcome::kGateMissed, missed_reason);
}

FlightResult Flight::FlyVerticalDescent() {
  BeginPhase(FlightPhase::kVerticalDescent);
  {
    const auto& vd = gcfg_.vertical_descent;
    const double v0 = std::sqrt(vd.touchdown_speed_mps * vd.touchdown_speed_mps +
                                2.0 * vd.deceleration_mps2 * vd.start_height_m);
    const double expected = (v0 - vd.touchdown_speed_mps) / vd.deceleration_mps2;
    const EventFunction ev_touchdown{"touchdown", ev_impact_.g, -1};
    const int idx = FlyPowered({ev_touchdown}, t_ + expected + options_.max_overdue_s);
    if (idx != 0) {
      EndPhase();
      if (idx == 1)
        return Finish(Outcome::kOutOfPropellant, "propellant used up in the vertical descent");
      return Finish(Outcome::kGateMissed, "no touchdown in the vertical descent");
    }
  }
  EndPhase();
  RecordEvent("touchdown");
  thrust_ = 0.0;
  throttle_ = 0.0;
  phase_ = FlightPhase::kLanded;
  const Eigen::Vector3d v_L = L_.R_ML().transpose() * y_.segment<3>(3);
  const double vz = std::abs(v_L.z());
  const double vh = v_L.head<2>().norm();
  if (vz <= options_.max_touchdown_vertical_speed_mps &&
      vh <= options_.max_touchdown_horizontal_speed_mps) {
    return Finish(Outcome::kLanded, "landed");
  }
  return Finish(
      Outcome::kCrashed,
      fmt::format("touchdown too fast: vertical {:.2f} m/s, horizontal {:.2f} m/s", vz, vh));
}

}  // namespace

FlightResult FlightSimulator::Fly(const FlightPlan& plan) {
  DescentGuidanceConfig gcfg = guidance_config_;
  gcfg.braking_duration_s = plan.braking_duration_s;
  Flight flight(world_, gcfg, options_, y0_, models_, nav_, nav_error_, divert_, recorder_,
                estimate_recorder_, progress_, phase_listener_, faults_);
  if (fsw_hook_) fsw_hook_(flight.flight_software());
  return flight.Run(plan);
}

}  // namespace trnsim
