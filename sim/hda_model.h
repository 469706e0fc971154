#pragma once
// Hazard detection and avoidance in the loop: a flight-software consumer of
// the hazard LIDAR's frames (DESIGN.md, "Flight software and truth").
//
// Scenario block (top level):
//   hda:
//     sensor: hazard_lidar   # the flash-LIDAR model whose frames it reads
//     frames: 9              # frames per map (the gimbal scan)
//     max_divert_m: 150      # sites beyond this from the target are not considered
//     output_dir: hda        # relative to the run folder
//     ...                    # any HdaConfig key (hda/hda.h): grid_resolution_m, ...
// The vehicle's `hda` block gives the footprint and the limits.
//
// Each frame (FrameMeasurement of `sensor`) is read from its folder
// (cloud_S.pcd, points in the sensor frame S) and placed in M with the
// navigation estimate, not truth (motion compensation on the estimate: its
// error shows in the map): p_MS_M = p_MB_M(estimate, propagated with its
// velocity to the frame time) + p_BS_M (lever arm), p_MQ_M = p_MS_M + R_MS
// p_SQ_S, R_MS the sensor attitude the frame reports (attitude and gimbal
// knowledge). When `frames` frames are in, CalcHazardMap (hda/hda.h) builds
// the map around the current target in the guidance's landing frame; an `ok`
// result asks the flight software to divert to the site at its next step
// (the retargeting checks reachability); `failed` keeps the target. One map
// per run.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "hda/hda.h"
#include "sim/flight_software.h"

namespace trnsim {

struct HdaLoopConfig {
  std::string sensor = "hazard_lidar";
  int frames = 9;
  std::string output_dir = "hda";
  HdaConfig map;
};

/// Reads the scenario's `hda` block; `vehicle` gives the tolerances.
HdaLoopConfig LoadHdaLoopConfig(const ConfigNode& node, const HdaVehicleConfig& vehicle);

class HdaFlightModel {
 public:
  /// run_dir: where the frames' folders are (FrameMeasurement::product is relative to it).
  HdaFlightModel(HdaLoopConfig config, std::filesystem::path run_dir);

  /// Subscribes to `fsw`'s bus (fsw must outlive the flight).
  void Attach(FlightSoftware& fsw);

  const HdaLoopConfig& config() const { return config_; }
  /// The map, once built (ok or failed).
  const std::optional<HdaResult>& result() const { return result_; }
  /// Why no map was built or why it failed outright (no return in the region).
  const std::string& error() const { return error_; }
  int frames_received() const { return frames_received_; }
  double map_time_s() const { return map_time_s_; }

 private:
  void OnFrame(const FrameMeasurement& m);

  HdaLoopConfig config_;
  std::filesystem::path run_dir_;
  FlightSoftware* fsw_ = nullptr;
  std::vector<HdaFrame> frames_;
  std::optional<HdaResult> result_;
  std::string error_;
  int frames_received_ = 0;
  double map_time_s_ = 0.0;
};

}  // namespace trnsim
