#include "guidance/descent_guidance.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace trnsim {

std::string TouchdownDetectionToString(TouchdownDetection d) {
  return d == TouchdownDetection::kContact ? "contact" : "estimate";
}

DescentGuidanceConfig LoadDescentGuidanceConfig(const ConfigNode& node) {
  DescentGuidanceConfig c;
  node.Read("rate_hz", &c.rate_hz);
  node.CheckRange("rate_hz", c.rate_hz, 0.1, 1000.0);
  node.Read("freeze_tgo_s", &c.freeze_tgo_s);
  node.CheckRange("freeze_tgo_s", c.freeze_tgo_s, 0.0, 60.0);
  {
    const ConfigNode a = node.Child("approach");
    a.Read("gate_height_m", &c.approach.gate_height_m);
    a.Read("gate_range_m", &c.approach.gate_range_m);
    a.Read("duration_s", &c.approach.duration_s);
    a.ReadDegrees("azimuth_deg", &c.approach.azimuth_rad);
    a.CheckRange("gate_height_m", c.approach.gate_height_m, 10.0, 20000.0);
    a.CheckRange("gate_range_m", c.approach.gate_range_m, 0.0, 100000.0);
    a.CheckRange("duration_s", c.approach.duration_s, 5.0, 2000.0);
    a.CheckRange("azimuth_deg", c.approach.azimuth_rad * kRadToDeg, -360.0, 360.0);
    a.Finish();
  }
  {
    const ConfigNode v = node.Child("vertical_descent");
    auto& d = c.vertical_descent;
    v.Read("start_height_m", &d.start_height_m);
    v.Read("deceleration_mps2", &d.deceleration_mps2);
    v.Read("touchdown_speed_mps", &d.touchdown_speed_mps);
    if (v.Has("touchdown_detection")) {
      std::string mode;
      v.Read("touchdown_detection", &mode);
      if (mode == "contact") {
        d.touchdown_detection = TouchdownDetection::kContact;
      } else if (mode == "estimate") {
        d.touchdown_detection = TouchdownDetection::kEstimate;
      } else {
        v.Fail("touchdown_detection", "expected contact or estimate, got '" + mode + "'");
      }
    }
    v.Read("cutoff_height_m", &d.cutoff_height_m);
    v.Read("velocity_gain_per_s", &d.velocity_gain_per_s);
    v.Read("horizontal_bandwidth_radps", &d.horizontal_bandwidth_radps);
    v.Read("horizontal_damping", &d.horizontal_damping);
    v.CheckRange("start_height_m", d.start_height_m, 1.0, 5000.0);
    v.CheckRange("deceleration_mps2", d.deceleration_mps2, 0.0, 10.0, true);
    v.CheckRange("touchdown_speed_mps", d.touchdown_speed_mps, 0.0, 10.0, true);
    v.CheckRange("cutoff_height_m", d.cutoff_height_m, -10.0, 10.0);
    v.CheckRange("velocity_gain_per_s", d.velocity_gain_per_s, 0.0, 100.0, true);
    v.CheckRange("horizontal_bandwidth_radps", d.horizontal_bandwidth_radps, 0.0, 100.0, true);
    v.CheckRange("horizontal_damping", d.horizontal_damping, 0.0, 10.0, true);
    v.Finish();
  }
  if (c.approach.gate_height_m <= c.vertical_descent.start_height_m) {
    node.Fail("approach", "gate_height_m must be above vertical_descent.start_height_m");
  }
  node.Finish();
  return c;
}

QuadraticPlan CalcQuadraticPlan(const Eigen::Vector3d& r, const Eigen::Vector3d& v,
                                const PhaseTarget& target, double T) {
  const Eigen::Vector3d A = target.a_L;
  const Eigen::Vector3d B = (target.v_L - v) / T;
  const Eigen::Vector3d C = (target.p_L - r - v * T) / (T * T);
  QuadraticPlan p;
  p.c0 = A - 6.0 * B + 12.0 * C;
  p.c1 = (-6.0 * A + 30.0 * B - 48.0 * C) / T;
  p.c2 = (6.0 * A - 24.0 * B + 36.0 * C) / (T * T);
  return p;
}

DescentGuidance::DescentGuidance(const DescentGuidanceConfig& config, const LandingFrame& L,
                                 double site_height_m, const GravityModel& gravity,
                                 const ThrustLimits& limits)
    : config_(config), L_(L), site_height_m_(site_height_m), gravity_(gravity), limits_(limits) {
  const ApproachDesign& ap = config_.approach;
  const VerticalDescentDesign& vd = config_.vertical_descent;
  const Eigen::Vector3d e_downrange(std::sin(ap.azimuth_rad), std::cos(ap.azimuth_rad), 0.0);
  const double v_v = std::sqrt(vd.touchdown_speed_mps * vd.touchdown_speed_mps +
                               2.0 * vd.deceleration_mps2 * vd.start_height_m);
  const Eigen::Vector3d r_V(0.0, 0.0, site_height_m_ + vd.start_height_m);
  const Eigen::Vector3d v_V(0.0, 0.0, -v_v);
  const Eigen::Vector3d r_G =
      -ap.gate_range_m * e_downrange + Eigen::Vector3d(0.0, 0.0, site_height_m_ + ap.gate_height_m);
  const double T = ap.duration_s;
  const Eigen::Vector3d a_A = 2.0 * (v_V * T - (r_V - r_G)) / (T * T);
  const Eigen::Vector3d v_G = v_V - a_A * T;
  braking_target_ = PhaseTarget{r_G, v_G, a_A};
  approach_target_ = PhaseTarget{r_V, v_V, a_A};
}

double DescentGuidance::CalcHeightAboveSite(const Eigen::Vector3d& p_MB_M) const {
  return L_.ellipsoid().CalcGeodetic(p_MB_M).alt_m - site_height_m_;
}

Eigen::Vector3d DescentGuidance::CalcApparentGravity(const Eigen::Vector3d& p,
                                                     const Eigen::Vector3d& v) const {
  const Eigen::Vector3d w = MoonAngularVelocity();
  return gravity_.CalcAcceleration(p) - 2.0 * w.cross(v) - w.cross(w.cross(p));
}

void DescentGuidance::StartPhase(FlightPhase phase, const NavEstimate& nav) {
  phase_ = phase;
  phase_start_s_ = nav.t_s;
  frozen_ = false;
}

GuidanceCommand DescentGuidance::ThrustFor(const Eigen::Vector3d& a_total_L, const NavEstimate& nav,
                                           double tgo) const {
  const Eigen::Matrix3d& R_ML = L_.R_ML();
  const Eigen::Vector3d g_L = R_ML.transpose() * CalcApparentGravity(nav.p_MB_M, nav.v_MB_M);
  const Eigen::Vector3d a_thrust_L = a_total_L - g_L;
  GuidanceCommand cmd;
  cmd.tgo_s = tgo;
  const double a = a_thrust_L.norm();
  cmd.thrust_dir_M =
      a > 0 ? Eigen::Vector3d(R_ML * (a_thrust_L / a)) : Eigen::Vector3d(L_.R_ML().col(2));
  cmd.throttle_demand = a * nav.mass_kg / limits_.rated_thrust_n;
  cmd.throttle = std::clamp(cmd.throttle_demand, limits_.throttle_min, limits_.throttle_max);
  return cmd;
}

GuidanceCommand DescentGuidance::CalcCommand(const NavEstimate& nav) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  switch (phase_) {
    case FlightPhase::kDeorbitBurn: {
      // Full thrust against the inertial velocity v_I = v_M + w x p.
      const Eigen::Vector3d v_I = nav.v_MB_M + MoonAngularVelocity().cross(nav.p_MB_M);
      GuidanceCommand cmd;
      cmd.thrust_dir_M = -v_I.normalized();
      cmd.throttle = limits_.throttle_max;
      cmd.throttle_demand = cmd.throttle;
      cmd.tgo_s = nan;
      return cmd;
    }
    case FlightPhase::kBraking:
    case FlightPhase::kApproach: {
      const bool braking = phase_ == FlightPhase::kBraking;
      const PhaseTarget& target = braking ? braking_target_ : approach_target_;
      const double duration = braking ? config_.braking_duration_s : config_.approach.duration_s;
      const double tgo = duration - (nav.t_s - phase_start_s_);
      if (!frozen_ && tgo > config_.freeze_tgo_s) {
        const Eigen::Vector3d r = L_.ToL(nav.p_MB_M);
        const Eigen::Vector3d v = L_.R_ML().transpose() * nav.v_MB_M;
        plan_ = CalcQuadraticPlan(r, v, target, tgo);
        plan_t0_s_ = nav.t_s;
      } else if (!frozen_) {
        frozen_ = true;  // fly the last plan open loop
      }
      return ThrustFor(plan_.At(nav.t_s - plan_t0_s_), nav, tgo);
    }
    case FlightPhase::kVerticalDescent: {
      const VerticalDescentDesign& d = config_.vertical_descent;
      const Eigen::Vector3d r = L_.ToL(nav.p_MB_M);
      const Eigen::Vector3d v = L_.R_ML().transpose() * nav.v_MB_M;
      // Below an estimated height of zero (a navigation or map error) the
      // descent holds the touchdown speed: no deceleration feed-forward.
      const double h_est = CalcHeightAboveSite(nav.p_MB_M);
      const double h = std::max(h_est, 0.0);
      const double decel = h_est > 0.0 ? d.deceleration_mps2 : 0.0;
      const double v_ref =
          -std::sqrt(d.touchdown_speed_mps * d.touchdown_speed_mps + 2.0 * d.deceleration_mps2 * h);
      const double w = d.horizontal_bandwidth_radps;
      Eigen::Vector3d a;
      a.x() = -w * w * (r.x() - site_en_L_.x()) - 2.0 * d.horizontal_damping * w * v.x();
      a.y() = -w * w * (r.y() - site_en_L_.y()) - 2.0 * d.horizontal_damping * w * v.y();
      a.z() = decel + d.velocity_gain_per_s * (v_ref - v.z());
      return ThrustFor(a, nav, nan);
    }
    case FlightPhase::kOrbit:
    case FlightPhase::kDescentCoast:
    case FlightPhase::kLanded:
      break;
  }
  GuidanceCommand off;
  off.throttle = 0.0;
  off.tgo_s = nan;
  return off;
}

double DescentGuidance::CalcPhaseEndFunction(FlightPhase phase, const NavEstimate& nav) const {
  switch (phase) {
    case FlightPhase::kBraking:
      return CalcHeightAboveSite(nav.p_MB_M) - config_.approach.gate_height_m;
    case FlightPhase::kApproach:
      return CalcHeightAboveSite(nav.p_MB_M) - config_.vertical_descent.start_height_m;
    case FlightPhase::kVerticalDescent:
      return CalcHeightAboveSite(nav.p_MB_M) - config_.vertical_descent.cutoff_height_m;
    default:
      return std::numeric_limits<double>::quiet_NaN();
  }
}

std::string RetargetResult::BriefReport() const {
  return fmt::format(
      "site ({:.1f} E, {:.1f} N) m: {}; delta-V {:.1f} of {:.1f} m/s, propellant {:.0f} of {:.0f} "
      "kg, peak throttle demand {:.3f}{}",
      site_en_L.x(), site_en_L.y(), accepted ? "accepted" : "rejected", delta_v_required_mps,
      delta_v_available_mps, propellant_required_kg, propellant_available_kg, peak_throttle_demand,
      reason.empty() ? "" : " (" + reason + ")");
}

RetargetResult DescentGuidance::Retarget(const Eigen::Vector2d& site_en_L, double site_height_m,
                                         const NavEstimate& nav) {
  RetargetResult res;
  res.site_en_L = site_en_L;
  res.site_height_m = site_height_m;
  if (phase_ != FlightPhase::kBraking && phase_ != FlightPhase::kApproach) {
    res.reason = "a divert is flown only in the braking and approach phases";
    return res;
  }
  if (!std::isfinite(site_height_m) || !site_en_L.allFinite()) {
    res.reason = "the site or its height is not finite";
    return res;
  }
  const bool braking = phase_ == FlightPhase::kBraking;
  const double duration = braking ? config_.braking_duration_s : config_.approach.duration_s;
  const double tgo = duration - (nav.t_s - phase_start_s_);
  if (frozen_ || !(tgo > config_.freeze_tgo_s)) {
    res.reason = fmt::format("too late: time-to-go {:.1f} s is below freeze_tgo_s", tgo);
    return res;
  }
  const VerticalDescentDesign& vd = config_.vertical_descent;
  const Eigen::Vector3d shift(site_en_L.x() - site_en_L_.x(), site_en_L.y() - site_en_L_.y(),
                              site_height_m - site_height_m_);
  PhaseTarget approach = approach_target_;
  approach.p_L += shift;
  PhaseTarget braking_target = braking_target_;
  braking_target.p_L += shift;

  // Delta-V of the rest of the phase: the plan's thrust acceleration over the
  // time-to-go (Simpson's rule, apparent gravity held at the vehicle); in
  // braking, the approach is added from the shifted gate with its design
  // acceleration (a straight-line flight of constant total acceleration).
  const Eigen::Matrix3d& R_ML = L_.R_ML();
  const Eigen::Vector3d g_L = R_ML.transpose() * CalcApparentGravity(nav.p_MB_M, nav.v_MB_M);
  const Eigen::Vector3d r = L_.ToL(nav.p_MB_M);
  const Eigen::Vector3d v = R_ML.transpose() * nav.v_MB_M;
  const QuadraticPlan plan = CalcQuadraticPlan(r, v, braking ? braking_target : approach, tgo);
  constexpr int kIntervals = 40;  // even, for Simpson's rule
  double dv = 0.0;
  double peak_accel = 0.0;
  for (int i = 0; i <= kIntervals; ++i) {
    const double tau = tgo * i / kIntervals;
    const double a = (plan.At(tau) - g_L).norm();
    peak_accel = std::max(peak_accel, a);
    const double w = (i == 0 || i == kIntervals) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    dv += w * a;
  }
  dv *= tgo / (3.0 * kIntervals);
  if (braking) dv += (approach.a_L - g_L).norm() * config_.approach.duration_s;
  const double v0 = std::sqrt(vd.touchdown_speed_mps * vd.touchdown_speed_mps +
                              2.0 * vd.deceleration_mps2 * vd.start_height_m);
  const double t_vd =
      vd.deceleration_mps2 > 0 ? (v0 - vd.touchdown_speed_mps) / vd.deceleration_mps2 : 0.0;
  dv += (g_L.norm() + vd.deceleration_mps2) * t_vd;
  res.delta_v_required_mps = dv;
  res.peak_throttle_demand = peak_accel * nav.mass_kg / limits_.rated_thrust_n;
  const double inf = std::numeric_limits<double>::infinity();
  if (limits_.dry_mass_kg > 0 && limits_.exhaust_velocity_mps > 0) {
    res.delta_v_available_mps =
        nav.mass_kg > limits_.dry_mass_kg
            ? limits_.exhaust_velocity_mps * std::log(nav.mass_kg / limits_.dry_mass_kg)
            : 0.0;
    res.propellant_available_kg = std::max(nav.mass_kg - limits_.dry_mass_kg, 0.0);
    res.propellant_required_kg = nav.mass_kg * (1.0 - std::exp(-dv / limits_.exhaust_velocity_mps));
  } else {
    res.delta_v_available_mps = inf;
    res.propellant_available_kg = inf;
    res.propellant_required_kg = 0.0;
  }
  if (res.delta_v_required_mps > res.delta_v_available_mps) {
    res.reason = "not enough delta-V";
    return res;
  }
  if (res.peak_throttle_demand > limits_.throttle_max) {
    res.reason = "the new plan needs more thrust than the engine has";
    return res;
  }
  res.accepted = true;
  approach_target_ = approach;
  braking_target_ = braking_target;
  site_en_L_ = site_en_L;
  site_height_m_ = site_height_m;
  return res;
}

}  // namespace trnsim
