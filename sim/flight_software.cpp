#include "sim/flight_software.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <limits>

namespace trnsim {

FlightSoftware::FlightSoftware(NavSource& nav, DescentGuidance& guidance,
                               const TerrainSource& onboard_map)
    : nav_(nav),
      guidance_(guidance),
      onboard_map_(onboard_map),
      engine_cutoff_time_s_(std::numeric_limits<double>::quiet_NaN()) {
  bus_.Subscribe([this](const Measurement& m) { nav_.Process(m); });
}

void FlightSoftware::RequestDivertAt(double at_height_m, const Eigen::Vector2d& site_en_L) {
  pending_divert_ = PendingDivert{at_height_m, site_en_L};
}

RetargetResult FlightSoftware::Divert(const Eigen::Vector2d& site_en_L, double t_s) {
  const LandingFrame& L = guidance_.landing_frame();
  const Eigen::Vector3d p_M = L.ToM(Eigen::Vector3d(site_en_L.x(), site_en_L.y(), 0.0));
  const Geodetic g = L.ellipsoid().CalcGeodetic(p_M);
  const double h = onboard_map_.CalcHeight(g.lat_rad, g.lon_rad);
  RetargetResult r = guidance_.Retarget(site_en_L, h, estimate_);
  spdlog::info("divert at t = {:.2f} s: {}", t_s, r.BriefReport());
  diverts_.push_back(r);
  return r;
}

void FlightSoftware::StartPhase(FlightPhase phase, double t_s) {
  phase_ = phase;
  phase_end_reached_ = false;
  estimate_ = nav_.CalcEstimate(t_s);
  if (mass_source_ && !(estimate_.mass_kg > 0.0)) estimate_.mass_kg = mass_source_();
  guidance_.StartPhase(phase, estimate_);
}

GuidanceCommand FlightSoftware::Step(double t_s) {
  bus_.DeliverUpTo(static_cast<int64_t>(std::floor(t_s * 1e6)));
  estimate_ = nav_.CalcEstimate(t_s);
  if (mass_source_ && !(estimate_.mass_kg > 0.0)) estimate_.mass_kg = mass_source_();
  if (listener_) listener_(estimate_);
  const double h_site = guidance_.CalcHeightAboveSite(estimate_.p_MB_M);
  if (pending_divert_ && (phase_ == FlightPhase::kBraking || phase_ == FlightPhase::kApproach) &&
      h_site <= pending_divert_->at_height_m) {
    const Eigen::Vector2d site = pending_divert_->site_en_L;
    pending_divert_.reset();
    Divert(site, t_s);
  }
  const double end = CalcPhaseEndFunction(estimate_);
  if (phase_ == FlightPhase::kVerticalDescent) {
    if (guidance_.config().vertical_descent.touchdown_detection == TouchdownDetection::kEstimate &&
        !engine_cut_ && end <= 0.0) {
      engine_cut_ = true;
      engine_cutoff_time_s_ = t_s;
      spdlog::info(
          "touchdown detected at t = {:.2f} s (estimated height above the site "
          "{:.3f} m): engine cut-off",
          t_s, h_site);
    }
  } else {
    phase_end_reached_ = end <= 0.0;
  }
  if (engine_cut_) {
    GuidanceCommand off;
    off.throttle = 0.0;
    off.tgo_s = std::numeric_limits<double>::quiet_NaN();
    return off;
  }
  return guidance_.CalcCommand(estimate_);
}

}  // namespace trnsim
