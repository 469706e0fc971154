#include "nav/ekf.h"

#include <fmt/format.h>

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <variant>

#include "core/frames.h"
#include "env/moon.h"
#include "nav/nav_models.h"

namespace trnsim {
namespace {

constexpr double kMaxStep_s = 1.0;
using navmodel::kBa;
using navmodel::kBalt;
using navmodel::kBvel;
using navmodel::kDg;
using navmodel::kP;
using navmodel::kSalt;
using navmodel::kSvel;
using navmodel::kV;

}  // namespace

Ekf::Ekf(const NavFilterConfig& config, const GravityModel& onboard_gravity,
         const TerrainSource& onboard_map)
    : config_(config), gravity_(onboard_gravity), map_(onboard_map) {
  gates_[0] = 0.0;
  for (int k = 1; k <= 3; ++k) gates_[k] = CalcChiSquareQuantile(k, config_.gate_probability);
  auto prior = [this](int i, int n, double sigma) {
    P_.block(i, i, n, n) = Eigen::MatrixXd::Identity(n, n) * (sigma * sigma);
  };
  prior(kBa, 3, config_.accel_bias_sigma_mps2);
  prior(kDg, 3, config_.gravity_error_sigma_mps2);
  prior(kBalt, 1, config_.altimeter_bias_sigma_m);
  prior(kSalt, 1, config_.altimeter_scale_sigma);
  prior(kBvel, 3, config_.velocimeter_bias_sigma_mps);
  prior(kSvel, 3, config_.velocimeter_scale_sigma);
}

void Ekf::Initialize(double t_s, const Eigen::Vector3d& p_MB_M, const Eigen::Vector3d& v_MB_M,
                     const Eigen::Matrix<double, 6, 6>& covariance) {
  if (initialized_ && t_s > t_) PropagateTo(t_s);
  t_ = t_s;
  x_.segment<3>(kP) = p_MB_M;
  x_.segment<3>(kV) = v_MB_M;
  P_.topRows<6>().setZero();
  P_.leftCols<6>().setZero();
  P_.topLeftCorner<6, 6>() = 0.5 * (covariance + covariance.transpose());
  initialized_ = true;
}

Ekf::Held Ekf::HeldForce(double t_s) const {
  Held h;
  if (imu_dt_ > 0.0 && t_s - imu_t_ <= 2.5 * imu_dt_) {
    h.f_B = f_B_;
    h.imu = true;
  }
  return h;
}

void Ekf::Propagate(double t_to_s, const Held& held, StateVector* x, StateMatrix* P) const {
  static const Eigen::Vector3d w = MoonAngularVelocity();
  static const Eigen::Matrix3d W = Skew(w);
  double t = t_;
  const Eigen::Vector3d ba = x->segment<3>(kBa);
  const Eigen::Vector3d f_M =
      held.imu ? Eigen::Vector3d(R_MB_ * (held.f_B - ba)) : Eigen::Vector3d::Zero();
  Eigen::Vector3d dg = x->segment<3>(kDg);
  auto accel = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& v) -> Eigen::Vector3d {
    return gravity_.CalcAcceleration(p) + dg - 2.0 * w.cross(v) - w.cross(w.cross(p)) + f_M;
  };
  // Continuous process-noise densities [(m/s^2)^2 s] on the velocity, in M.
  Eigen::Matrix3d q_v =
      Eigen::Matrix3d::Identity() * (config_.gravity_noise_mps2 * config_.gravity_noise_mps2 * 1.0);
  if (held.imu) {
    q_v += R_MB_ * accel_density_.cwiseAbs2().asDiagonal() * R_MB_.transpose();
  }
  const double q_ba = config_.accel_bias_walk_mps2_rts * config_.accel_bias_walk_mps2_rts;
  const double q_bv = config_.velocimeter_bias_walk_mps_rts * config_.velocimeter_bias_walk_mps_rts;
  while (t < t_to_s) {
    const double h = std::min(kMaxStep_s, t_to_s - t);
    Eigen::Vector3d p = x->segment<3>(kP);
    Eigen::Vector3d v = x->segment<3>(kV);
    // Transition matrix at the start of the step: the motion's states
    // (p, v, b_a, dg); the calibration's transition is the identity.
    const double r = p.norm();
    const Eigen::Vector3d u = p / r;
    const Eigen::Matrix3d G =
        gravity_.gm() / (r * r * r) * (3.0 * u * u.transpose() - Eigen::Matrix3d::Identity());
    navmodel::KinMatrix F = navmodel::KinMatrix::Zero();
    F.block<3, 3>(kP, kV).setIdentity();
    F.block<3, 3>(kV, kP) = G - W * W;
    F.block<3, 3>(kV, kV) = -2.0 * W;
    if (held.imu) F.block<3, 3>(kV, kBa) = -R_MB_;
    F.block<3, 3>(kV, kDg).setIdentity();
    // The gravity error over the step, held constant within it (its decay
    // over a step is exp(-|v| h / L), 0.4 % at orbital speed and 1 s).
    const navmodel::GravityErrorStep ge = navmodel::CalcGravityErrorStep(config_, v.norm(), h);
    const navmodel::KinMatrix Fh = F * h;
    navmodel::KinMatrix Phi = navmodel::KinMatrix::Identity() + Fh + 0.5 * Fh * Fh;
    Phi.block<3, 3>(kDg, kDg) = Eigen::Matrix3d::Identity() * ge.phi;
    // RK4 on (p, v).
    const Eigen::Vector3d k1p = v, k1v = accel(p, v);
    const Eigen::Vector3d k2p = v + 0.5 * h * k1v, k2v = accel(p + 0.5 * h * k1p, k2p);
    const Eigen::Vector3d k3p = v + 0.5 * h * k2v, k3v = accel(p + 0.5 * h * k2p, k3p);
    const Eigen::Vector3d k4p = v + h * k3v, k4v = accel(p + h * k3p, k4p);
    p += h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
    v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    x->segment<3>(kP) = p;
    x->segment<3>(kV) = v;
    dg *= ge.phi;
    x->segment<3>(kDg) = dg;
    // Covariance.
    navmodel::KinMatrix Q = navmodel::KinMatrix::Zero();
    Q.block<3, 3>(kP, kP) = q_v * (h * h * h / 3.0);
    Q.block<3, 3>(kP, kV) = q_v * (h * h / 2.0);
    Q.block<3, 3>(kV, kP) = q_v * (h * h / 2.0);
    Q.block<3, 3>(kV, kV) = q_v * h;
    Q.block<3, 3>(kBa, kBa) = Eigen::Matrix3d::Identity() * (q_ba * h);
    Q.block<3, 3>(kDg, kDg) = Eigen::Matrix3d::Identity() * ge.q;
    navmodel::PropagateCovariance(Phi, Q, P);
    P->block<3, 3>(kBvel, kBvel).diagonal().array() += q_bv * h;
    t += h;
  }
}

void Ekf::PropagateTo(double t_s) {
  if (!(t_s > t_)) return;
  Propagate(t_s, HeldForce(t_s), &x_, &P_);
  t_ = t_s;
}

void Ekf::Process(const Measurement& measurement) {
  std::visit(
      [this](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, ImuMeasurement>) {
          ProcessImu(m);
        } else if constexpr (std::is_same_v<T, AltimeterMeasurement>) {
          ProcessAltimeter(m);
        } else if constexpr (std::is_same_v<T, VelocimeterMeasurement>) {
          ProcessVelocimeter(m);
        } else if constexpr (std::is_same_v<T, TrnFixMeasurement>) {
          ProcessTrnFix(m);
        }
      },
      measurement);
}

void Ekf::ProcessImu(const ImuMeasurement& m) {
  R_MB_ = m.R_MB;
  have_attitude_ = true;
  if (!m.valid || !initialized_) return;
  const double t = m.t.seconds();
  const double dt = m.dt_s;
  const Eigen::Vector3d f_B = dt > 0.0 ? Eigen::Vector3d(m.dv_B_mps / dt) : m.f_B_mps2;
  // The part of the interval before the filter's time was already
  // propagated (with the held force); a gap before the interval coasts.
  if (t - dt > t_) {
    Propagate(t - dt, Held{}, &x_, &P_);
    t_ = t - dt;
  }
  accel_density_ = m.accel_sigma_mps2 * std::sqrt(std::max(dt, 0.0));
  f_B_ = f_B;
  imu_dt_ = dt;
  imu_t_ = t;
  Held held;
  held.f_B = f_B;
  held.imu = true;
  if (t > t_) {
    Propagate(t, held, &x_, &P_);
    t_ = t;
  }
}

NavEstimate Ekf::CalcEstimate(double t_s) {
  NavEstimate e;
  e.t_s = t_s;
  if (!initialized_) return e;
  StateVector x = x_;
  StateMatrix P = P_;
  if (t_s > t_) {
    const Held held = HeldForce(t_s);
    if (held.imu) {
      Propagate(t_s, held, &x, &P);
    } else {
      PropagateTo(t_s);
      x = x_;
      P = P_;
    }
  }
  e.p_MB_M = x.segment<3>(kP);
  e.v_MB_M = x.segment<3>(kV);
  e.covariance = P.topLeftCorner<6, 6>();
  e.valid = true;
  return e;
}

void Ekf::RecordInvalid(const char* type, const MeasurementHeader& h, const std::string& reason) {
  NavUpdateRecord r;
  r.t_s = h.t.seconds();
  r.type = type;
  r.sensor = h.sensor;
  r.reason = reason;
  updates_.push_back(std::move(r));
}

template <int M>
void Ekf::Update(const char* type, const MeasurementHeader& h, const Eigen::Matrix<double, M, 1>& y,
                 const Eigen::Matrix<double, M, kN>& H, const Eigen::Matrix<double, M, M>& R) {
  NavUpdateRecord r;
  r.t_s = h.t.seconds();
  r.type = type;
  r.sensor = h.sensor;
  r.dim = M;
  r.innovation.head<M>() = y;
  const Eigen::Matrix<double, M, M> S = H * P_ * H.transpose() + R;
  // M <= 3: the closed-form inverse.
  const Eigen::Matrix<double, M, M> S_inv = S.inverse();
  r.nis = y.dot(S_inv * y);
  if (!std::isfinite(r.nis) || !(S.determinant() > 0.0) || r.nis < 0.0) {
    r.reason = "innovation covariance not positive";
  } else if (r.nis > gates_[M]) {
    r.reason = fmt::format("gate: NIS {:.1f} > {:.1f}", r.nis, gates_[M]);
  } else {
    const Eigen::Matrix<double, kN, M> K = P_ * H.transpose() * S_inv;
    x_ += K * y;
    const StateMatrix IKH = StateMatrix::Identity() - K * H;
    const StateMatrix Pn = IKH * P_ * IKH.transpose() + K * R * K.transpose();
    P_ = 0.5 * (Pn + Pn.transpose());
    r.accepted = true;
  }
  updates_.push_back(std::move(r));
}

std::string Ekf::CalcRangeToMap(const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                                double baseline_e_m, double baseline_n_m, double* range_m,
                                Eigen::Vector3d* normal_M, double* roughness_m) const {
  return navmodel::CalcRangeToMap(map_, p, d, baseline_e_m, baseline_n_m, range_m, normal_M,
                                  roughness_m);
}

void Ekf::ProcessAltimeter(const AltimeterMeasurement& m) {
  if (!initialized_) return;
  if (const std::string why = navmodel::DescribeUnusable(m); !why.empty()) {
    RecordInvalid("altimeter", m, why);
    return;
  }
  PropagateTo(m.t.seconds());
  const double dt_alt = last_altimeter_t_ < t_ ? t_ - last_altimeter_t_ : 0.0;
  const navmodel::Linearization<1> lin =
      navmodel::LinearizeAltimeter(config_, map_, x_, P_.block<3, 3>(kP, kP), dt_alt, m);
  if (!lin.why.empty()) {
    NavUpdateRecord rec;
    rec.t_s = m.t.seconds();
    rec.type = "altimeter";
    rec.sensor = m.sensor;
    rec.dim = 1;
    rec.reason = lin.why;
    updates_.push_back(std::move(rec));
    return;
  }
  last_altimeter_t_ = t_;
  Update<1>("altimeter", m, lin.y, lin.H, lin.R);
}

void Ekf::ProcessVelocimeter(const VelocimeterMeasurement& m) {
  if (!initialized_) return;
  if (const std::string why = navmodel::DescribeUnusable(m); !why.empty()) {
    RecordInvalid("velocimeter", m, why);
    return;
  }
  PropagateTo(m.t.seconds());
  const navmodel::Linearization<3> lin = navmodel::LinearizeVelocimeter(x_, m);
  Update<3>("velocimeter", m, lin.y, lin.H, lin.R);
}

void Ekf::ProcessTrnFix(const TrnFixMeasurement& m) {
  if (!initialized_) return;
  if (const std::string why = navmodel::DescribeUnusable(m); !why.empty()) {
    RecordInvalid("trn", m, why);
    return;
  }
  PropagateTo(m.t.seconds());
  const navmodel::Linearization<3> lin = navmodel::LinearizeTrnFix(x_, R_MB_, m);
  Update<3>("trn", m, lin.y, lin.H, lin.R);
}

}  // namespace trnsim
