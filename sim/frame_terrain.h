#pragma once
// The terrain an imaging sensor's frame is cast on. A run over a world with
// procedural detail (env/world_detail.h) gives its models the run's Embree
// scene at coarse posts (ModelContext::frame_scene); each imaging model owns
// a FrameTerrain, which keeps a DetailScene (render/detail_scene.h) prepared
// for the frame about to be taken: rings of posts at half the frame's ground
// sample distance under its footprint. Without a world, frames cast on the
// run's ray caster as they always did.

#include <Eigen/Core>

#include <memory>

#include "render/detail_scene.h"
#include "render/photometry.h"
#include "render/ray_caster.h"
#include "sensors/camera.h"
#include "sim/scheduler.h"

namespace trnsim {

class FrameTerrain {
 public:
  explicit FrameTerrain(DetailSceneConfig config = {}) : config_(std::move(config)) {}

  /// The caster for a frame of a sensor at (R_MS, p_MS_M), boresight +z of S,
  /// full fields of view fov_x, fov_y [rad] over width x height pixels. Its
  /// address stays the same over the run (renderers may hold it).
  const RayCaster& Prepare(const ModelContext& ctx, const Eigen::Matrix3d& R_MS,
                           const Eigen::Vector3d& p_MS_M, double fov_x_rad, double fov_y_rad,
                           int width_px, int height_px);

  /// Prepare() for a frame of `camera` at X_MC (its fields of view from its
  /// intrinsics, sensors/camera.h CalcIntrinsics).
  const RayCaster& PrepareCamera(const ModelContext& ctx, const Pose& X_MC,
                                 const CameraConfig& camera);

  /// The detail scene (null without a world or before the first Prepare()).
  const DetailScene* scene() const { return scene_.get(); }

  /// After Prepare(): when the rings were rebuilt, refills `map` (in the
  /// renderer's frame L) with the world's albedo over ring 0 (FillWorldAlbedo);
  /// returns whether `map` holds an albedo map.
  bool UpdateAlbedo(const TerrainSource& terrain, const LandingFrame& L, double normal_albedo,
                    AlbedoMap* map);

 private:
  DetailSceneConfig config_;
  std::unique_ptr<DetailScene> scene_;
  int albedo_builds_ = -1;  // the scene's build count the map was made for
};

/// The procedural albedo of a world's detail layers (env/world_detail.h,
/// WorldAlbedoConfig: the product of their factors) times `normal_albedo`,
/// as an albedo map in L over the box holding the square of half width
/// `half_width_m` (East/North at its centre) about (lat, lon), with posts
/// about `spacing_m` apart (at most 1024 a side). Returns false (map left
/// alone) when `terrain` has no detail layer.
bool FillWorldAlbedo(const TerrainSource& terrain, const LandingFrame& L, double lat_rad,
                     double lon_rad, double half_width_m, double spacing_m, double normal_albedo,
                     AlbedoMap* map);

}  // namespace trnsim
