#include "nav/reacquire.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <utility>
#include <variant>

#include "core/errors.h"

namespace trnsim {

TrnResetFilter::TrnResetFilter(std::unique_ptr<NavFilter> inner, int reset_after,
                               double gate_probability)
    : inner_(std::move(inner)),
      reset_after_(reset_after),
      gate_(CalcChiSquareQuantile(3, gate_probability)) {
  TRNSIM_DEMAND(inner_ != nullptr && reset_after_ >= 1);
}

void TrnResetFilter::CopyNewRecords() {
  const std::vector<NavUpdateRecord>& in = inner_->updates();
  for (; copied_ < in.size(); ++copied_) updates_.push_back(in[copied_]);
}

void TrnResetFilter::Initialize(double t_s, const Eigen::Vector3d& p_MB_M,
                                const Eigen::Vector3d& v_MB_M,
                                const Eigen::Matrix<double, 6, 6>& covariance) {
  inner_->Initialize(t_s, p_MB_M, v_MB_M, covariance);
  latest_t_s_ = std::max(latest_t_s_, t_s);
  refused_.clear();
  anchored_ = false;
  CopyNewRecords();
}

void TrnResetFilter::Process(const Measurement& measurement) {
  const double t = std::visit([](const auto& m) { return m.t.seconds(); }, measurement);
  latest_t_s_ = std::max(latest_t_s_, t);
  const size_t before = inner_->updates().size();
  inner_->Process(measurement);
  const auto* fix = std::get_if<TrnFixMeasurement>(&measurement);
  const std::vector<NavUpdateRecord>& in = inner_->updates();
  if (fix == nullptr || in.size() == before) {
    CopyNewRecords();
    return;
  }
  const NavUpdateRecord& r = in.back();
  CopyNewRecords();
  if (r.type != "trn") return;
  if (r.accepted) anchored_ = true;
  if (anchored_ || r.reason.rfind("gate:", 0) != 0 || r.dim != 3) {
    refused_.clear();
    return;
  }
  refused_.push_back({r.t_s, r.innovation, 0.5 * (fix->cov_p_M + fix->cov_p_M.transpose())});
  // Drop the refusals before the latest one that disagrees with its successor.
  for (size_t i = refused_.size() - 1; i > 0; --i) {
    const Refused &a = refused_[i - 1], &b = refused_[i];
    const Eigen::LLT<Eigen::Matrix3d> llt(a.R + b.R);
    const Eigen::Vector3d d = b.y - a.y;
    const bool agree = llt.info() == Eigen::Success && d.dot(llt.solve(d)) <= gate_;
    if (!agree) {
      refused_.erase(refused_.begin(), refused_.begin() + static_cast<std::ptrdiff_t>(i));
      break;
    }
  }
  if (static_cast<int>(refused_.size()) < reset_after_) return;
  const Refused last = refused_.back();
  const NavEstimate e = inner_->CalcEstimate(latest_t_s_);
  if (!e.valid) return;
  Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Zero();
  P.topLeftCorner<3, 3>() = last.R;
  P.bottomRightCorner<3, 3>() = e.covariance.bottomRightCorner<3, 3>();
  inner_->Initialize(latest_t_s_, e.p_MB_M + last.y, e.v_MB_M, P);
  CopyNewRecords();
  NavUpdateRecord rec;
  rec.t_s = latest_t_s_;
  rec.type = "reset";
  rec.sensor = r.sensor;
  rec.dim = 0;
  rec.innovation = last.y;
  rec.accepted = true;
  rec.reason = fmt::format(
      "position reset to the TRN fixes: {} consecutive refused by the gate, "
      "agreeing with one another; moved {:.1f} m",
      refused_.size(), last.y.norm());
  updates_.push_back(rec);
  spdlog::info("nav: t = {:.1f} s, {}", latest_t_s_, rec.reason);
  ++resets_;
  refused_.clear();
}

}  // namespace trnsim
