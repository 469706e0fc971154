#include "sim/flight.h"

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

double Altitude(const SimState& y) { return Ellipsoid::Moon().CalcGeodetic(y.head<3>()).alt_m; }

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

int64_t NextMultiple(int64_t t_us, int64_t period_us) {
  // Smallest multiple of period strictly greater than t_us.
  const int64_t k = t_us >= 0 ? t_us / period_us + 1 : -((-t_us) / period_us) + 1;
  return k * period_us;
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

FlightResult FlightSimulator::Fly(const FlightPlan& plan) {
  const VehicleConfig& veh = *world_.vehicle;
  const LandingFrame& L = *world_.landing_frame;
  const TerrainSource& terrain = *world_.terrain;
  const GravityModel& gravity = *world_.gravity;
  const Eigen::Vector3d w = MoonAngularVelocity();

  DescentGuidanceConfig gcfg = guidance_config_;
  gcfg.braking_duration_s = plan.braking_duration_s;
  ThrustLimits limits;
  limits.rated_thrust_n = veh.thrust_at(1.0);
  limits.throttle_min = veh.main_engine.throttle_min;
  limits.throttle_max = veh.main_engine.throttle_max;
  DescentGuidance guidance(gcfg, L, world_.site_height_m, *world_.guidance_gravity, limits);

  FlightResult res;
  FlightPhase phase = FlightPhase::kOrbit;
  double t = 0.0;
  SimState y = y0_;
  // Held command.
  Eigen::Vector3d u_M = y.head<3>().normalized();
  double thrust = 0.0;
  double throttle = 0.0;

  const Derivative f = [&](double /*t*/, const SimState& s) {
    return CalcStateDerivative(gravity, s, thrust, u_M,
                               thrust > 0.0 ? veh.mass_flow_kgps(thrust) : 0.0);
  };

  auto make_sample = [&](double ts, const SimState& s) {
    FlightSample fs;
    fs.t_s = ts;
    fs.phase = phase;
    fs.y = s;
    fs.thrust_n = thrust;
    fs.throttle = throttle;
    return fs;
  };
  auto emit = [&](double ts, const SimState& s) {
    if (recorder_) recorder_(make_sample(ts, s));
  };
  const int64_t out_period_us = SimTime::PeriodOfRate(options_.output_rate_hz).us();
  DenseSampler sampler{0, out_period_us, emit};

  auto record_event = [&](const std::string& name, double ts, const SimState& s) {
    EventRecord e;
    e.name = name;
    e.t_s = ts;
    const Geodetic g = Ellipsoid::Moon().CalcGeodetic(s.head<3>());
    e.altitude_m = g.alt_m;
    e.height_m = g.alt_m - terrain.CalcHeight(g.lat_rad, g.lon_rad);
    e.speed_mps = s.segment<3>(3).norm();
    e.mass_kg = s[6];
    e.dv_mps = s[7];
    e.p_L = L.ToL(s.head<3>());
    e.v_L = L.R_ML().transpose() * s.segment<3>(3);
    res.events.push_back(e);
    if (recorder_) recorder_(make_sample(ts, s));
  };

  PhaseStats stats;
  auto begin_phase = [&](FlightPhase p) {
    phase = p;
    stats = PhaseStats{};
    stats.phase = p;
    stats.start_s = t;
    stats.delta_v_mps = y[7];
    stats.propellant_kg = y[6];
    NavEstimate nav;
    nav.t = SimTime::FromSeconds(t);
    nav.t_s = t;
    nav.p_MB_M = y.head<3>();
    nav.v_MB_M = y.segment<3>(3);
    nav.mass_kg = y[6];
    guidance.StartPhase(p, nav);
  };
  auto end_phase = [&]() {
    stats.end_s = t;
    stats.delta_v_mps = y[7] - stats.delta_v_mps;
    stats.propellant_kg = stats.propellant_kg - y[6];
    if (!std::isfinite(stats.min_throttle_demand)) stats.min_throttle_demand = 0.0;
    res.phases.push_back(stats);
  };
  auto finish = [&](Outcome o, std::string reason) {
    res.outcome = o;
    res.reason = std::move(reason);
    res.final_state = make_sample(t, y);
    return res;
  };

  auto update_guidance = [&]() {
    NavEstimate nav;  // perfect navigation: a copy of truth
    nav.t = SimTime::FromSeconds(t);
    nav.t_s = t;
    nav.p_MB_M = y.head<3>();
    nav.v_MB_M = y.segment<3>(3);
    nav.mass_kg = y[6];
    const GuidanceCommand cmd = guidance.CalcCommand(nav);
    if (IsPoweredPhase(phase) && cmd.throttle > 0.0) {
      u_M = cmd.thrust_dir_M;
      throttle = cmd.throttle;
      thrust = veh.thrust_at(throttle);
      if (std::isnan(stats.first_throttle_demand))
        stats.first_throttle_demand = cmd.throttle_demand;
      stats.min_throttle_demand = std::min(stats.min_throttle_demand, cmd.throttle_demand);
      if (cmd.throttle_demand > stats.max_throttle_demand) {
        stats.max_throttle_demand = cmd.throttle_demand;
        stats.max_throttle_demand_after_s = t - stats.start_s;
        stats.min_throttle_demand_before_peak = stats.min_throttle_demand;
      }
    } else {
      thrust = 0.0;
      throttle = 0.0;
      u_M = y.head<3>().normalized();
    }
  };

  auto truth_at = [&](double ts, const SimState& s) {
    KinematicState k;
    k.t = SimTime::FromSeconds(ts);
    k.p_MB_M = s.head<3>();
    k.v_MB_M = s.segment<3>(3);
    k.R_MB = AttitudeFrom(thrust > 0 ? u_M : Eigen::Vector3d(s.head<3>()), k.v_MB_M);
    return k;
  };

  // Event functions.
  const double m_dry = veh.dry_mass_kg();
  const double h_gate = gcfg.approach.gate_height_m;
  const double h_vd = gcfg.vertical_descent.start_height_m;
  const EventFunction ev_impact{
      "impact",
      [&](double, const SimState& s) { return terrain.CalcHeightAboveTerrain(s.head<3>()); }, -1};
  const EventFunction ev_propellant{"propellant_depleted",
                                    [&](double, const SimState& s) { return s[6] - m_dry; }, -1};
  const EventFunction ev_pdi{
      "pdi", [&](double, const SimState& s) { return Altitude(s) - options_.pdi_altitude_m; }, -1};
  const EventFunction ev_periapsis{
      "periapsis", [](double, const SimState& s) { return s.head<3>().dot(s.segment<3>(3)); }, +1};
  const EventFunction ev_gate{
      "approach",
      [&](double, const SimState& s) { return guidance.CalcHeightAboveSite(s.head<3>()) - h_gate; },
      -1};
  const EventFunction ev_vd{
      "vertical_descent",
      [&](double, const SimState& s) { return guidance.CalcHeightAboveSite(s.head<3>()) - h_vd; },
      -1};

  DormandPrince45 coast(options_.coast_integrator);
  DormandPrince45 powered(options_.powered_integrator);
  powered.set_next_step_s(0.1);

  auto accumulate = [&](const IntegrationResult& r) {
    res.steps += r.steps;
    res.evaluations += r.evaluations;
    t = r.t;
    y = r.y;
  };

  // Scheduler helpers shared by the powered phases and the scheduled coast.
  // First tick of every model at or after the current time.
  auto first_model_ticks = [&]() {
    std::vector<int64_t> next(models_.size());
    for (size_t i = 0; i < models_.size(); ++i) {
      next[i] = NextMultiple(SimTime::FromSeconds(t).us(), models_[i]->period().us());
    }
    return next;
  };
  // Earliest pending tick of the models that run in this phase (or `bound`).
  auto next_model_tick = [&](const std::vector<int64_t>& next, int64_t bound) {
    for (size_t i = 0; i < models_.size(); ++i) {
      if (models_[i]->RunsInPhase(phase)) bound = std::min(bound, next[i]);
    }
    return bound;
  };
  // Updates the models due at `tick` (they see the state at the tick) and
  // advances their next ticks.
  auto update_models = [&](int64_t tick, std::vector<int64_t>* next) {
    for (size_t i = 0; i < models_.size(); ++i) {
      if ((*next)[i] != tick) continue;
      (*next)[i] += models_[i]->period().us();
      if (!models_[i]->RunsInPhase(phase)) continue;
      const KinematicState k = truth_at(t, y);
      if (!models_[i]->IsActive(phase, k)) continue;
      ModelContext ctx;
      ctx.phase = phase;
      ctx.terrain = world_.terrain;
      ctx.ray_caster = world_.ray_caster;
      ctx.landing_frame = world_.landing_frame;
      models_[i]->Update(SimTime::FromMicroseconds(tick), k, ctx);
    }
  };

  // Powered flight of one phase with the scheduler. Returns the index of the
  // event that ended it (into `events`), or -1 on timeout (overdue).
  const int64_t guidance_period_us = SimTime::PeriodOfRate(gcfg.rate_hz).us();
  auto fly_powered = [&](std::vector<EventFunction> events, double deadline_s) -> int {
    update_guidance();  // event-triggered update at the phase start
    if (phase == FlightPhase::kBraking) res.pdi_throttle_demand = stats.first_throttle_demand;
    int64_t next_guid = NextMultiple(SimTime::FromSeconds(t).us(), guidance_period_us);
    std::vector<int64_t> next_model = first_model_ticks();
    if (options_.limit_propellant) events.push_back(ev_propellant);
    long segments = 0;
    while (true) {
      const int64_t tick = next_model_tick(next_model, next_guid);
      const double t_tick = static_cast<double>(tick) * 1e-6;
      if (t_tick > deadline_s) return -1;
      const IntegrationResult r = powered.Integrate(f, t, y, t_tick, events, &sampler);
      accumulate(r);
      if (r.event_index >= 0) return r.event_index;
      // Scheduled models first (they see the state at the tick), then guidance.
      update_models(tick, &next_model);
      if (tick == next_guid) {
        update_guidance();
        next_guid += guidance_period_us;
      }
      if (progress_ && (++segments % 500) == 0) progress_(t, phase);
    }
  };

  // --- orbit coast to the de-orbit burn ---------------------------------
  begin_phase(FlightPhase::kOrbit);
  double burn_start = plan.deorbit_time_s;
  const double dv_burn = plan.deorbit_delta_v_mps;
  if (options_.burn_model == BurnModel::kFinite) {
    burn_start -= 0.5 * dv_burn * y0_[6] / veh.max_thrust_n();
  }
  if (!(burn_start >= 0.0)) {
    return finish(Outcome::kTargetingFailed,
                  fmt::format("de-orbit burn at t = {:.1f} s is before the start", burn_start));
  }
  {
    const IntegrationResult r = coast.Integrate(f, t, y, burn_start, {ev_impact}, &sampler);
    accumulate(r);
    if (r.event_index >= 0) return finish(Outcome::kCrashed, "hit the terrain from orbit");
  }
  end_phase();
  if (progress_) progress_(t, phase);

  // --- de-orbit burn -----------------------------------------------------
  if (options_.burn_model == BurnModel::kImpulsive) {
    begin_phase(FlightPhase::kDeorbitBurn);
    const Eigen::Vector3d v_I = y.segment<3>(3) + w.cross(y.head<3>());
    y.segment<3>(3) -= dv_burn * v_I.normalized();
    y[6] *= std::exp(-dv_burn / veh.exhaust_velocity_mps());
    y[7] += dv_burn;
    stats.first_throttle_demand = stats.max_throttle_demand = stats.min_throttle_demand = 1.0;
    record_event("deorbit", t, y);
    end_phase();
  } else {
    begin_phase(FlightPhase::kDeorbitBurn);
    record_event("deorbit", t, y);
    const double dv_target = y[7] + dv_burn;
    const EventFunction ev_cutoff{
        "deorbit_cutoff", [dv_target](double, const SimState& s) { return dv_target - s[7]; }, -1};
    const int idx = fly_powered({ev_cutoff, ev_impact}, t + 3600.0);
    if (idx < 0) return finish(Outcome::kGateMissed, "de-orbit burn did not end");
    if (idx == 2)
      return finish(Outcome::kOutOfPropellant, "propellant used up in the de-orbit burn");
    if (idx == 1) return finish(Outcome::kCrashed, "hit the terrain during the de-orbit burn");
    thrust = 0.0;
    throttle = 0.0;
    record_event("deorbit_cutoff", t, y);
    end_phase();
  }
  res.post_deorbit = make_sample(t, y);
  if (options_.stop_after == FlightPhase::kDeorbitBurn) return finish(Outcome::kStopped, "stopped");

  // --- descent coast to PDI ----------------------------------------------
  begin_phase(FlightPhase::kDescentCoast);
  thrust = 0.0;
  throttle = 0.0;
  {
    // Coast with long steps until the altitude falls through
    // coast_models_altitude_m, then tick the models that run in the coast.
    bool coast_models = false;
    for (const ScheduledModel* m : models_) coast_models |= m->RunsInPhase(phase);
    const EventFunction ev_models_on{
        "coast_models_on",
        [&](double, const SimState& s) { return Altitude(s) - options_.coast_models_altitude_m; },
        -1};
    std::vector<EventFunction> coast_events{ev_pdi, ev_periapsis, ev_impact};
    IntegrationResult r;
    r.event_index = 3;  // "models on" unless the long-step coast below says otherwise
    if (!coast_models || Altitude(y) > options_.coast_models_altitude_m) {
      if (coast_models) coast_events.push_back(ev_models_on);
      r = coast.Integrate(f, t, y, options_.max_flight_time_s, coast_events, &sampler);
      accumulate(r);
    }
    if (coast_models && r.event_index == 3) {
      // Scheduled coast: integrate from tick to tick, updating the models.
      coast_events.resize(3);
      std::vector<int64_t> next_model = first_model_ticks();
      r.event_index = -1;
      while (r.event_index < 0 && t < options_.max_flight_time_s) {
        const int64_t tick = next_model_tick(next_model, std::numeric_limits<int64_t>::max());
        const double t_tick =
            std::min(static_cast<double>(tick) * 1e-6, options_.max_flight_time_s);
        r = coast.Integrate(f, t, y, t_tick, coast_events, &sampler);
        accumulate(r);
        if (r.event_index >= 0) break;
        update_models(tick, &next_model);
      }
    }
    if (r.event_index == 1) {
      res.periapsis_altitude_m = Altitude(y);
      res.periapsis_time_s = t;
      end_phase();
      return finish(
          Outcome::kNoPdi,
          fmt::format("periapsis at {:.0f} m altitude never reached the PDI altitude {:.0f} m",
                      res.periapsis_altitude_m, options_.pdi_altitude_m));
    }
    if (r.event_index == 2) return finish(Outcome::kCrashed, "hit the terrain before PDI");
    if (r.event_index < 0) return finish(Outcome::kTimeout, "no PDI before max_flight_time_s");
  }
  if (options_.measure_periapsis) {
    DormandPrince45 side(options_.coast_integrator);
    const IntegrationResult r = side.Integrate(f, t, y, t + 20000.0, {ev_periapsis});
    res.evaluations += r.evaluations;
    if (r.event_index == 0) {
      res.periapsis_altitude_m = Altitude(r.y);
      res.periapsis_time_s = r.t;
    }
  }
  end_phase();
  record_event("pdi", t, y);

  // --- braking ------------------------------------------------------------
  begin_phase(FlightPhase::kBraking);
  if (options_.stop_after == FlightPhase::kDescentCoast) {
    update_guidance();
    res.pdi_throttle_demand = stats.first_throttle_demand;
    return finish(Outcome::kStopped, "stopped");
  }
  {
    const int idx =
        fly_powered({ev_gate, ev_impact}, t + gcfg.braking_duration_s + options_.max_overdue_s);
    if (idx < 0) {
      end_phase();
      return finish(Outcome::kGateMissed, "approach gate not reached in the braking phase");
    }
    if (idx == 1) {
      end_phase();
      return finish(Outcome::kCrashed, "hit the terrain in the braking phase");
    }
    if (idx == 2) {
      end_phase();
      return finish(Outcome::kOutOfPropellant, "propellant used up in the braking phase");
    }
  }
  end_phase();
  record_event("approach", t, y);
  res.gate_position_error_L = L.ToL(y.head<3>()) - guidance.braking_target().p_L;
  res.gate_velocity_error_L =
      L.R_ML().transpose() * y.segment<3>(3) - guidance.braking_target().v_L;
  if (options_.stop_after == FlightPhase::kBraking) return finish(Outcome::kStopped, "stopped");

  // --- approach -----------------------------------------------------------
  begin_phase(FlightPhase::kApproach);
  {
    const int idx =
        fly_powered({ev_vd, ev_impact}, t + gcfg.approach.duration_s + options_.max_overdue_s);
    if (idx != 0) {
      end_phase();
      if (idx == 1) return finish(Outcome::kCrashed, "hit the terrain in the approach phase");
      if (idx == 2)
        return finish(Outcome::kOutOfPropellant, "propellant used up in the approach phase");
      return finish(Outcome::kGateMissed,
                    "vertical-descent point not reached in the approach phase");
    }
  }
  end_phase();
  record_event("vertical_descent", t, y);
  res.vd_position_error_L = L.ToL(y.head<3>()) - guidance.approach_target().p_L;
  res.vd_velocity_error_L = L.R_ML().transpose() * y.segment<3>(3) - guidance.approach_target().v_L;
  if (options_.stop_after == FlightPhase::kApproach) return finish(Outcome::kStopped, "stopped");

  // --- vertical descent ---------------------------------------------------
  begin_phase(FlightPhase::kVerticalDescent);
  {
    const auto& vd = gcfg.vertical_descent;
    const double v0 = std::sqrt(vd.touchdown_speed_mps * vd.touchdown_speed_mps +
                                2.0 * vd.deceleration_mps2 * vd.start_height_m);
    const double expected = (v0 - vd.touchdown_speed_mps) / vd.deceleration_mps2;
    const EventFunction ev_touchdown{"touchdown", ev_impact.g, -1};
    const int idx = fly_powered({ev_touchdown}, t + expected + options_.max_overdue_s);
    if (idx != 0) {
      end_phase();
      if (idx == 1)
        return finish(Outcome::kOutOfPropellant, "propellant used up in the vertical descent");
      return finish(Outcome::kGateMissed, "no touchdown in the vertical descent");
    }
  }
  end_phase();
  record_event("touchdown", t, y);
  thrust = 0.0;
  throttle = 0.0;
  phase = FlightPhase::kLanded;
  const Eigen::Vector3d v_L = L.R_ML().transpose() * y.segment<3>(3);
  const double vz = std::abs(v_L.z());
  const double vh = v_L.head<2>().norm();
  if (vz <= options_.max_touchdown_vertical_speed_mps &&
      vh <= options_.max_touchdown_horizontal_speed_mps) {
    return finish(Outcome::kLanded, "landed");
  }
  return finish(
      Outcome::kCrashed,
      fmt::format("touchdown too fast: vertical {:.2f} m/s, horizontal {:.2f} m/s", vz, vh));
}

}  // namespace trnsim
