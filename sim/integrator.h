#pragma once
// Adaptive Runge-Kutta 4(5) of Dormand & Prince (Hairer, Norsett & Wanner,
// "Solving ODEs I", 2nd ed., sec. II.5 and the DOPRI5 code) with its
// fourth-order continuous extension (dense output) and event location.
//
// Why hand-written: the state is tiny (8 numbers), the hot path is the
// right-hand side, and we need exact control over dense output, event
// location and step restarts at discontinuities (guidance commands are held
// piecewise constant), which Boost.Odeint does not give together with
// allocation-free steps; the scheme is ~100 lines and is tested against
// closed forms (tests/sim/integrator_test.cpp).
//
// Event location: an event is a scalar function g(t, y) with a direction. After
// every accepted step, g is evaluated at the step's end; a sign change in the
// requested direction is bracketed in the step and refined on the dense output
// by the Illinois (modified regula falsi) method to |dt| < time_tolerance_s
// (1e-7 s by default, far below the 1 ms requirement), and the step is then
// re-taken exactly to the root, so the state at the event is a fifth-order
// step result, not an interpolation. Integration never steps past an event.

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace trnsim {

/// State of the 3DOF vehicle: p_MB_M (3), v_MB_M (3), mass [kg], accumulated
/// thrust delta-V [m/s] (the integral of |thrust|/mass).
using SimState = Eigen::Matrix<double, 8, 1>;

struct Rk45Options {
  double rel_tol = 1e-10;
  /// Absolute tolerance per component (position, velocity, mass, delta-V).
  double abs_tol_position_m = 1e-4;
  double abs_tol_velocity_mps = 1e-7;
  double abs_tol_mass_kg = 1e-6;
  double abs_tol_dv_mps = 1e-7;
  double max_step_s = 120.0;
  double min_step_s = 1e-9;
  double initial_step_s = 1.0;
  /// Event roots are refined to this time tolerance.
  double time_tolerance_s = 1e-7;
  int max_steps = 10'000'000;
};

/// An event g(t, y) = 0. direction: -1 fires only when g goes from + to -,
/// +1 only from - to +, 0 on any sign change.
struct EventFunction {
  std::string name;
  std::function<double(double t, const SimState& y)> g;
  int direction = -1;
};

using Derivative = std::function<SimState(double t, const SimState& y)>;

/// Output at a fixed grid of times inside the steps (from the dense output,
/// so long coast steps need not be cut): emit(t, y) for every grid time
/// next_us, next_us + period_us, ... that the integration passes (up to and
/// including the end time, excluding times after an event root).
struct DenseSampler {
  int64_t next_us = 0;
  int64_t period_us = 1'000'000;
  std::function<void(double t, const SimState& y)> emit;
};

struct IntegrationResult {
  double t = 0.0;
  SimState y = SimState::Zero();
  /// Index into the events vector of the event that stopped the integration,
  /// -1 when t_end was reached.
  int event_index = -1;
  long steps = 0;
  long rejected_steps = 0;
  long evaluations = 0;
};

/// The Dormand-Prince integrator. Keeps the last step size between calls so
/// that consecutive segments start with a good guess.
class DormandPrince45 {
 public:
  explicit DormandPrince45(Rk45Options options = {});

  /// Integrates y' = f(t, y) from (t0, y0) to t_end, or to the first event
  /// root, whichever comes first. Throws std::runtime_error when the step
  /// size underflows (a bug or a singular right-hand side).
  IntegrationResult Integrate(const Derivative& f, double t0, const SimState& y0, double t_end,
                              const std::vector<EventFunction>& events = {},
                              DenseSampler* sampler = nullptr);
  /// The same with several dense-output grids (each emits in time order).
  IntegrationResult Integrate(const Derivative& f, double t0, const SimState& y0, double t_end,
                              const std::vector<EventFunction>& events,
                              const std::vector<DenseSampler*>& samplers);

  const Rk45Options& options() const { return options_; }
  /// Step size to try next.
  double next_step_s() const { return h_; }
  void set_next_step_s(double h) { h_ = h; }

 private:
  struct Step {
    SimState y1;
    SimState k[7];
    double err = 0.0;
  };
  void TakeStep(const Derivative& f, double t, const SimState& y, const SimState& k1, double h,
                Step* step, long* evals) const;
  double ErrorNorm(const SimState& y0, const SimState& y1, const SimState& err) const;
  static SimState DenseOutput(const SimState& y0, const Step& s, double h, double theta);

  Rk45Options options_;
  double h_;
};

}  // namespace trnsim
