#include "render/raycast_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

namespace trnsim {

RayCastRenderer::RayCastRenderer(const RayCaster& caster, const LandingFrame& L,
                                 const AlbedoMap* albedo, RayCastRendererConfig config)
    : caster_(caster), frame_(L), albedo_(albedo), config_(config) {
  if (albedo_ != nullptr && !albedo_->empty()) albedo_->Validate();
}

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

  auto render_rows = [&](int row_begin, int row_end) {
    for (int v = row_begin; v < row_end; ++v) {
      for (int u = 0; u < view.width; ++u) {
        const Eigen::Vector3d d_C = view.CalcRayDirection_C(u, v);
        Ray ray;
        ray.origin_M = p_MC_M;
        ray.dir_M = R_MC * d_C;
        const RayHit hit = caster_.CastRay(ray);
        if (!hit.hit) continue;
        const double depth = hit.range_m * d_C.z();
        if (!(depth >= view.near_m)) continue;
        const size_t i = static_cast<size_t>(v) * view.width + u;
        Eigen::Vector3d normal = hit.normal_M.normalized();
        const Eigen::Vector3d to_viewer = -ray.dir_M;
        const double mu0 = normal.dot(to_sun_M);
        double vis = mu0 > 0.0 ? 1.0 : 0.0;
        if (vis > 0.0 && lighting.shadows) {
          Ray shadow;
          const double offset =
              std::max(config_.shadow_offset_min_m, config_.shadow_offset_rel * hit.range_m);
          shadow.origin_M = hit.p_MQ_M + offset * normal;
          shadow.dir_M = to_sun_M;
          if (caster_.CastRay(shadow).hit) vis = 0.0;
        }
        double albedo = ph.albedo;
        if (albedo_ != nullptr && !albedo_->empty()) {
          const Eigen::Vector3d p_L = frame_.ToL(hit.p_MQ_M);
          albedo = albedo_->CalcAlbedo(p_L.x(), p_L.y());
        } else if (std::isfinite(hit.albedo)) {
          albedo = hit.albedo;
        }
        img.depth_m[i] = static_cast<float>(depth);
        img.visibility[i] = static_cast<float>(vis);
        img.radiance[i] =
            static_cast<float>(CalcRadianceFactor(ph, albedo, normal, to_sun_M, to_viewer, vis));
      }
    }
  };
  int threads = config_.threads > 0
                    ? config_.threads
                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, view.height);
  if (threads <= 1) {
    render_rows(0, view.height);
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) {
      const int r0 = view.height * t / threads, r1 = view.height * (t + 1) / threads;
      pool.emplace_back(render_rows, r0, r1);
    }
    for (std::thread& th : pool) th.join();
  }
  return img;
}

}  // namespace trnsim
