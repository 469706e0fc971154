#include "render/raycast_renderer.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <thread>
#include <vector>

#include "core/errors.h"
#include "core/threads.h"

namespace trnsim {

void RayCastRendererConfig::Validate() const {
  if (threads < 0 || threads > 1024) {
    throw ConfigError("", 0, "raycast.threads", "must be in [0, 1024] (0 = all cores)");
  }
  if (samples_per_pixel != 1 && samples_per_pixel != 4 && samples_per_pixel != 9 &&
      samples_per_pixel != 16) {
    throw ConfigError(
        "", 0, "raycast.samples_per_pixel",
        fmt::format("must be 1, 4, 9 or 16 (a k x k grid), not {}", samples_per_pixel));
  }
  if (tile_px < 4 || tile_px > 1024 || tile_px % 4 != 0) {
    throw ConfigError("", 0, "raycast.tile_px", "must be a multiple of 4 in [4, 1024]");
  }
  if (!(shadow_offset_min_m >= 0.0) || !(shadow_offset_rel >= 0.0) ||
      !std::isfinite(shadow_offset_min_m) || !std::isfinite(shadow_offset_rel)) {
    throw ConfigError("", 0, "raycast.shadow_offset_min_m", "shadow offsets must be finite, >= 0");
  }
}

RayCastRenderer::RayCastRenderer(const RayCaster& caster, const LandingFrame& L,
                                 const AlbedoMap* albedo, RayCastRendererConfig config)
    : caster_(caster), frame_(L), albedo_(albedo), config_(config) {
  config_.Validate();
  if (albedo_ != nullptr && !albedo_->empty()) albedo_->Validate();
}

int RayCastRenderer::threads() const {
  return config_.threads > 0 ? config_.threads : CalcAvailableThreads();
}

std::string RayCastRenderer::description() const {
  return fmt::format("ray cast (CPU, {} thread{}, {} sample{}/pixel)", threads(),
                     threads() == 1 ? "" : "s", config_.samples_per_pixel,
                     config_.samples_per_pixel == 1 ? "" : "s");
}

namespace {

// One ray of a pixel: its sub-pixel offset, whether it is shaded (averaged
// into radiance and visibility) and whether it gives the pixel's depth.
struct PixelSample {
  double du = 0.0;
  double dv = 0.0;
  bool shade = true;
  bool depth = true;
};

std::vector<PixelSample> MakePixelSamples(int samples_per_pixel) {
  const int k = static_cast<int>(std::lround(std::sqrt(samples_per_pixel)));
  std::vector<PixelSample> s;
  for (int j = 0; j < k; ++j) {
    for (int i = 0; i < k; ++i) {
      const double du = (i + 0.5) / k - 0.5, dv = (j + 0.5) / k - 0.5;
      s.push_back({du, dv, true, du == 0.0 && dv == 0.0});
    }
  }
  if (k % 2 == 0) s.push_back({0.0, 0.0, false, true});  // the centre, for depth only
  return s;
}

// Per-worker buffers, reused from tile to tile.
struct TileBuffers {
  std::vector<Ray> rays;
  std::vector<RayHit> hits;
  std::vector<uint32_t> pixel;  // pixel index in the tile of each primary ray
  std::vector<uint8_t> sample;  // sample index of each primary ray
  std::vector<double> dir_z_C;  // z_C of each primary ray's unit direction
  std::vector<Ray> shadow_rays;
  std::vector<uint32_t> shadow_of;  // primary ray of each shadow ray
  std::vector<uint8_t> occluded;
  std::vector<double> mu0;       // per primary ray (shaded hits only)
  std::vector<double> radiance;  // per pixel of the tile (sums)
  std::vector<double> visibility;
};

}  // namespace

RenderedImage RayCastRenderer::Render(const RenderView& view, const RenderLighting& lighting) {
  view.Validate();
  lighting.photometry.Validate();
  RenderedImage img;
  img.width = view.width;
  img.height = view.height;
  const size_t n = static_cast<size_t>(view.width) * view.height;
  img.radiance.assign(n, 0.0f);
  img.visibility.assign(n, 0.0f);
  img.depth_m.assign(n, std::numeric_limits<float>::quiet_NaN());
  const Eigen::Matrix3d R_MC = view.X_MC.linear();
  const Eigen::Vector3d p_MC_M = view.X_MC.translation();
  const Eigen::Vector3d to_sun_M = lighting.to_sun_M.normalized();
  const PhotometryConfig& ph = lighting.photometry;
  const RadianceModel radiance(ph);
  const bool use_albedo_map = albedo_ != nullptr && !albedo_->empty();
  const std::vector<PixelSample> samples = MakePixelSamples(config_.samples_per_pixel);
  const double shade_weight = 1.0 / config_.samples_per_pixel;

  const int T = config_.tile_px;
  const int tiles_u = (view.width + T - 1) / T, tiles_v = (view.height + T - 1) / T;
  const int tiles = tiles_u * tiles_v;

  auto render_tile = [&](int tile, TileBuffers* b) {
    const int u0 = (tile % tiles_u) * T, v0 = (tile / tiles_u) * T;
    const int tw = std::min(T, view.width - u0), th = std::min(T, view.height - v0);
    b->rays.clear();
    b->pixel.clear();
    b->sample.clear();
    b->dir_z_C.clear();
    // Primary rays: sample by sample, 4 x 4 pixel blocks (a packet each).
    for (size_t s = 0; s < samples.size(); ++s) {
      for (int bv = 0; bv < th; bv += 4) {
        for (int bu = 0; bu < tw; bu += 4) {
          for (int dv = 0; dv < 4 && bv + dv < th; ++dv) {
            for (int du = 0; du < 4 && bu + du < tw; ++du) {
              const int u = u0 + bu + du, v = v0 + bv + dv;
              const Eigen::Vector3d d_C =
                  view.CalcRayDirection_C(u + samples[s].du, v + samples[s].dv);
              Ray& ray = b->rays.emplace_back();
              ray.origin_M = p_MC_M;
              ray.dir_M = R_MC * d_C;
              b->pixel.push_back(static_cast<uint32_t>((bv + dv) * tw + bu + du));
              b->sample.push_back(static_cast<uint8_t>(s));
              b->dir_z_C.push_back(d_C.z());
            }
          }
        }
      }
    }
    const size_t nr = b->rays.size();
    b->hits.resize(nr);
    caster_.CastRayBatch(b->rays, b->hits, NormalDetail::kShading);

    // Depth, and the shadow rays of the shaded samples the sun faces.
    b->shadow_rays.clear();
    b->shadow_of.clear();
    b->mu0.assign(nr, 0.0);
    const size_t tile_pixels = static_cast<size_t>(tw) * th;
    b->radiance.assign(tile_pixels, 0.0);
    b->visibility.assign(tile_pixels, 0.0);
    for (size_t i = 0; i < nr; ++i) {
      RayHit& hit = b->hits[i];
      if (!hit.hit) continue;
      const double depth = hit.range_m * b->dir_z_C[i];
      if (!(depth >= view.near_m)) {
        hit.hit = false;  // nearer than the near plane: not drawn
        continue;
      }
      const PixelSample& ps = samples[b->sample[i]];
      if (ps.depth) {
        const int pu = static_cast<int>(b->pixel[i] % tw), pv = static_cast<int>(b->pixel[i] / tw);
        img.depth_m[static_cast<size_t>(v0 + pv) * view.width + u0 + pu] =
            static_cast<float>(depth);
      }
      if (!ps.shade) continue;
      hit.normal_M.normalize();
      // Shade with the smooth normal where the caster has one (as the mesh
      // renderer does); offset the shadow ray along the geometric one.
      if (!hit.shading_normal_M.allFinite()) hit.shading_normal_M = hit.normal_M;
      b->mu0[i] = hit.shading_normal_M.dot(to_sun_M);
      if (b->mu0[i] > 0.0 && lighting.shadows) {
        Ray shadow;
        const double offset =
            std::max(config_.shadow_offset_min_m, config_.shadow_offset_rel * hit.range_m);
        shadow.origin_M = hit.p_MQ_M + offset * hit.normal_M;
        shadow.dir_M = to_sun_M;
        b->shadow_rays.push_back(shadow);
        b->shadow_of.push_back(static_cast<uint32_t>(i));
      }
    }
    b->occluded.assign(nr, 0);
    if (!b->shadow_rays.empty()) {
      std::vector<uint8_t> occ(b->shadow_rays.size());
      caster_.CalcOccludedBatch(b->shadow_rays, occ);
      for (size_t j = 0; j < occ.size(); ++j) b->occluded[b->shadow_of[j]] = occ[j];
    }

    // Shading (the same function the GLSL mirrors), averaged over the samples.
    for (size_t i = 0; i < nr; ++i) {
      const RayHit& hit = b->hits[i];
      if (!hit.hit || !samples[b->sample[i]].shade) continue;
      const double vis = (b->mu0[i] > 0.0 && b->occluded[i] == 0) ? 1.0 : 0.0;
      double albedo = ph.albedo;
      if (use_albedo_map) {
        const Eigen::Vector3d p_L = frame_.ToL(hit.p_MQ_M);
        albedo = albedo_->CalcAlbedo(p_L.x(), p_L.y());
      } else if (std::isfinite(hit.albedo)) {
        albedo = hit.albedo;
      }
      const Eigen::Vector3d to_viewer = -b->rays[i].dir_M;
      b->radiance[b->pixel[i]] +=
          shade_weight *
          radiance.CalcRadianceFactor(albedo, hit.shading_normal_M, to_sun_M, to_viewer, vis);
      b->visibility[b->pixel[i]] += shade_weight * vis;
    }
    for (int pv = 0; pv < th; ++pv) {
      for (int pu = 0; pu < tw; ++pu) {
        const size_t j = static_cast<size_t>(pv) * tw + pu;
        const size_t i = static_cast<size_t>(v0 + pv) * view.width + u0 + pu;
        img.radiance[i] = static_cast<float>(b->radiance[j]);
        img.visibility[i] = static_cast<float>(b->visibility[j]);
      }
    }
  };

  std::atomic<int> next{0};
  auto work = [&] {
    TileBuffers b;
    for (int t = next++; t < tiles; t = next++) render_tile(t, &b);
  };
  const int nthreads = std::min(threads(), tiles);
  std::vector<std::thread> pool;
  for (int t = 1; t < nthreads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
  return img;
}

}  // namespace trnsim
