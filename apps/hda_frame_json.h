#pragma once
// The frame.json sidecar of a `trnsim lidar` frame folder as `trnsim hda`
// reads it, parsed from text so that the parser can be tested and fuzzed
// without files: X_MS ({R: 3 x 3 rows, p_m: 3}, a rigid pose) and an optional
// site {lat_deg, lon_deg}. A malformed sidecar is a DataError naming the path.

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string_view>

#include "core/frames.h"

namespace trnsim::apps {

struct HdaFrameJson {
  Pose X_MS = Pose::Identity();
  std::optional<Eigen::Vector2d> site_deg;  ///< (lat, lon), latitude within +-90
};

HdaFrameJson ParseHdaFrameJson(std::string_view text, const std::filesystem::path& path);

}  // namespace trnsim::apps
