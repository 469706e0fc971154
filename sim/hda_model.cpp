#include "sim/hda_model.h"

#include <spdlog/spdlog.h>

#include <limits>
#include <variant>

#include "core/errors.h"
#include "sensors/lidar_io.h"

namespace trnsim {

HdaLoopConfig LoadHdaLoopConfig(const ConfigNode& node, const HdaVehicleConfig& vehicle) {
  HdaLoopConfig c;
  node.Read("sensor", &c.sensor);
  node.Read("frames", &c.frames);
  node.CheckRange("frames", c.frames, 1, 1000);
  node.Read("output_dir", &c.output_dir);
  const bool divert_given = node.Has("max_divert_m");
  c.map = LoadHdaConfig(node, vehicle);  // the rest of the keys; Finish()es
  if (!divert_given) c.map.max_divert_m = 150.0;
  return c;
}

HdaFlightModel::HdaFlightModel(HdaLoopConfig config, std::filesystem::path run_dir)
    : config_(std::move(config)), run_dir_(std::move(run_dir)) {}

void HdaFlightModel::Attach(FlightSoftware& fsw) {
  fsw_ = &fsw;
  fsw.bus().Subscribe([this](const Measurement& m) {
    if (const auto* f = std::get_if<FrameMeasurement>(&m)) {
      if (f->sensor == config_.sensor) OnFrame(*f);
    }
  });
}

void HdaFlightModel::OnFrame(const FrameMeasurement& m) {
  if (result_ || !error_.empty() || !m.valid || m.product.empty()) return;
  ++frames_received_;
  const NavEstimate& est = fsw_->estimate();
  const double t_s = m.t.seconds();
  const Eigen::Vector3d p_MS_M = est.p_MB_M + est.v_MB_M * (t_s - est.t_s) + m.p_BS_M;
  HdaFrame frame;
  try {
    const PointCloudFile pc = ReadPcd(run_dir_ / m.product / "cloud_S.pcd");
    frame.points_M.reserve(pc.points.size());
    for (const auto& p : pc.points) {
      frame.points_M.push_back(p_MS_M + m.R_MS * Eigen::Vector3d(p[0], p[1], p[2]));
    }
  } catch (const DataError& e) {
    error_ = e.what();
    spdlog::warn("hda: {}", error_);
    return;
  }
  frame.X_MS = MakePose(m.R_MS, p_MS_M);
  frames_.push_back(std::move(frame));
  if (static_cast<int>(frames_.size()) < config_.frames) return;
  const LandingFrame& L = fsw_->guidance().landing_frame();
  map_time_s_ = t_s;
  try {
    result_ = CalcHazardMap(frames_, L, config_.map, Eigen::Vector2d::Zero());
  } catch (const DataError& e) {
    error_ = e.what();
    spdlog::warn("hda: no map: {}", error_);
    return;
  }
  spdlog::info("hda at t = {:.2f} s: {}", t_s, result_->BriefReport());
  frames_.clear();
  frames_.shrink_to_fit();
  if (result_->ok()) {
    fsw_->RequestDivertAt(std::numeric_limits<double>::infinity(), result_->site_en_m);
  }
}

}  // namespace trnsim
