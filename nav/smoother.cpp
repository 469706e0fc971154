#include "nav/smoother.h"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <functional>
#include <type_traits>
#include <variant>

#include "core/frames.h"
#include "env/moon.h"
#include "nav/nav_models.h"

namespace trnsim {
namespace {

namespace nm = navmodel;
constexpr int kK = 12;  // a keyframe: p, v, b_a, dg (state rows 0-11)
constexpr int kC = 8;   // the calibration: b_alt, s_alt, b_vel, s_vel (state rows 12-19)
static_assert(nm::kBalt == kK && nm::kKin == kK && nm::kN == kK + kC,
              "the state is a keyframe, then the calibration");
constexpr double kMaxChunk_s = 1.0;
using VecK = Eigen::Matrix<double, kK, 1>;
using MatK = Eigen::Matrix<double, kK, kK>;
using VecC = Eigen::Matrix<double, kC, 1>;
using RowMajorX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// An interval of constant specific force: one IMU sample (or the part of it
// after the head's time), a held force up to a measurement, or a coast.
struct Span {
  double t0 = 0.0;
  double dt = 0.0;
  Eigen::Vector3d f_B = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_MB = Eigen::Matrix3d::Identity();
  Eigen::Vector3d density = Eigen::Vector3d::Zero();  // white-noise density [m/s^2/sqrt(Hz)]
  bool imu = false;
};

// Spans of at most kMaxChunk_s preintegrated: the force terms are exact for
// a bias constant over the chunk; q_int is the integral of the velocity
// noise density.
struct Chunk {
  double T = 0.0;
  Eigen::Vector3d dv = Eigen::Vector3d::Zero();
  Eigen::Vector3d dp = Eigen::Vector3d::Zero();
  Eigen::Matrix3d Jv = Eigen::Matrix3d::Zero();  // d dv / d b_a
  Eigen::Matrix3d Jp = Eigen::Matrix3d::Zero();  // d dp / d b_a
  Eigen::Matrix3d q_int = Eigen::Matrix3d::Zero();
};

// The chunks of `spans` over [t_from, t_to]; time the spans do not cover is
// a coast (no specific force).
std::vector<Chunk> Preintegrate(const std::vector<Span>& spans, double t_from, double t_to,
                                double gravity_noise) {
  std::vector<Chunk> chunks;
  const Eigen::Matrix3d q_g = Eigen::Matrix3d::Identity() * (gravity_noise * gravity_noise);
  auto add = [&](double dt, const Span* s) {
    while (dt > 0.0) {
      if (chunks.empty() || chunks.back().T >= kMaxChunk_s * (1.0 - 1e-9)) chunks.emplace_back();
      Chunk& c = chunks.back();
      const double h = std::min(dt, kMaxChunk_s - c.T);
      const double step = h > 1e-12 ? h : dt;
      Eigen::Vector3d f_M = Eigen::Vector3d::Zero();
      Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
      Eigen::Matrix3d q = q_g;
      if (s != nullptr && s->imu) {
        R = s->R_MB;
        f_M = R * s->f_B;
        q += R * s->density.cwiseAbs2().asDiagonal() * R.transpose();
      }
      c.dp += c.dv * step + 0.5 * f_M * step * step;
      c.Jp += c.Jv * step - 0.5 * R * step * step;
      c.dv += f_M * step;
      c.Jv -= R * step;
      c.q_int += q * step;
      c.T += step;
      dt -= step;
    }
  };
  double t = t_from;
  for (const Span& s : spans) {
    const double a = std::max(s.t0, t), b = std::min(s.t0 + s.dt, t_to);
    if (b <= t) continue;
    if (a > t) add(a - t, nullptr);
    if (b > a) add(b - a, &s);
    t = std::max(t, b);
    if (t >= t_to) break;
  }
  if (t_to > t) add(t_to - t, nullptr);
  return chunks;
}

// Position, velocity, accelerometer bias and gravity error carried over
// chunks with the onboard gravity, by Heun's rule; the transition matrix and
// the process noise of the carried interval. The gravity error is held over a
// chunk and decays at its end (nav/nav_filter.h).
class Kinematics {
 public:
  Kinematics(const GravityModel& gravity, const NavFilterConfig& config)
      : gravity_(gravity),
        config_(config),
        q_ba_(config.accel_bias_walk_mps2_rts * config.accel_bias_walk_mps2_rts) {}

  VecK Carry(const VecK& x0, const std::vector<Chunk>& chunks, MatK* Phi = nullptr,
             MatK* Q = nullptr) const {
    static const Eigen::Vector3d w = MoonAngularVelocity();
    static const Eigen::Matrix3d W = Skew(w);
    VecK x = x0;
    if (Phi) Phi->setIdentity();
    if (Q) Q->setZero();
    auto accel = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& v) -> Eigen::Vector3d {
      return gravity_.CalcAcceleration(p) - 2.0 * w.cross(v) - w.cross(w.cross(p));
    };
    for (const Chunk& c : chunks) {
      const double T = c.T;
      const Eigen::Vector3d p = x.segment<3>(0), v = x.segment<3>(3), ba = x.segment<3>(6);
      const Eigen::Vector3d dg = x.segment<3>(9);
      const Eigen::Vector3d dvf = c.dv + c.Jv * ba + dg * T,
                            dpf = c.dp + c.Jp * ba + dg * (0.5 * T * T);
      const Eigen::Vector3d a0 = accel(p, v);
      const Eigen::Vector3d ps = p + v * T + 0.5 * a0 * T * T + dpf, vs = v + a0 * T + dvf;
      const Eigen::Vector3d a1 = accel(ps, vs);
      const nm::GravityErrorStep ge = nm::CalcGravityErrorStep(config_, v.norm(), T);
      x.segment<3>(0) = p + v * T + T * T / 6.0 * (2.0 * a0 + a1) + dpf;
      x.segment<3>(3) = v + 0.5 * T * (a0 + a1) + dvf;
      x.segment<3>(9) = dg * ge.phi;
      if (Phi || Q) {
        const double r = p.norm();
        const Eigen::Vector3d u = p / r;
        const Eigen::Matrix3d G =
            gravity_.gm() / (r * r * r) * (3.0 * u * u.transpose() - Eigen::Matrix3d::Identity());
        Eigen::Matrix<double, 6, 6> F = Eigen::Matrix<double, 6, 6>::Zero();
        F.block<3, 3>(0, 3).setIdentity();
        F.block<3, 3>(3, 0) = G - W * W;
        F.block<3, 3>(3, 3) = -2.0 * W;
        const Eigen::Matrix<double, 6, 6> Fh = F * T;
        MatK P = MatK::Identity();
        P.topLeftCorner<6, 6>() += Fh + 0.5 * Fh * Fh;
        P.block<3, 3>(0, 6) = c.Jp;
        P.block<3, 3>(3, 6) = c.Jv;
        P.block<3, 3>(0, 9) = Eigen::Matrix3d::Identity() * (0.5 * T * T);
        P.block<3, 3>(3, 9) = Eigen::Matrix3d::Identity() * T;
        P.block<3, 3>(9, 9) = Eigen::Matrix3d::Identity() * ge.phi;
        MatK Qc = MatK::Zero();
        const Eigen::Matrix3d qbar = T > 0.0 ? Eigen::Matrix3d(c.q_int / T) : c.q_int;
        Qc.block<3, 3>(0, 0) = qbar * (T * T * T / 3.0);
        Qc.block<3, 3>(0, 3) = qbar * (T * T / 2.0);
        Qc.block<3, 3>(3, 0) = qbar * (T * T / 2.0);
        Qc.block<3, 3>(3, 3) = qbar * T;
        Qc.block<3, 3>(6, 6) = Eigen::Matrix3d::Identity() * (q_ba_ * T);
        Qc.block<3, 3>(9, 9) = Eigen::Matrix3d::Identity() * ge.q;
        if (Phi) *Phi = P * *Phi;
        if (Q) *Q = P * *Q * P.transpose() + Qc;
      }
    }
    return x;
  }

 private:
  const GravityModel& gravity_;
  const NavFilterConfig& config_;
  double q_ba_;
};

// The inverse of a lower Cholesky factor of a covariance: the whitening W
// with W' W = cov^-1.
template <int N>
Eigen::Matrix<double, N, N> Whitening(const Eigen::Matrix<double, N, N>& cov) {
  const Eigen::Matrix<double, N, N> sym = 0.5 * (cov + cov.transpose());
  Eigen::LLT<Eigen::Matrix<double, N, N>> llt(sym);
  if (llt.info() != Eigen::Success) {
    // Positive semi-definite (a state with no noise): a floor on the diagonal.
    Eigen::Matrix<double, N, N> fixed = sym;
    const double floor = 1e-12 * std::max(sym.diagonal().maxCoeff(), 1e-12);
    fixed.diagonal().array() += floor;
    llt.compute(fixed);
  }
  const Eigen::Matrix<double, N, N> L = llt.matrixL();
  return L.inverse();
}

// A keyframe: nominal + delta (Ceres's parameter block), and the IMU spans
// from its time to the next keyframe's.
struct Keyframe {
  double t = 0.0;
  VecK nominal = VecK::Zero();
  double delta[kK] = {0};
  std::vector<Span> spans;
  VecK x() const { return nominal + Eigen::Map<const VecK>(delta); }
  void Fold() {
    nominal = x();
    std::fill(std::begin(delta), std::end(delta), 0.0);
  }
};

struct Calibration {
  VecC nominal = VecC::Zero();
  double delta[kC] = {0};
  VecC x() const { return nominal + Eigen::Map<const VecC>(delta); }
  void Fold() {
    nominal = x();
    std::fill(std::begin(delta), std::end(delta), 0.0);
  }
};

// Motion between keyframes a and b: W (x_b - Carry(x_a)).
class MotionFactor final : public ceres::SizedCostFunction<kK, kK, kK> {
 public:
  MotionFactor(const Kinematics& kin, const Keyframe& a, const Keyframe& b,
               std::vector<Chunk> chunks)
      : kin_(kin), a_(a), b_(b), chunks_(std::move(chunks)) {
    MatK Phi, Q;
    kin_.Carry(a_.x(), chunks_, &Phi, &Q);
    W_ = Whitening<kK>(Q);
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const VecK xa = a_.nominal + Eigen::Map<const VecK>(params[0]);
    const VecK xb = b_.nominal + Eigen::Map<const VecK>(params[1]);
    MatK Phi;
    const VecK f = kin_.Carry(xa, chunks_, jacobians && jacobians[0] ? &Phi : nullptr);
    Eigen::Map<VecK>{residuals} = W_ * (xb - f);
    if (jacobians) {
      if (jacobians[0]) {
        Eigen::Map<Eigen::Matrix<double, kK, kK, Eigen::RowMajor>>{jacobians[0]} = -W_ * Phi;
      }
      if (jacobians[1])
        Eigen::Map<Eigen::Matrix<double, kK, kK, Eigen::RowMajor>>{jacobians[1]} = W_;
    }
    return true;
  }

 private:
  const Kinematics& kin_;
  const Keyframe& a_;
  const Keyframe& b_;
  std::vector<Chunk> chunks_;
  MatK W_;
};

// A measurement linearised at its attachment: W (y0 - H9 (x_k - x_k0) - H8 (c - c0)).
class MeasurementFactor final : public ceres::CostFunction {
 public:
  MeasurementFactor(const Keyframe& k, const Calibration& cal, int dim)
      : k_(k), cal_(cal), dim_(dim) {
    set_num_residuals(dim);
    mutable_parameter_block_sizes()->push_back(kK);
    mutable_parameter_block_sizes()->push_back(kC);
  }
  // The linearisation: innovation y0 at (x_k0, c0), the measurement's H on
  // the state at its time, the partial interval's transition and noise, R.
  void Set(const Eigen::VectorXd& y0, const Eigen::MatrixXd& H, const MatK& Phi_t, const MatK& Q_t,
           const Eigen::MatrixXd& R, const VecK& x_k0, const VecC& c0) {
    y0_ = y0;
    HK_ = H.leftCols<kK>() * Phi_t;
    HC_ = H.rightCols<kC>();
    const Eigen::MatrixXd Hpv = H.leftCols<kK>();
    Eigen::MatrixXd cov = R + Hpv * Q_t * Hpv.transpose();
    cov = 0.5 * (cov + cov.transpose());
    const Eigen::MatrixXd L = cov.llt().matrixL();
    W_ = L.inverse();
    x_k0_ = x_k0;
    c0_ = c0;
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const VecK dk = k_.nominal + Eigen::Map<const VecK>(params[0]) - x_k0_;
    const VecC dc = cal_.nominal + Eigen::Map<const VecC>(params[1]) - c0_;
    Eigen::Map<Eigen::VectorXd>{residuals, dim_} = W_ * (y0_ - HK_ * dk - HC_ * dc);
    if (jacobians) {
      if (jacobians[0]) Eigen::Map<RowMajorX>{jacobians[0], dim_, kK} = -W_ * HK_;
      if (jacobians[1]) Eigen::Map<RowMajorX>{jacobians[1], dim_, kC} = -W_ * HC_;
    }
    return true;
  }

 private:
  const Keyframe& k_;
  const Calibration& cal_;
  int dim_;
  Eigen::VectorXd y0_;
  Eigen::MatrixXd HK_, HC_, W_;
  VecK x_k0_;
  VecC c0_;
};

// The marginalised past: A (y - y_lin) + b on y = (keyframe, calibration).
class PriorFactor final : public ceres::SizedCostFunction<kK + kC, kK, kC> {
 public:
  PriorFactor(const Keyframe& k, const Calibration& cal, Eigen::MatrixXd A, Eigen::VectorXd b,
              Eigen::VectorXd y_lin)
      : k_(k), cal_(cal), A_(std::move(A)), b_(std::move(b)), y_lin_(std::move(y_lin)) {}
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    Eigen::Matrix<double, kK + kC, 1> y;
    y.head<kK>() = k_.nominal + Eigen::Map<const VecK>(params[0]);
    y.tail<kC>() = cal_.nominal + Eigen::Map<const VecC>(params[1]);
    Eigen::Map<Eigen::Matrix<double, kK + kC, 1>>{residuals} = A_ * (y - y_lin_) + b_;
    if (jacobians) {
      if (jacobians[0]) {
        Eigen::Map<Eigen::Matrix<double, kK + kC, kK, Eigen::RowMajor>>{jacobians[0]} =
            A_.leftCols<kK>();
      }
      if (jacobians[1]) {
        Eigen::Map<Eigen::Matrix<double, kK + kC, kC, Eigen::RowMajor>>{jacobians[1]} =
            A_.rightCols<kC>();
      }
    }
    return true;
  }

 private:
  const Keyframe& k_;
  const Calibration& cal_;
  Eigen::MatrixXd A_;
  Eigen::VectorXd b_;
  Eigen::VectorXd y_lin_;
};

// An altimeter factor's inputs, kept to re-linearise it.
struct AltimeterInputs {
  AltimeterMeasurement m;
  Eigen::Matrix3d P_pos;
  double dt_since_last_s = 0.0;
  double baseline_m = 0.0;  // the smaller horizontal 1-sigma of the plane fit
  Eigen::Vector3d p_lin = Eigen::Vector3d::Zero();
};

struct Attached {
  std::unique_ptr<MeasurementFactor> factor;
  ceres::ResidualBlockId id = nullptr;
  bool altimeter = false;
  AltimeterInputs alt;
  double t = 0.0;
};

}  // namespace

// Stops a solve once a successful step changes the cost (half the sum of the
// squared whitened residuals: chi-square units) by less than 1e-6, or the
// cost itself is below it: the estimate then moves by about a thousandth of
// a sigma, and Ceres's relative tolerance alone would iterate on rounding in
// a window whose measurements agree with it.
class CostChangeTolerance final : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration > 0 && s.step_is_successful &&
        (std::abs(s.cost_change) < 1e-6 || s.cost < 1e-6)) {
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }
};

struct Smoother::Impl {
  NavFilterConfig config;
  const GravityModel& gravity;
  const TerrainSource& map;
  Kinematics kin;
  double gates[4];
  ceres::HuberLoss huber;

  bool initialized = false;
  std::deque<std::unique_ptr<Keyframe>> window;
  // Per keyframe (same order): the motion factor to the next, the attached measurements.
  std::deque<std::unique_ptr<MotionFactor>> motion;
  std::deque<std::vector<Attached>> attached;
  std::deque<ceres::ResidualBlockId> motion_id;
  std::unique_ptr<PriorFactor> prior;
  ceres::ResidualBlockId prior_id = nullptr;
  Calibration cal;
  // Declared after the factors it points to, so destroyed before them.
  std::unique_ptr<ceres::Problem> problem;
  bool dirty = false;  // measurements since the last solve

  // The head: the state at head_t (EKF layout) and its covariance.
  double head_t = 0.0;
  nm::StateVector x = nm::StateVector::Zero();
  nm::StateMatrix P = nm::StateMatrix::Zero();

  Eigen::Matrix3d R_MB = Eigen::Matrix3d::Identity();
  Eigen::Vector3d f_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d density = Eigen::Vector3d::Zero();
  double imu_t = -1.0e300;
  double imu_dt = 0.0;
  double last_altimeter_t = -1.0e300;
  std::vector<NavUpdateRecord> updates;
  SmootherStats stats;

  Impl(const NavFilterConfig& c, const GravityModel& g, const TerrainSource& m)
      : config(c), gravity(g), map(m), kin(g, config), huber(c.smoother.huber_sigma) {
    gates[0] = 0.0;
    for (int k = 1; k <= 3; ++k) gates[k] = CalcChiSquareQuantile(k, config.gate_probability);
    auto prior_sigma = [this](int i, int n, double sigma) {
      P.block(i, i, n, n) = Eigen::MatrixXd::Identity(n, n) * (sigma * sigma);
    };
    prior_sigma(nm::kBa, 3, config.accel_bias_sigma_mps2);
    prior_sigma(nm::kDg, 3, config.gravity_error_sigma_mps2);
    prior_sigma(nm::kBalt, 1, config.altimeter_bias_sigma_m);
    prior_sigma(nm::kSalt, 1, config.altimeter_scale_sigma);
    prior_sigma(nm::kBvel, 3, config.velocimeter_bias_sigma_mps);
    prior_sigma(nm::kSvel, 3, config.velocimeter_scale_sigma);
  }

  bool ImuRunning(double t) const { return imu_dt > 0.0 && t - imu_t <= 2.5 * imu_dt; }
  Keyframe& newest() { return *window.back(); }

  static std::unique_ptr<ceres::Problem> NewProblem() {
    ceres::Problem::Options o;
    o.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.enable_fast_removal = true;
    return std::make_unique<ceres::Problem>(o);
  }

  // A window of one keyframe at t with the head's state and covariance as
  // its prior.
  void StartWindow(double t) {
    problem = NewProblem();
    motion.clear();
    motion_id.clear();
    attached.clear();
    window.clear();
    auto k = std::make_unique<Keyframe>();
    k->t = t;
    k->nominal = x.head<kK>();
    window.push_back(std::move(k));
    motion.emplace_back();
    motion_id.push_back(nullptr);
    attached.emplace_back();
    cal.nominal = x.tail<kC>();
    std::fill(std::begin(cal.delta), std::end(cal.delta), 0.0);
    problem->AddParameterBlock(newest().delta, kK);
    problem->AddParameterBlock(cal.delta, kC);
    const nm::StateMatrix W = Whitening<nm::kN>(P);
    Eigen::VectorXd y_lin(nm::kN);
    y_lin << newest().nominal, cal.nominal;
    prior = std::make_unique<PriorFactor>(newest(), cal, W, Eigen::VectorXd::Zero(nm::kN), y_lin);
    prior_id = problem->AddResidualBlock(prior.get(), nullptr, newest().delta, cal.delta);
    head_t = t;
    dirty = false;
    stats.window = 1;
  }

  // Head propagation over [head_t, t] with the span `s` (its t0 and dt are set here).
  void AdvanceHead(double t, Span s) {
    if (!(t > head_t)) return;
    s.t0 = head_t;
    s.dt = t - head_t;
    newest().spans.push_back(s);
    const std::vector<Chunk> chunks = Preintegrate({s}, s.t0, t, config.gravity_noise_mps2);
    MatK Phi, Q;
    const VecK xn = kin.Carry(x.head<kK>(), chunks, &Phi, &Q);
    x.head<kK>() = xn;
    nm::PropagateCovariance(Phi, Q, &P);
    head_t = t;
  }

  Span HeldSpan(double t) const {
    Span s;
    if (ImuRunning(t)) {
      s.imu = true;
      s.f_B = f_B;
      s.R_MB = R_MB;
      s.density = density;
    }
    return s;
  }

  // The head to t with the held force (zero force with `gap`, or when the
  // IMU has stopped); in a coast, a keyframe every coast_keyframe_period_s.
  void CoastTo(double t, bool gap = false) {
    if (!(t > head_t)) return;
    AdvanceHead(t, gap ? Span{} : HeldSpan(t));
    if (!ImuRunning(t) && t - newest().t >= config.smoother.coast_keyframe_period_s) {
      AddKeyframe();
    }
  }

  void ProcessImu(const ImuMeasurement& m) {
    R_MB = m.R_MB;
    if (!m.valid || !initialized) return;
    const double t = m.t.seconds();
    const double dt = m.dt_s;
    const Eigen::Vector3d fb = dt > 0.0 ? Eigen::Vector3d(m.dv_B_mps / dt) : m.f_B_mps2;
    if (t - dt > head_t) CoastTo(t - dt, true);
    density = m.accel_sigma_mps2 * std::sqrt(std::max(dt, 0.0));
    f_B = fb;
    imu_dt = dt;
    imu_t = t;
    Span s;
    s.imu = true;
    s.f_B = fb;
    s.R_MB = m.R_MB;
    s.density = density;
    AdvanceHead(t, s);
    if (head_t - newest().t >= (1.0 - 1e-6) / config.smoother.keyframe_rate_hz) AddKeyframe();
  }

  // A new keyframe at the head's time: motion factor, solve, marginalise.
  void AddKeyframe() {
    Keyframe& prev = newest();
    auto k = std::make_unique<Keyframe>();
    k->t = head_t;
    k->nominal = x.head<kK>();
    std::vector<Chunk> chunks = Preintegrate(prev.spans, prev.t, head_t, config.gravity_noise_mps2);
    window.push_back(std::move(k));
    attached.emplace_back();
    Keyframe& kn = newest();
    motion.back() = std::make_unique<MotionFactor>(kin, prev, kn, std::move(chunks));
    motion.emplace_back();
    motion_id.push_back(nullptr);
    problem->AddParameterBlock(kn.delta, kK);
    motion_id[motion_id.size() - 2] =
        problem->AddResidualBlock(motion[motion.size() - 2].get(), nullptr, prev.delta, kn.delta);
    ++stats.keyframes;
    if (dirty) Solve();
    while (static_cast<int>(window.size()) > config.smoother.window_keyframes) Marginalize();
    stats.window = static_cast<int>(window.size());
  }

  void FoldAll() {
    for (auto& k : window) k->Fold();
    cal.Fold();
  }

  // The covariance of keyframe `index` and the calibration (state layout):
  // the inverse of the window's information J' J at the estimate, in the
  // window's own order (deterministic, unlike an ordering by address), after
  // Jacobi scaling (its diagonal spans many decades). Every factor joins one
  // keyframe or two neighbours, and the calibration: the information is block
  // tridiagonal in the keyframes with the calibration's column beside, so the
  // other keyframes are eliminated block by block towards `index` (Schur
  // complements of 12 x 12 pivots; a dense Cholesky of the whole window took a
  // third of a solve's time) and the remaining 20 x 20 block is inverted.
  bool MarginalCovariance(size_t index, nm::StateMatrix* out) {
    ceres::Problem::EvaluateOptions eo;
    for (auto& k : window) eo.parameter_blocks.push_back(k->delta);
    eo.parameter_blocks.push_back(cal.delta);
    eo.apply_loss_function = true;
    eo.num_threads = 1;
    ceres::CRSMatrix crs;
    if (!problem->Evaluate(eo, nullptr, nullptr, nullptr, &crs)) return false;
    const int nk = static_cast<int>(window.size());
    if (crs.num_cols != nk * kK + kC || static_cast<int>(index) >= nk) return false;
    using MatK8 = Eigen::Matrix<double, kK, kC>;
    using MatC = Eigen::Matrix<double, kC, kC>;
    // D[i] = H(i, i), O[i] = H(i, i + 1), C[i] = H(i, cal), Hcc = H(cal, cal).
    std::vector<MatK> D(nk, MatK::Zero()), O(nk, MatK::Zero());
    std::vector<MatK8> C(nk, MatK8::Zero());
    MatC Hcc = MatC::Zero();
    const int ic = nk * kK;
    for (int row = 0; row < crs.num_rows; ++row) {
      for (int a = crs.rows[row]; a < crs.rows[row + 1]; ++a) {
        for (int b = crs.rows[row]; b < crs.rows[row + 1]; ++b) {
          const int ca = crs.cols[a], cb = crs.cols[b];
          if (ca > cb) continue;  // the upper triangle; the rest by symmetry
          const double v = crs.values[a] * crs.values[b];
          if (ca >= ic) {
            Hcc(ca - ic, cb - ic) += v;
          } else if (cb >= ic) {
            C[ca / kK](ca % kK, cb - ic) += v;
          } else if (ca / kK == cb / kK) {
            D[ca / kK](ca % kK, cb % kK) += v;
          } else if (cb / kK == ca / kK + 1) {
            O[ca / kK](ca % kK, cb % kK) += v;
          } else {
            return false;  // no factor joins keyframes further apart
          }
        }
      }
    }
    // Mirror the diagonal blocks' upper triangles (ca <= cb above).
    for (MatK& d : D) d = MatK(d.selfadjointView<Eigen::Upper>());
    Hcc = MatC(Hcc.selfadjointView<Eigen::Upper>());
    // Jacobi scaling: H <- S H S with S = diag(H)^-1/2.
    std::vector<VecK> sk(nk);
    for (int i = 0; i < nk; ++i) {
      sk[i] = D[i].diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    }
    const VecC sc = Hcc.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    for (int i = 0; i < nk; ++i) {
      D[i] = sk[i].asDiagonal() * D[i] * sk[i].asDiagonal();
      C[i] = sk[i].asDiagonal() * C[i] * sc.asDiagonal();
      if (i + 1 < nk) O[i] = sk[i].asDiagonal() * O[i] * sk[i + 1].asDiagonal();
    }
    Hcc = sc.asDiagonal() * Hcc * sc.asDiagonal();
    // Eliminates keyframe i onto its neighbour j (j = i + 1 forwards with
    // H(i, j) = O[i], j = i - 1 backwards with H(i, j) = O[j]') and the
    // calibration.
    auto eliminate = [&](int i, int j, const MatK& Hij) {
      const Eigen::LLT<MatK> llt(D[i]);
      if (llt.info() != Eigen::Success) return false;
      const MatK X = llt.solve(Hij);    // D_i^-1 H(i, j)
      const MatK8 Y = llt.solve(C[i]);  // D_i^-1 H(i, cal)
      D[j] -= Hij.transpose() * X;
      C[j] -= X.transpose() * C[i];
      Hcc -= C[i].transpose() * Y;
      return true;
    };
    const int m = static_cast<int>(index);
    for (int i = 0; i < m; ++i) {
      if (!eliminate(i, i + 1, O[i])) return false;
    }
    for (int i = nk - 1; i > m; --i) {
      if (!eliminate(i, i - 1, O[i - 1].transpose())) return false;
    }
    nm::StateMatrix M;
    M << D[m], C[m], C[m].transpose(), Hcc;
    M = 0.5 * (M + M.transpose());
    const Eigen::LLT<nm::StateMatrix> llt(M);
    if (llt.info() != Eigen::Success) return false;
    const nm::StateMatrix X = llt.solve(nm::StateMatrix::Identity());
    Eigen::Matrix<double, nm::kN, 1> s;
    s << sk[m], sc;
    const nm::StateMatrix S = s.asDiagonal() * X * s.asDiagonal();
    *out = 0.5 * (S + S.transpose());
    return out->allFinite();
  }

  void Solve() {
    const auto t0 = std::chrono::steady_clock::now();
    ceres::Solver::Options o;
    // The window is block-tridiagonal plus the calibration column: sparse
    // Cholesky, Eigen's (deterministic, unlike a threaded BLAS under CHOLMOD).
    o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    o.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
    o.max_num_iterations = config.smoother.max_iterations;
    o.num_threads = 1;
    o.logging_type = ceres::SILENT;
    o.minimizer_progress_to_stdout = false;
    // Relative: a change of a millionth of the window's chi-square is far
    // below its statistical meaning (and CostChangeTolerance, absolute).
    o.function_tolerance = 1e-6;
    o.gradient_tolerance = 1e-14;
    o.parameter_tolerance = 1e-12;
    // Nearly linear: start as Gauss-Newton, not with a small trust region.
    o.initial_trust_region_radius = 1e12;
    o.max_trust_region_radius = 1e16;
    CostChangeTolerance tolerance;
    o.callbacks.push_back(&tolerance);
    ceres::Solver::Summary summary;
    for (int pass = 0; pass < 2; ++pass) {
      ceres::Solve(o, problem.get(), &summary);
      stats.iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
      FoldAll();
      if (pass == 1 || !Relinearize()) break;
    }
    // The newest keyframe and the calibration, with their covariance.
    Keyframe& kn = newest();
    x.head<kK>() = kn.nominal;
    x.tail<kC>() = cal.nominal;
    nm::StateMatrix Pn;
    if (MarginalCovariance(window.size() - 1, &Pn)) P = Pn;
    dirty = false;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++stats.solves;
    stats.solve_seconds += s;
    stats.max_solve_seconds = std::max(stats.max_solve_seconds, s);
  }

  // Re-linearises the altimeter factors whose footprint the solve moved by
  // more than a quarter of their plane's baseline; true if any was.
  bool Relinearize() {
    bool any = false;
    for (size_t i = 0; i < window.size(); ++i) {
      for (Attached& a : attached[i]) {
        if (!a.altimeter) continue;
        const Keyframe& k = *window[i];
        const std::vector<Chunk> chunks =
            Preintegrate(k.spans, k.t, a.t, config.gravity_noise_mps2);
        VecK xt = kin.Carry(k.x(), chunks);
        const double moved = (xt.head<3>() - a.alt.p_lin).norm();
        if (moved <= 0.25 * std::max(a.alt.baseline_m, map.resolution_m())) continue;
        MatK Phi, Q;
        xt = kin.Carry(k.x(), chunks, &Phi, &Q);
        nm::StateVector xs;
        xs << xt, cal.x();
        const nm::Linearization<1> lin =
            nm::LinearizeAltimeter(config, map, xs, a.alt.P_pos, a.alt.dt_since_last_s, a.alt.m);
        if (!lin.why.empty()) continue;
        a.factor->Set(lin.y, lin.H, Phi, Q, lin.R, k.x(), cal.x());
        a.alt.p_lin = xt.head<3>();
        any = true;
      }
    }
    return any;
  }

  // The oldest keyframe and its factors into a prior on the next one and the calibration.
  void Marginalize() {
    Keyframe& k0 = *window[0];
    Keyframe& k1 = *window[1];
    // The factors on the oldest keyframe, in a fixed order (Ceres keeps
    // them in a set ordered by address).
    std::vector<ceres::ResidualBlockId> ids = {prior_id, motion_id[0]};
    for (const Attached& a : attached[0]) ids.push_back(a.id);
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = {k0.delta, k1.delta, cal.delta};
    eo.residual_blocks = ids;
    eo.apply_loss_function = true;
    eo.num_threads = 1;
    std::vector<double> r;
    ceres::CRSMatrix crs;
    problem->Evaluate(eo, nullptr, &r, nullptr, &crs);
    const int n = 2 * kK + kC;
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, n);
    for (int row = 0; row < crs.num_rows; ++row) {
      for (int j = crs.rows[row]; j < crs.rows[row + 1]; ++j) J(row, crs.cols[j]) = crs.values[j];
    }
    const Eigen::VectorXd res = Eigen::Map<const Eigen::VectorXd>(r.data(), r.size());
    const Eigen::MatrixXd H = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * res;
    const Eigen::MatrixXd H00 = H.topLeftCorner(kK, kK);
    const Eigen::MatrixXd H0b = H.topRightCorner(kK, kK + kC);
    const Eigen::MatrixXd Hbb = H.bottomRightCorner(kK + kC, kK + kC);
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(H00);
    const Eigen::MatrixXd Hm = Hbb - H0b.transpose() * ldlt.solve(H0b);
    const Eigen::VectorXd gm =
        g.tail(kK + kC) - H0b.transpose() * ldlt.solve(Eigen::VectorXd(g.head(kK)));
    // Residual A (y - y_lin) + b with A' A = Hm and A' b = gm: the Cholesky
    // factor of Hm after Jacobi scaling (its diagonal spans many decades:
    // metres against scale factors), Hm = S^-1 L L' S^-1.
    const Eigen::MatrixXd Hs0 = 0.5 * (Hm + Hm.transpose());
    const Eigen::VectorXd sdiag = Hs0.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    Eigen::MatrixXd Hs = sdiag.asDiagonal() * Hs0 * sdiag.asDiagonal();
    Eigen::LLT<Eigen::MatrixXd> llt(Hs);
    for (double jitter = 1e-12; llt.info() != Eigen::Success && jitter < 1.0; jitter *= 10.0) {
      Hs.diagonal().array() += jitter;
      llt.compute(Hs);
    }
    const Eigen::MatrixXd L = llt.matrixL();
    Eigen::MatrixXd A = L.transpose() * sdiag.cwiseInverse().asDiagonal();
    Eigen::VectorXd b = L.triangularView<Eigen::Lower>().solve(sdiag.asDiagonal() * gm);
    Eigen::VectorXd y_lin(kK + kC);
    y_lin << k1.x(), cal.x();
    // Drop the oldest keyframe (its residual blocks go with it) and its factors.
    for (ceres::ResidualBlockId id : ids) problem->RemoveResidualBlock(id);
    problem->RemoveParameterBlock(k0.delta);
    prior = std::make_unique<PriorFactor>(k1, cal, std::move(A), std::move(b), std::move(y_lin));
    prior_id = problem->AddResidualBlock(prior.get(), nullptr, k1.delta, cal.delta);
    window.pop_front();
    motion.pop_front();
    motion_id.pop_front();
    attached.pop_front();
    ++stats.marginalized;
  }

  // The state at t (< head_t) from the keyframe before it, and its covariance.
  bool PredictPast(double t, size_t* index, nm::StateVector* xs, nm::StateMatrix* Ps, MatK* Phi,
                   MatK* Q) {
    size_t i = window.size();
    while (i > 0 && window[i - 1]->t > t) --i;
    if (i == 0) return false;
    *index = i - 1;
    const Keyframe& k = *window[*index];
    const std::vector<Chunk> chunks = Preintegrate(k.spans, k.t, t, config.gravity_noise_mps2);
    const VecK xt = kin.Carry(k.x(), chunks, Phi, Q);
    *xs << xt, cal.x();
    nm::StateMatrix Pk;
    if (!MarginalCovariance(*index, &Pk)) return false;
    *Ps = Pk;
    nm::PropagateCovariance(*Phi, *Q, Ps);
    return true;
  }

  void Record(NavUpdateRecord r) { updates.push_back(std::move(r)); }

  void RecordInvalid(const char* type, const MeasurementHeader& h, const std::string& reason,
                     int dim = 0) {
    NavUpdateRecord r;
    r.t_s = h.t.seconds();
    r.type = type;
    r.sensor = h.sensor;
    r.dim = dim;
    r.reason = reason;
    Record(std::move(r));
  }

  // Gate, head update and factor for one linearised measurement. `lin` is at
  // the state xs with covariance Ps: the head's (t == head_t) or keyframe
  // `index`'s prediction to a past time.
  template <int M>
  void Fuse(const char* type, const MeasurementHeader& h, const nm::Linearization<M>& lin,
            const nm::StateVector& xs, const nm::StateMatrix& Ps, bool at_head, size_t index,
            const MatK& Phi_t, const MatK& Q_t, const AltimeterInputs* alt,
            const std::function<nm::Linearization<M>(const nm::StateVector&)>& relin) {
    NavUpdateRecord r;
    r.t_s = h.t.seconds();
    r.type = type;
    r.sensor = h.sensor;
    r.dim = M;
    r.innovation.head<M>() = lin.y;
    const Eigen::Matrix<double, M, M> S = lin.H * Ps * lin.H.transpose() + lin.R;
    const Eigen::Matrix<double, M, M> S_inv = S.inverse();
    r.nis = lin.y.dot(S_inv * lin.y);
    if (!std::isfinite(r.nis) || !(S.determinant() > 0.0) || r.nis < 0.0) {
      r.reason = "innovation covariance not positive";
    } else if (r.nis > gates[M]) {
      r.reason = fmt::format("gate: NIS {:.1f} > {:.1f}", r.nis, gates[M]);
    } else {
      r.accepted = true;
    }
    if (r.accepted) {
      if (at_head) {
        const Eigen::Matrix<double, nm::kN, M> K = P * lin.H.transpose() * S_inv;
        x += K * lin.y;
        const nm::StateMatrix IKH = nm::StateMatrix::Identity() - K * lin.H;
        const nm::StateMatrix Pn = IKH * P * IKH.transpose() + K * lin.R * K.transpose();
        P = 0.5 * (Pn + Pn.transpose());
      }
      // The factor, linearised from the keyframe's current estimate.
      const Keyframe& k = *window[index];
      Attached a;
      a.t = h.t.seconds();
      a.factor = std::make_unique<MeasurementFactor>(k, cal, M);
      nm::Linearization<M> at_k = lin;
      nm::StateVector xs_k = xs;
      MatK Phi = Phi_t, Q = Q_t;
      if (at_head) {
        // Linearise again at the keyframe's prediction (the head carries the
        // updates since the keyframe, which the factor must not count twice).
        const std::vector<Chunk> chunks =
            Preintegrate(k.spans, k.t, std::max(a.t, k.t), config.gravity_noise_mps2);
        xs_k << kin.Carry(k.x(), chunks, &Phi, &Q), cal.x();
        at_k = relin(xs_k);
        if (!at_k.why.empty()) at_k = lin;
      }
      a.factor->Set(at_k.y, at_k.H, Phi, Q, at_k.R, k.x(), cal.x());
      if (alt != nullptr) {
        a.altimeter = true;
        a.alt = *alt;
        a.alt.p_lin = xs_k.head<3>();
      }
      a.id = problem->AddResidualBlock(a.factor.get(), &huber, window[index]->delta, cal.delta);
      attached[index].push_back(std::move(a));
      dirty = true;
    }
    Record(std::move(r));
  }

  // The measurement's place: the head when it is at or after the head's
  // time (which it advances to), else the keyframe before it.
  struct Place {
    bool ok = false;
    bool at_head = true;
    size_t index = 0;
    nm::StateVector xs;
    nm::StateMatrix Ps;
    MatK Phi = MatK::Identity();
    MatK Q = MatK::Zero();
  };
  Place Locate(double t) {
    Place pl;
    if (t >= head_t - 1e-9) {
      CoastTo(t);
      pl.ok = true;
      pl.at_head = true;
      pl.index = window.size() - 1;
      pl.xs = x;
      pl.Ps = P;
      return pl;
    }
    pl.at_head = false;
    pl.ok = PredictPast(t, &pl.index, &pl.xs, &pl.Ps, &pl.Phi, &pl.Q);
    return pl;
  }

  void ProcessAltimeter(const AltimeterMeasurement& m) {
    if (!initialized) return;
    if (const std::string why = nm::DescribeUnusable(m); !why.empty()) {
      RecordInvalid("altimeter", m, why);
      return;
    }
    const double t = m.t.seconds();
    Place pl = Locate(t);
    if (!pl.ok) {
      RecordInvalid("altimeter", m, "older than the smoother's window", 1);
      return;
    }
    const double dt_alt = last_altimeter_t < t ? t - last_altimeter_t : 0.0;
    const Eigen::Matrix3d P_pos = pl.Ps.block<3, 3>(nm::kP, nm::kP);
    const nm::Linearization<1> lin = nm::LinearizeAltimeter(config, map, pl.xs, P_pos, dt_alt, m);
    if (!lin.why.empty()) {
      RecordInvalid("altimeter", m, lin.why, 1);
      return;
    }
    last_altimeter_t = t;
    AltimeterInputs in;
    in.m = m;
    in.P_pos = P_pos;
    in.dt_since_last_s = dt_alt;
    const Ellipsoid& E = Ellipsoid::Moon();
    const Geodetic g = E.CalcGeodetic(pl.xs.segment<3>(nm::kP));
    const Eigen::Matrix3d R_ME = E.CalcRotationEnu(g.lat_rad, g.lon_rad);
    const Eigen::Matrix3d P_enu = R_ME.transpose() * P_pos * R_ME;
    in.baseline_m = std::sqrt(std::max(std::min(P_enu(0, 0), P_enu(1, 1)), 0.0));
    Fuse<1>("altimeter", m, lin, pl.xs, pl.Ps, pl.at_head, pl.index, pl.Phi, pl.Q, &in,
            [&](const nm::StateVector& xs) {
              return nm::LinearizeAltimeter(config, map, xs, P_pos, dt_alt, m);
            });
  }

  void ProcessVelocimeter(const VelocimeterMeasurement& m) {
    if (!initialized) return;
    if (const std::string why = nm::DescribeUnusable(m); !why.empty()) {
      RecordInvalid("velocimeter", m, why);
      return;
    }
    Place pl = Locate(m.t.seconds());
    if (!pl.ok) {
      RecordInvalid("velocimeter", m, "older than the smoother's window", 3);
      return;
    }
    Fuse<3>("velocimeter", m, nm::LinearizeVelocimeter(pl.xs, m), pl.xs, pl.Ps, pl.at_head,
            pl.index, pl.Phi, pl.Q, nullptr,
            [&](const nm::StateVector& xs) { return nm::LinearizeVelocimeter(xs, m); });
  }

  void ProcessTrnFix(const TrnFixMeasurement& m) {
    if (!initialized) return;
    if (const std::string why = nm::DescribeUnusable(m); !why.empty()) {
      RecordInvalid("trn", m, why);
      return;
    }
    Place pl = Locate(m.t.seconds());
    if (!pl.ok) {
      RecordInvalid("trn", m, "older than the smoother's window", 3);
      return;
    }
    Fuse<3>("trn", m, nm::LinearizeTrnFix(pl.xs, R_MB, m), pl.xs, pl.Ps, pl.at_head, pl.index,
            pl.Phi, pl.Q, nullptr,
            [&](const nm::StateVector& xs) { return nm::LinearizeTrnFix(xs, R_MB, m); });
  }
};

Smoother::Smoother(const NavFilterConfig& config, const GravityModel& onboard_gravity,
                   const TerrainSource& onboard_map)
    : impl_(std::make_unique<Impl>(config, onboard_gravity, onboard_map)) {}

Smoother::~Smoother() = default;

void Smoother::Initialize(double t_s, const Eigen::Vector3d& p_MB_M, const Eigen::Vector3d& v_MB_M,
                          const Eigen::Matrix<double, 6, 6>& covariance) {
  Impl& s = *impl_;
  if (s.initialized && t_s > s.head_t) s.CoastTo(t_s);
  s.x.segment<3>(nm::kP) = p_MB_M;
  s.x.segment<3>(nm::kV) = v_MB_M;
  s.P.topRows<6>().setZero();
  s.P.leftCols<6>().setZero();
  s.P.topLeftCorner<6, 6>() = 0.5 * (covariance + covariance.transpose());
  s.initialized = true;
  s.StartWindow(t_s);
}

void Smoother::Process(const Measurement& measurement) {
  Impl& s = *impl_;
  std::visit(
      [&s](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, ImuMeasurement>) {
          s.ProcessImu(m);
        } else if constexpr (std::is_same_v<T, AltimeterMeasurement>) {
          s.ProcessAltimeter(m);
        } else if constexpr (std::is_same_v<T, VelocimeterMeasurement>) {
          s.ProcessVelocimeter(m);
        } else if constexpr (std::is_same_v<T, TrnFixMeasurement>) {
          s.ProcessTrnFix(m);
        }
      },
      measurement);
}

NavEstimate Smoother::CalcEstimate(double t_s) {
  Impl& s = *impl_;
  NavEstimate e;
  e.t_s = t_s;
  if (!s.initialized) return e;
  nm::StateVector x = s.x;
  nm::StateMatrix P = s.P;
  if (t_s > s.head_t) {
    if (s.ImuRunning(t_s)) {
      // Predict a copy: the next IMU sample propagates the head over its interval.
      Span held = s.HeldSpan(t_s);
      held.t0 = s.head_t;
      held.dt = t_s - s.head_t;
      MatK Phi, Q;
      x.head<kK>() = s.kin.Carry(
          x.head<kK>(), Preintegrate({held}, held.t0, t_s, s.config.gravity_noise_mps2), &Phi, &Q);
      nm::PropagateCovariance(Phi, Q, &P);
    } else {
      s.CoastTo(t_s);
      x = s.x;
      P = s.P;
    }
  }
  e.p_MB_M = x.segment<3>(nm::kP);
  e.v_MB_M = x.segment<3>(nm::kV);
  e.covariance = P.topLeftCorner<6, 6>();
  e.valid = true;
  return e;
}

const std::vector<NavUpdateRecord>& Smoother::updates() const { return impl_->updates; }
Eigen::VectorXd Smoother::state() const { return impl_->x; }
Eigen::MatrixXd Smoother::state_covariance() const { return impl_->P; }
const SmootherStats& Smoother::stats() const { return impl_->stats; }

}  // namespace trnsim
