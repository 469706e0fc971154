#pragma once
// Argument parsing shared by the trnsim commands that take a site and a pose
// (`trnsim lidar`, `trnsim render`).

#include <string>
#include <vector>

#include "core/frames.h"
#include "env/moon.h"
#include "env/terrain.h"

namespace trnsim::apps {

/// Numbers separated by spaces or commas; `count` > 0 demands exactly that
/// many. Throws UsageError naming `what` and the text.
std::vector<double> ParseNumbers(const std::string& text, const char* what, size_t count);

/// The landing frame at `site` ("LAT,LON" in degrees) or, when empty, at the
/// centre of the DEM's coverage. Throws DataError naming `dem_path` when the
/// site lies outside the DEM.
LandingFrame ResolveSite(const TerrainSource& dem, const std::string& dem_path,
                         const std::string& site);

/// X_LS from "x y z roll pitch yaw" (metres in L, ENU; degrees), in the
/// convention of MakeViewPoseInL (render/scene_renderer.h).
Pose ParseViewPose(const std::string& pose);

/// A shipped data file named as from the repository root ("data/..."): the
/// path itself when it exists, else the same file of the source tree the
/// program was built from, so that the defaults work from any folder.
std::string ResolveShippedData(const std::string& path);

}  // namespace trnsim::apps
