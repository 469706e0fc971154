#include "apps/hda_frame_json.h"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "core/errors.h"

namespace trnsim::apps {

namespace {

Pose PoseOfJson(const nlohmann::json& j) {
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = j.at("R").at(r).at(c).get<double>();
  Pose X = Pose::Identity();
  X.linear() = R;
  X.translation() =
      Eigen::Vector3d(j.at("p_m").at(0).get<double>(), j.at("p_m").at(1).get<double>(),
                      j.at("p_m").at(2).get<double>());
  return X;
}

}  // namespace

HdaFrameJson ParseHdaFrameJson(std::string_view text, const std::filesystem::path& path) {
  HdaFrameJson f;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    f.X_MS = PoseOfJson(j.at("X_MS"));
    if (j.contains("site")) {
      f.site_deg = Eigen::Vector2d(j["site"].at("lat_deg").get<double>(),
                                   j["site"].at("lon_deg").get<double>());
    }
  } catch (const nlohmann::json::exception& e) {
    // nlohmann's text without its "[json.exception.type.id] " prefix.
    std::string what = e.what();
    if (what.rfind("[json.exception.", 0) == 0 && what.find("] ") != std::string::npos) {
      what = what.substr(what.find("] ") + 2);
    }
    throw DataError(path, fmt::format("malformed frame sidecar: {}", what));
  }
  if (const std::string why = DescribePoseProblem(f.X_MS); !why.empty()) {
    throw DataError(path, "malformed frame sidecar: X_MS " + why);
  }
  if (f.site_deg && (!(std::abs((*f.site_deg)(0)) <= 90.0) || !std::isfinite((*f.site_deg)(1)))) {
    throw DataError(path, fmt::format("malformed frame sidecar: site ({}, {}) deg is not a "
                                      "latitude within +-90 and a finite longitude",
                                      (*f.site_deg)(0), (*f.site_deg)(1)));
  }
  return f;
}

}  // namespace trnsim::apps
