#pragma once
// Argument parsing shared by the trnsim commands that take a site and a pose
// (`trnsim lidar`, `trnsim render`).

#include <memory>
#include <string>
#include <vector>

#include "core/frames.h"
#include "env/moon.h"
#include "env/terrain.h"
#include "env/terrain_stack.h"
#include "render/embree_scene.h"

namespace trnsim::apps {

/// Numbers separated by spaces or commas; `count` > 0 demands exactly that
/// many. Throws UsageError naming `what` and the text.
std::vector<double> ParseNumbers(const std::string& text, const char* what, size_t count);

/// The landing frame at `site` ("LAT,LON" in degrees) or, when empty, at the
/// centre of the DEM's coverage. Throws DataError naming `dem_path` when the
/// site lies outside the DEM.
LandingFrame ResolveSite(const TerrainSource& dem, const std::string& dem_path,
                         const std::string& site);

/// A world: the stack of a `terrain:` YAML (a ConfigError naming the file on
/// a bad one). When `site` is empty and the world has `terrain.site`, *site
/// becomes it ("LAT,LON" in degrees).
std::unique_ptr<TerrainStack> OpenWorld(const std::string& path, std::string* site = nullptr);

/// Scene layers for one frame over a world: its layers without a raster kept
/// to a million posts, and a local square about the site reaching past the
/// sensor's nadir footprint by a fifth, with posts half its ground sample
/// distance apart (half_fov_rad across pixels_across pixels).
std::vector<SceneLayer> PlanFrameScene(const TerrainSource& terrain, const LandingFrame& L,
                                       const Eigen::Vector3d& p_LS_L, double height_m,
                                       double half_fov_rad, int pixels_across);

/// X_LS from "x y z roll pitch yaw" (metres in L, ENU; degrees), in the
/// convention of MakeViewPoseInL (render/scene_renderer.h).
Pose ParseViewPose(const std::string& pose);

/// A shipped data file named as from the repository root ("data/..."): the
/// path itself when it exists, else the same file of the source tree the
/// program was built from, so that the defaults work from any folder.
std::string ResolveShippedData(const std::string& path);

}  // namespace trnsim::apps
