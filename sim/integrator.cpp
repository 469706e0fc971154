#include "sim/integrator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace trnsim {
namespace {
// Dormand-Prince 5(4) tableau.
constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                 a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double a71 = 35.0 / 384, a73 = 500.0 / 1113, a74 = 125.0 / 192, a75 = -2187.0 / 6784,
                 a76 = 11.0 / 84;
// Error coefficients (5th minus 4th order).
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                 e6 = 22.0 / 525, e7 = -1.0 / 40;
// Dense output (Hairer's DOPRI5 contd5).
constexpr double d1 = -12715105075.0 / 11282082432.0, d3 = 87487479700.0 / 32700410799.0,
                 d4 = -10690763975.0 / 1880347072.0, d5 = 701980252875.0 / 199316789632.0,
                 d6 = -1453857185.0 / 822651844.0, d7 = 69997945.0 / 29380423.0;

double Sign(double x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0); }

bool Crosses(double g0, double g1, int direction) {
  if (direction < 0) return g0 > 0 && g1 <= 0;
  if (direction > 0) return g0 < 0 && g1 >= 0;
  return (g0 > 0 && g1 <= 0) || (g0 < 0 && g1 >= 0);
}
}  // namespace

DormandPrince45::DormandPrince45(Rk45Options options)
    : options_(options), h_(options.initial_step_s) {}

void DormandPrince45::TakeStep(const Derivative& f, double t, const SimState& y, const SimState& k1,
                               double h, Step* s, long* evals) const {
  SimState* k = s->k;
  k[0] = k1;
  k[1] = f(t + c2 * h, y + h * (a21 * k[0]));
  k[2] = f(t + c3 * h, y + h * (a31 * k[0] + a32 * k[1]));
  k[3] = f(t + c4 * h, y + h * (a41 * k[0] + a42 * k[1] + a43 * k[2]));
  k[4] = f(t + c5 * h, y + h * (a51 * k[0] + a52 * k[1] + a53 * k[2] + a54 * k[3]));
  k[5] = f(t + h, y + h * (a61 * k[0] + a62 * k[1] + a63 * k[2] + a64 * k[3] + a65 * k[4]));
  s->y1 = y + h * (a71 * k[0] + a73 * k[2] + a74 * k[3] + a75 * k[4] + a76 * k[5]);
  k[6] = f(t + h, s->y1);
  *evals += 6;
  const SimState err = h * (e1 * k[0] + e3 * k[2] + e4 * k[3] + e5 * k[4] + e6 * k[5] + e7 * k[6]);
  s->err = ErrorNorm(y, s->y1, err);
}

double DormandPrince45::ErrorNorm(const SimState& y0, const SimState& y1,
                                  const SimState& err) const {
  double sum = 0.0;
  for (int i = 0; i < 8; ++i) {
    const double atol = i < 3    ? options_.abs_tol_position_m
                        : i < 6  ? options_.abs_tol_velocity_mps
                        : i == 6 ? options_.abs_tol_mass_kg
                                 : options_.abs_tol_dv_mps;
    const double sc = atol + options_.rel_tol * std::max(std::abs(y0[i]), std::abs(y1[i]));
    const double e = err[i] / sc;
    sum += e * e;
  }
  return std::sqrt(sum / 8.0);
}

SimState DormandPrince45::DenseOutput(const SimState& y0, const Step& s, double h, double theta) {
  const SimState& y1 = s.y1;
  const SimState* k = s.k;
  const SimState r2 = y1 - y0;
  const SimState r3 = h * k[0] - r2;
  const SimState r4 = r2 - h * k[6] - r3;
  const SimState r5 = h * (d1 * k[0] + d3 * k[2] + d4 * k[3] + d5 * k[4] + d6 * k[5] + d7 * k[6]);
  const double th1 = 1.0 - theta;
  return y0 + theta * (r2 + th1 * (r3 + theta * (r4 + th1 * r5)));
}

IntegrationResult DormandPrince45::Integrate(const Derivative& f, double t0, const SimState& y0,
                                             double t_end, const std::vector<EventFunction>& events,
                                             DenseSampler* sampler) {
  std::vector<DenseSampler*> samplers;
  if (sampler) samplers.push_back(sampler);
  return Integrate(f, t0, y0, t_end, events, samplers);
}

IntegrationResult DormandPrince45::Integrate(const Derivative& f, double t0, const SimState& y0,
                                             double t_end, const std::vector<EventFunction>& events,
                                             const std::vector<DenseSampler*>& samplers) {
  IntegrationResult r;
  r.t = t0;
  r.y = y0;
  if (!(t_end > t0)) return r;
  SimState k1 = f(t0, y0);
  r.evaluations = 1;
  std::vector<double> g0(events.size());
  for (size_t i = 0; i < events.size(); ++i) g0[i] = events[i].g(t0, y0);

  double t = t0;
  SimState y = y0;
  double h = std::clamp(h_, options_.min_step_s, options_.max_step_s);
  Step step;
  while (true) {
    if (r.steps + r.rejected_steps > options_.max_steps) {
      throw std::runtime_error("RK45: too many steps");
    }
    const double remaining = t_end - t;
    bool last = false;
    double h_try = h;
    // Land exactly on t_end (and avoid a sliver of a last step).
    if (h_try >= remaining * (1.0 - 1e-12) || remaining - h_try < 1e-3 * h_try) {
      h_try = remaining;
      last = true;
    }
    TakeStep(f, t, y, k1, h_try, &step, &r.evaluations);
    if (!(step.err <= 1.0) || !step.y1.allFinite()) {
      const double fac =
          std::isfinite(step.err) ? std::max(0.2, 0.9 * std::pow(step.err, -0.2)) : 0.2;
      h = h_try * fac;
      ++r.rejected_steps;
      if (h < options_.min_step_s) throw std::runtime_error("RK45: step size underflow");
      continue;
    }
    ++r.steps;
    const double t1 = last ? t_end : t + h_try;
    // Event detection on the accepted step.
    int fired = -1;
    double t_fire = t1;
    for (size_t i = 0; i < events.size(); ++i) {
      const double g1 = events[i].g(t1, step.y1);
      if (!Crosses(g0[i], g1, events[i].direction)) {
        continue;
      }
      // Illinois on theta in [0, 1] using the dense output.
      double a = 0.0, b = 1.0, ga = g0[i], gb = g1;
      int side = 0;
      double th = 1.0;
      for (int it = 0; it < 200; ++it) {
        th = (ga * b - gb * a) / (ga - gb);
        if (!(th > a && th < b)) th = 0.5 * (a + b);
        const double gt = events[i].g(t + th * h_try, DenseOutput(y, step, h_try, th));
        if (Sign(gt) == Sign(gb) || gt == 0.0) {
          b = th;
          gb = gt;
          if (side == -1) ga *= 0.5;
          side = -1;
        } else {
          a = th;
          ga = gt;
          if (side == +1) gb *= 0.5;
          side = +1;
        }
        if ((b - a) * h_try < options_.time_tolerance_s || gt == 0.0) break;
      }
      // The root lies in [a, b]; take b so that the event has certainly happened.
      const double tr = t + b * h_try;
      if (fired < 0 || tr < t_fire) {
        fired = static_cast<int>(i);
        t_fire = tr;
      }
    }
    for (DenseSampler* sampler : samplers) {
      if (!sampler || !sampler->emit) continue;
      const double t_stop = fired >= 0 ? t_fire : t1;
      while (static_cast<double>(sampler->next_us) * 1e-6 <= t_stop) {
        const double ts = static_cast<double>(sampler->next_us) * 1e-6;
        if (fired >= 0 && ts >= t_fire) break;
        if (ts >= t) {
          const double th = (ts - t) / h_try;
          sampler->emit(ts, th >= 1.0 ? step.y1 : DenseOutput(y, step, h_try, th));
        }
        sampler->next_us += sampler->period_us;
      }
    }
    if (fired >= 0) {
      // Re-take the step exactly to the root for a fifth-order state.
      const double hr = t_fire - t;
      if (hr > 0) {
        Step s2;
        TakeStep(f, t, y, k1, hr, &s2, &r.evaluations);
        r.y = s2.y1;
      } else {
        r.y = y;
      }
      r.t = t_fire;
      r.event_index = fired;
      h_ = std::max(h, options_.min_step_s);
      return r;
    }
    t = t1;
    y = step.y1;
    k1 = step.k[6];
    for (size_t i = 0; i < events.size(); ++i) g0[i] = events[i].g(t, y);
    // Step-size update (no growth right after a rejection is not needed for
    // smooth problems; keep the standard safety factors).
    const double fac = step.err > 0 ? 0.9 * std::pow(step.err, -0.2) : 5.0;
    const double h_next =
        std::clamp(h_try * std::clamp(fac, 0.2, 5.0), options_.min_step_s, options_.max_step_s);
    if (!last)
      h = h_next;
    else
      h = std::max(h, h_next);
    if (last) {
      r.t = t_end;
      r.y = y;
      h_ = h;
      return r;
    }
  }
}

}  // namespace trnsim
