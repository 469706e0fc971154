#include "sim/targeter.h"

#include <fmt/format.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace trnsim {

TargetingConfig LoadTargetingConfig(const ConfigNode& node) {
  TargetingConfig c;
  node.Read("periapsis_altitude_m", &c.periapsis_altitude_m);
  node.Read("solve_delta_v", &c.solve_delta_v);
  node.Read("ignition_throttle", &c.ignition_throttle);
  node.Read("peak_throttle", &c.peak_throttle);
  node.Read("max_braking_throttle", &c.max_braking_throttle);
  node.Read("max_iterations", &c.max_iterations);
  node.Read("periapsis_tolerance_m", &c.periapsis_tolerance_m);
  node.Read("throttle_tolerance", &c.throttle_tolerance);
  node.Read("max_gate_position_error_m", &c.max_gate_position_error_m);
  node.Read("max_gate_velocity_error_mps", &c.max_gate_velocity_error_mps);
  node.Read("optimize_propellant", &c.optimize_propellant);
  node.Read("optimize_max_throttle", &c.optimize_max_throttle);
  node.Read("optimize_min_ignition_throttle", &c.optimize_min_ignition_throttle);
  node.Read("optimize_iterations", &c.optimize_iterations);
  node.Read("scan_start_fraction", &c.scan_start_fraction);
  node.Read("scan_growth", &c.scan_growth);
  node.CheckRange("scan_start_fraction", c.scan_start_fraction, 0.1, 1.0);
  node.CheckRange("scan_growth", c.scan_growth, 1.001, 2.0);
  node.CheckRange("periapsis_altitude_m", c.periapsis_altitude_m, 1000.0, 200000.0);
  node.CheckRange("ignition_throttle", c.ignition_throttle, 0.05, 1.0);
  node.CheckRange("peak_throttle", c.peak_throttle, c.ignition_throttle, 1.0, true);
  node.CheckRange("max_braking_throttle", c.max_braking_throttle, c.peak_throttle, 1.0);
  node.CheckRange("max_iterations", c.max_iterations, 1, 1000);
  node.CheckRange("periapsis_tolerance_m", c.periapsis_tolerance_m, 0.0, 10000.0, true);
  node.CheckRange("throttle_tolerance", c.throttle_tolerance, 0.0, 0.1, true);
  node.CheckPositive("max_gate_position_error_m", c.max_gate_position_error_m);
  node.CheckPositive("max_gate_velocity_error_mps", c.max_gate_velocity_error_mps);
  node.CheckRange("optimize_max_throttle", c.optimize_max_throttle, 0.1, 1.0);
  node.CheckRange("optimize_min_ignition_throttle", c.optimize_min_ignition_throttle, 0.05,
                  c.optimize_max_throttle, false, true);
  node.CheckRange("optimize_iterations", c.optimize_iterations, 1, 100);
  node.Finish();
  return c;
}

FlightPlan CalcInitialGuess(const FlightSimulator& sim, const TargetingConfig& config,
                            const VehicleConfig& vehicle, double pdi_altitude_m, double gm,
                            double initial_phase_rad, double gate_range_m) {
  const double R = Ellipsoid::Moon().a();
  const SimState& y0 = sim.initial_state();
  const double ra = y0.head<3>().norm();
  const double rp = R + config.periapsis_altitude_m;
  const double vc = std::sqrt(gm / ra);
  const double va = std::sqrt(2.0 * gm * rp / (ra * (ra + rp)));
  FlightPlan plan;
  plan.deorbit_delta_v_mps = vc - va;
  const double a = 0.5 * (ra + rp);
  const double e = (ra - rp) / (ra + rp);
  const double p = a * (1.0 - e * e);
  const double r_pdi = R + pdi_altitude_m;
  const double cos_nu = std::clamp((p / r_pdi - 1.0) / e, -1.0, 1.0);
  const double nu_pdi = std::acos(cos_nu);  // true anomaly of PDI before periapsis
  const double v_pdi = std::sqrt(gm * (2.0 / r_pdi - 1.0 / a));
  const double m0 =
      vehicle.mass_kg * std::exp(-plan.deorbit_delta_v_mps / vehicle.exhaust_velocity_mps());
  const double a_max = vehicle.thrust_at(1.0) / m0;
  const double u_mean = config.peak_throttle;
  const double mass_gain = std::exp(0.5 * v_pdi / vehicle.exhaust_velocity_mps());
  plan.braking_duration_s = v_pdi / (u_mean * a_max * mass_gain);
  const double D = 0.55 * v_pdi * plan.braking_duration_s + gate_range_m;
  const double phi_pdi = -D / R;
  const double phi_burn = phi_pdi + nu_pdi - kPi;
  const double n = std::sqrt(gm / (ra * ra * ra));
  plan.deorbit_time_s = (phi_burn + initial_phase_rad) / n;
  return plan;
}

namespace {}  // namespace

namespace {

// Solves the nominal targeting problem for the design values u_ign (throttle
// at PDI) and u_peak (largest braking throttle). Nested shooting:
//   inner: (deorbit time, delta-V) by Newton/LM with forward differences on
//          coast-only flights (to PDI) so that the periapsis is at its target
//          and the braking guidance demands u_ign at PDI, for a given braking
//          duration T;
//   outer: T by a scan from the short (saturated) side, then Illinois
//          regula falsi on peak(T) - u_peak: the first crossing is the
//          efficient branch (the throttle brakes hard from PDI; see targeter.h).
TargetingResult Solve(FlightSimulator& sim, const TargetingConfig& cfg, double u_ign, double u_peak,
                      double max_throttle, const FlightPlan& guess,
                      const std::function<void(const std::string&)>& log, const std::string& tag) {
  TargetingResult out;
  const bool dv_free = cfg.solve_delta_v;
  int iteration = 0;

  // Inner residuals on a coast-only flight.
  struct Inner {
    bool ok = false;
    Eigen::Vector2d r = Eigen::Vector2d::Zero();
    double periapsis_m = std::nan("");
    double u0 = std::nan("");
  };
  auto inner_eval = [&](const FlightPlan& p) {
    sim.set_stop_after(FlightPhase::kDescentCoast);
    const FlightResult f = sim.Fly(p);
    ++out.flights;
    Inner in;
    in.periapsis_m = f.periapsis_altitude_m;
    in.u0 = f.pdi_throttle_demand;
    in.ok = f.FindEvent("pdi") != nullptr && std::isfinite(in.u0) && std::isfinite(in.periapsis_m);
    in.r[0] = (in.u0 - u_ign) / 0.01;
    in.r[1] = dv_free ? (in.periapsis_m - cfg.periapsis_altitude_m) / 100.0 : 0.0;
    return in;
  };
  // Solves the inner problem in place; returns false when it cannot.
  auto inner_solve = [&](FlightPlan* p, Inner* last) -> bool {
    Inner cur = inner_eval(*p);
    // A periapsis above PDI: lower it first by the delta-V (secant on the periapsis).
    for (int k = 0; k < 20 && !cur.ok && dv_free && std::isfinite(cur.periapsis_m); ++k) {
      p->deorbit_delta_v_mps +=
          (cur.periapsis_m - cfg.periapsis_altitude_m) / 4400.0;  // ~4.4 km per m/s
      cur = inner_eval(*p);
    }
    if (!cur.ok) {
      *last = cur;
      return false;
    }
    const int n = dv_free ? 2 : 1;
    double lambda = 1e-4;
    for (int k = 0; k < cfg.max_iterations; ++k) {
      const bool done = std::abs(cur.r[0]) * 0.01 <= 0.2 * cfg.throttle_tolerance &&
                        (!dv_free || std::abs(cur.r[1]) * 100.0 <= 0.2 * cfg.periapsis_tolerance_m);
      if (done) break;
      Eigen::MatrixXd J(n, n);
      const double h[2] = {0.05, 0.0005};
      for (int j = 0; j < n; ++j) {
        FlightPlan q = *p;
        if (j == 0)
          q.deorbit_time_s += h[0];
        else
          q.deorbit_delta_v_mps += h[1];
        const Inner e = inner_eval(q);
        if (!e.ok) return false;
        J.col(j) = (e.r.head(n) - cur.r.head(n)) / h[j];
      }
      const Eigen::MatrixXd JtJ = J.transpose() * J;
      const Eigen::VectorXd g = J.transpose() * cur.r.head(n);
      bool accepted = false;
      for (int tries = 0; tries < 12 && !accepted; ++tries) {
        Eigen::MatrixXd A = JtJ;
        for (int i = 0; i < n; ++i) A(i, i) += lambda * std::max(JtJ(i, i), 1e-12);
        Eigen::VectorXd dx = -A.ldlt().solve(g);
        const double lim[2] = {200.0, 2.0};
        double scale = 1.0;
        for (int i = 0; i < n; ++i) {
          if (std::abs(dx[i]) > lim[i]) scale = std::min(scale, lim[i] / std::abs(dx[i]));
        }
        dx *= scale;
        FlightPlan q = *p;
        q.deorbit_time_s += dx[0];
        if (n > 1) q.deorbit_delta_v_mps += dx[1];
        const Inner e = inner_eval(q);
        if (e.ok && e.r.head(n).norm() < cur.r.head(n).norm()) {
          *p = q;
          cur = e;
          lambda = std::max(lambda * 0.1, 1e-12);
          accepted = true;
        } else {
          lambda *= 10.0;
        }
      }
      if (!accepted) break;
    }
    *last = cur;
    return std::abs(cur.r[0]) * 0.01 <= cfg.throttle_tolerance &&
           (!dv_free || std::abs(cur.r[1]) * 100.0 <= cfg.periapsis_tolerance_m);
  };

  // Outer function: peak braking throttle demand for a braking duration T.
  struct Outer {
    bool ok = false;
    FlightPlan plan;
    FlightResult flight;
    double peak = std::nan("");
    double g = std::nan("");
  };
  FlightPlan warm = guess;
  auto outer_eval = [&](double T) {
    Outer o;
    FlightPlan p = warm;
    p.braking_duration_s = T;
    Inner in;
    const bool inner_ok = inner_solve(&p, &in);
    if (inner_ok) {
      sim.set_stop_after(FlightPhase::kBraking);
      o.flight = sim.Fly(p);
      ++out.flights;
      const PhaseStats* br = o.flight.FindPhase(FlightPhase::kBraking);
      if (br) {
        o.peak = br->max_throttle_demand;
        o.ok = true;
        o.g = o.peak - u_peak;
        warm = p;
      }
    }
    o.plan = p;
    TargeterIteration it;
    it.iteration = iteration++;
    it.plan = p;
    it.residuals = {in.r[0], in.r[1], std::isfinite(o.g) ? o.g / 0.01 : std::nan("")};
    it.norm =
        Eigen::Vector3d(it.residuals[0], it.residuals[1], std::isfinite(o.g) ? o.g / 0.01 : 0.0)
            .norm();
    out.iterations.push_back(it);
    log(
        fmt::format("targeter{} iter {:2d}: braking T={:.3f} s -> deorbit t={:.3f} s dV={:.4f} m/s "
                    "| periapsis {:.1f} m, "
                    "PDI throttle {:.4f}, peak braking throttle {:.4f}, gate {}",
                    tag, it.iteration, T, p.deorbit_time_s, p.deorbit_delta_v_mps, in.periapsis_m,
                    in.u0, o.peak, o.flight.FindEvent("approach") ? "reached" : "missed"));
    return o;
  };

  // Scan from the short side: peak(T) > u_peak there (the engine saturates).
  double T_lo = cfg.scan_start_fraction * guess.braking_duration_s;
  Outer lo = outer_eval(T_lo);
  // Too short for the ignition throttle at any PDI distance: lengthen.
  for (int k = 0; k < 12 && !lo.ok; ++k) {
    T_lo *= 1.15;
    lo = outer_eval(T_lo);
  }
  for (int k = 0; k < 12 && lo.ok && lo.g <= 0.0; ++k) {
    T_lo *= 0.8;
    lo = outer_eval(T_lo);
  }
  Outer hi;
  double T_hi = T_lo;
  bool bracketed = false;
  for (int k = 0; k < 40 && lo.ok; ++k) {
    T_hi = T_lo * cfg.scan_growth;
    hi = outer_eval(T_hi);
    if (!hi.ok) break;
    if (hi.g <= 0.0) {
      bracketed = true;
      break;
    }
    T_lo = T_hi;
    lo = hi;
  }
  Outer best = hi;
  if (bracketed) {
    // Illinois regula falsi on g(T) = peak(T) - u_peak.
    double a = T_lo, b = T_hi, ga = lo.g, gb = hi.g;
    int side = 0;
    for (int k = 0; k < cfg.max_iterations; ++k) {
      const double T = (a * gb - b * ga) / (gb - ga);
      const Outer m = outer_eval(T);
      if (!m.ok) break;
      best = m;
      if (std::abs(m.g) <= cfg.throttle_tolerance) break;
      if ((m.g > 0) == (ga > 0)) {
        a = T;
        ga = m.g;
        if (side == +1) gb *= 0.5;
        side = +1;
      } else {
        b = T;
        gb = m.g;
        if (side == -1) ga *= 0.5;
        side = -1;
      }
    }
  }
  out.plan = best.plan;
  out.gate_run = best.flight;
  const EventRecord* gate = best.flight.FindEvent("approach");
  if (gate) out.propellant_to_gate_kg = sim.initial_state()[6] - gate->mass_kg;
  if (!bracketed || !best.ok || !(std::abs(best.g) <= cfg.throttle_tolerance)) {
    out.message = fmt::format(
        "targeter did not converge after {} trajectories: PDI throttle {:.3f} and peak braking "
        "throttle "
        "{:.3f} (last {:.4f}) with the periapsis at {:.0f} m cannot be met together; the gates "
        "cannot be "
        "met with this vehicle and design",
        out.flights, u_ign, u_peak, best.peak, cfg.periapsis_altitude_m);
    return out;
  }
  if (!gate) {
    out.message = "approach gate not reached: " + best.flight.reason;
    return out;
  }
  if (const PhaseStats* br = best.flight.FindPhase(FlightPhase::kBraking);
      br && br->max_throttle_demand > max_throttle + 1e-9) {
    out.message = fmt::format(
        "the braking phase needs throttle {:.3f} > the engine's {:.3f}: the gates cannot be met "
        "with this "
        "vehicle (lower targeting.ignition_throttle)",
        br->max_throttle_demand, max_throttle);
    return out;
  }
  const double pos_err = best.flight.gate_position_error_L.norm();
  const double vel_err = best.flight.gate_velocity_error_L.norm();
  if (!(pos_err <= cfg.max_gate_position_error_m) ||
      !(vel_err <= cfg.max_gate_velocity_error_mps)) {
    out.message = fmt::format(
        "approach gate missed by {:.2f} m and {:.3f} m/s (limits {:.1f} m, {:.2f} m/s)", pos_err,
        vel_err, cfg.max_gate_position_error_m, cfg.max_gate_velocity_error_mps);
    return out;
  }
  if (const PhaseStats* br = best.flight.FindPhase(FlightPhase::kBraking);
      br && br->min_throttle_demand_before_peak < 0.9 * br->first_throttle_demand) {
    // The inefficient branch (see targeter.h): say so rather than fly it silently.
    log(fmt::format(
        "targeter{}: warning: the braking throttle sags to {:.3f} before its peak (the long, "
        "inefficient braking branch)",
        tag, br->min_throttle_demand_before_peak));
  }
  out.success = true;
  out.message =
      fmt::format("converged in {} iterations, {} trajectories; gate errors {:.3f} m, {:.4f} m/s",
                  out.iterations.size(), out.flights, pos_err, vel_err);
  return out;
}

}  // namespace

TargetingResult SolveFlightPlan(FlightSimulator& sim, const TargetingConfig& cfg,
                                const FlightPlan& initial_guess,
                                const std::function<void(const std::string&)>& log) {
  TargetingResult nominal = Solve(sim, cfg, cfg.ignition_throttle, cfg.peak_throttle,
                                  cfg.max_braking_throttle, initial_guess, log, "");
  if (!nominal.success || !cfg.optimize_propellant) return nominal;

  // Optimizer: golden-section search over the ignition throttle; candidates
  // whose braking throttle exceeds optimize_max_throttle are rejected.
  log(fmt::format(
      "optimizer: nominal propellant to the gate {:.1f} kg; searching ignition throttle in "
      "[{:.2f}, {:.2f}] with peak throttle {:.3f}",
      nominal.propellant_to_gate_kg, cfg.optimize_min_ignition_throttle, cfg.optimize_max_throttle,
      cfg.optimize_max_throttle));
  const double u_max = cfg.optimize_max_throttle;
  FlightPlan warm = nominal.plan;
  int flights = nominal.flights;
  TargetingResult best = nominal;
  double best_u = cfg.ignition_throttle;
  bool have_best = false;
  auto cost = [&](double u) {
    TargetingResult r =
        Solve(sim, cfg, u, u_max, u_max, warm, log, fmt::format(" (opt u_ign={:.4f})", u));
    flights += r.flights;
    if (!r.success) return std::numeric_limits<double>::infinity();
    warm = r.plan;
    if (!have_best || r.propellant_to_gate_kg < best.propellant_to_gate_kg) {
      best = r;
      best_u = u;
      have_best = true;
    }
    return r.propellant_to_gate_kg;
  };
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = cfg.optimize_min_ignition_throttle, b = cfg.optimize_max_throttle;
  double c = b - phi * (b - a), d = a + phi * (b - a);
  double fc = cost(c), fd = cost(d);
  for (int k = 0; k < cfg.optimize_iterations; ++k) {
    if (fc <= fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - phi * (b - a);
      fc = cost(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + phi * (b - a);
      fd = cost(d);
    }
  }
  if (!have_best || best.propellant_to_gate_kg >= nominal.propellant_to_gate_kg) {
    log("optimizer: no candidate used less propellant than the nominal; keeping the nominal plan");
    nominal.optimized = true;
    nominal.nominal_plan = nominal.plan;
    nominal.nominal_propellant_to_gate_kg = nominal.propellant_to_gate_kg;
    nominal.optimized_ignition_throttle = cfg.ignition_throttle;
    nominal.optimized_peak_throttle =
        nominal.gate_run.FindPhase(FlightPhase::kBraking)->max_throttle_demand;
    nominal.flights = flights;
    return nominal;
  }
  best.optimized = true;
  best.nominal_plan = nominal.plan;
  best.nominal_propellant_to_gate_kg = nominal.propellant_to_gate_kg;
  best.optimized_ignition_throttle = best_u;
  best.optimized_peak_throttle =
      best.gate_run.FindPhase(FlightPhase::kBraking)->max_throttle_demand;
  best.flights = flights;
  log(fmt::format(
      "optimizer: ignition throttle {:.4f}, peak {:.3f}: propellant to the gate {:.1f} kg "
      "(nominal {:.1f} kg, saving {:.1f} kg)",
      best_u, u_max, best.propellant_to_gate_kg, nominal.propellant_to_gate_kg,
      nominal.propellant_to_gate_kg - best.propellant_to_gate_kg));
  return best;
}

}  // namespace trnsim
