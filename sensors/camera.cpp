#include "sensors/camera.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "core/errors.h"
#include "core/memory.h"
#include "core/output.h"
#include "core/threads.h"
#include "render/gl_renderer.h"
#include "render/raycast_renderer.h"

namespace trnsim {

// ---------------------------------------------------------------------------
// Distortion and intrinsics
// ---------------------------------------------------------------------------

Eigen::Vector2d BrownConrady::Distort(const Eigen::Vector2d& p) const {
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Vector2d BrownConrady::Undistort(const Eigen::Vector2d& x_d) const {
  if (is_zero()) return x_d;
  // Newton on D(x) = x_d with the analytic Jacobian, from x = x_d: 3-5
  // iterations reach the double's resolution for a navigation camera.
  Eigen::Vector2d x = x_d;
  for (int i = 0; i < 20; ++i) {
    const double X = x.x(), Y = x.y();
    const double r2 = X * X + Y * Y;
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double d_radial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);  // d radial / d r2
    const Eigen::Vector2d r = Distort(x) - x_d;
    if (r.norm() < 1e-15) return x;
    const double off = 2.0 * X * Y * d_radial + 2.0 * p1 * X + 2.0 * p2 * Y;
    Eigen::Matrix2d J;
    J << radial + 2.0 * X * X * d_radial + 2.0 * p1 * Y + 6.0 * p2 * X, off, off,
        radial + 2.0 * Y * Y * d_radial + 6.0 * p1 * Y + 2.0 * p2 * X;
    const double det = J.determinant();
    if (!(std::abs(det) > 1e-12)) break;  // a fold of the distortion: no inverse here
    const Eigen::Vector2d step((J(1, 1) * r.x() - J(0, 1) * r.y()) / det,
                               (-J(1, 0) * r.x() + J(0, 0) * r.y()) / det);
    x -= step;
    if (step.norm() < 1e-17) return x;
  }
  return x;
}

Eigen::Vector2d CameraIntrinsics::Project(const Eigen::Vector3d& p_C) const {
  const Eigen::Vector2d xd = distortion.Distort(p_C.head<2>() / p_C.z());
  return {fx * xd.x() + cx, fy * xd.y() + cy};
}

Pose CameraMounting::X_BC() const {
  return MakePose(RotationFromRollPitchYaw(rpy_rad[0], rpy_rad[1], rpy_rad[2]), p_BC_B);
}

std::string CameraBackendToString(CameraBackend backend) {
  switch (backend) {
    case CameraBackend::kEgl:
      return "egl";
    case CameraBackend::kRayCast:
      return "raycast";
    case CameraBackend::kAuto:
      return "auto";
  }
  return "?";
}

CameraBackend StringToCameraBackend(std::string_view name) {
  if (name == "egl") return CameraBackend::kEgl;
  if (name == "raycast") return CameraBackend::kRayCast;
  if (name == "auto") return CameraBackend::kAuto;
  throw ConfigError("", 0, "renderer",
                    fmt::format("unknown camera renderer '{}' (egl, raycast or auto)", name));
}

// ---------------------------------------------------------------------------
// Config
// ---------------------------------------------------------------------------

CameraConfig LoadCameraConfig(const ConfigNode& node) {
  CameraConfig c;
  node.Read("name", &c.name);
  node.Read("rate_hz", &c.rate_hz);
  node.CheckRange("rate_hz", c.rate_hz, 0.0, 1000.0, true);
  node.Read("width", &c.width);
  node.Read("height", &c.height);
  // Limits: a frame holds about kCameraBytesPerPixel per pixel (the image,
  // the depth map and the renderer's buffers); refuse what cannot be held.
  {
    constexpr double kCameraBytesPerPixel = 16.0;
    const double bytes = kCameraBytesPerPixel * static_cast<double>(c.width) * c.height;
    const std::string what =
        fmt::format("{} x {} pixels at {} B a pixel", c.width, c.height, kCameraBytesPerPixel);
    if ((c.width > 16384 || c.height > 16384) && c.width > 0 && c.height > 0) {
      node.Fail(c.width > 16384 ? "width" : "height",
                fmt::format("a frame of {} needs {}; at most 16384 pixels a side", what,
                            FormatBytes(bytes)));
    }
    const std::string too_big = CheckMemoryBudget(bytes, what);
    if (!too_big.empty()) node.Fail("width", "the camera " + too_big);
  }
  node.CheckRange("width", c.width, 1, 16384);
  node.CheckRange("height", c.height, 1, 16384);
  const bool has_fov = node.Has("fov_deg");
  const int explicit_count = node.Has("fx") + node.Has("fy") + node.Has("cx") + node.Has("cy");
  if (explicit_count != 0 && explicit_count != 4) {
    node.Fail(node.Has("fx") ? "fx" : "cx", "give all of fx, fy, cx, cy, or none (then fov_deg)");
  }
  if (has_fov && explicit_count == 4) node.Fail("fov_deg", "give either fov_deg or fx, fy, cx, cy");
  if (has_fov) {
    node.ReadDegrees("fov_deg", &c.fov_rad);
    node.CheckRange("fov_deg", c.fov_rad * kRadToDeg, 0.0, 179.0, true);
  }
  if (explicit_count == 4) {
    node.Read("fx", &c.fx);
    node.Read("fy", &c.fy);
    node.Read("cx", &c.cx);
    node.Read("cy", &c.cy);
    node.CheckPositive("fx", c.fx);
    node.CheckPositive("fy", c.fy);
  }
  {
    const ConfigNode d = node.Child("distortion");
    d.Read("k1", &c.distortion.k1);
    d.Read("k2", &c.distortion.k2);
    d.Read("k3", &c.distortion.k3);
    d.Read("p1", &c.distortion.p1);
    d.Read("p2", &c.distortion.p2);
    for (const char* k : {"k1", "k2", "k3", "p1", "p2"}) {
      double v = 0;
      d.Read(k, &v);
      d.CheckRange(k, v, -10.0, 10.0);
    }
    d.Finish();
  }
  node.Read("bits", &c.bits);
  if (c.bits != 8 && c.bits != 12 && c.bits != 16) node.Fail("bits", "must be 8, 12 or 16");
  {
    const ConfigNode e = node.Child("exposure");
    CameraExposureConfig& x = c.exposure;
    e.Read("time_s", &x.time_s);
    e.CheckPositive("time_s", x.time_s);
    e.Read("signal_e_per_s_at_unit_if", &x.signal_e_per_s_at_unit_if);
    e.CheckPositive("signal_e_per_s_at_unit_if", x.signal_e_per_s_at_unit_if);
    e.Read("full_well_e", &x.full_well_e);
    e.CheckPositive("full_well_e", x.full_well_e);
    e.Read("read_noise_e", &x.read_noise_e);
    e.CheckRange("read_noise_e", x.read_noise_e, 0.0, 1e6);
    e.Read("dark_current_e_per_s", &x.dark_current_e_per_s);
    e.CheckRange("dark_current_e_per_s", x.dark_current_e_per_s, 0.0, 1e9);
    e.Read("black_level_dn", &x.black_level_dn);
    e.CheckRange("black_level_dn", x.black_level_dn, 0.0, 65535.0);
    e.Finish();
  }
  node.Read("psf_sigma_px", &c.psf_sigma_px);
  node.CheckRange("psf_sigma_px", c.psf_sigma_px, 0.0, 20.0);
  node.Read("noise", &c.noise);
  node.Read("near_m", &c.near_m);
  node.CheckPositive("near_m", c.near_m);
  node.Read("shadows", &c.shadows);
  if (node.Has("renderer")) {
    std::string r;
    node.Read("renderer", &r);
    try {
      c.backend = StringToCameraBackend(r);
    } catch (const ConfigError&) {
      node.Fail("renderer", fmt::format("unknown camera renderer '{}' (egl, raycast or auto)", r));
    }
  }
  {
    const ConfigNode rc = node.Child("raycast");
    rc.Read("samples_per_pixel", &c.raycast.samples_per_pixel);
    const int spp = c.raycast.samples_per_pixel;
    if (spp != 1 && spp != 4 && spp != 9 && spp != 16) {
      rc.Fail("samples_per_pixel", "must be 1, 4, 9 or 16 (a k x k grid of rays per pixel)");
    }
    rc.Read("threads", &c.raycast.threads);
    rc.CheckRange("threads", c.raycast.threads, 0, 1024);
    rc.Finish();
  }
  {
    const ConfigNode p = node.Child("photometry");
    PhotometryConfig& ph = c.photometry;
    if (p.Has("model")) {
      std::string m;
      p.Read("model", &m);
      try {
        ph.model = StringToPhotometricModel(m);
      } catch (const ConfigError& ex) {
        p.Fail("model", ex.message());
      }
    }
    p.Read("albedo", &ph.albedo);
    p.CheckRange("albedo", ph.albedo, 0.0, 1.0);
    p.Read("ambient", &ph.ambient);
    p.CheckRange("ambient", ph.ambient, 0.0, 1.0);
    const ConfigNode h = p.Child("hapke");
    h.Read("w", &ph.hapke.single_scattering_albedo);
    h.CheckRange("w", ph.hapke.single_scattering_albedo, 0.0, 1.0, true, true);
    h.Read("b0", &ph.hapke.opposition_amplitude);
    h.CheckRange("b0", ph.hapke.opposition_amplitude, 0.0, 10.0);
    h.Read("h", &ph.hapke.opposition_width);
    h.CheckRange("h", ph.hapke.opposition_width, 0.0, 10.0, true);
    h.Read("b", &ph.hapke.asymmetry);
    h.CheckRange("b", ph.hapke.asymmetry, -1.0, 1.0, true, true);
    h.Finish();
    p.Finish();
  }
  {
    const ConfigNode m = node.Child("mesh");
    m.Read("half_width_m", &c.mesh.half_width_m);
    m.CheckPositive("half_width_m", c.mesh.half_width_m);
    m.Read("finest_spacing_m", &c.mesh.finest_spacing_m);
    m.CheckRange("finest_spacing_m", c.mesh.finest_spacing_m, 0.0, 1e5);
    m.Read("tile_quads", &c.mesh.tile_quads);
    const int q = c.mesh.tile_quads;
    if (q < 4 || q > 1024 || (q & (q - 1)) != 0) {
      m.Fail("tile_quads", "must be a power of two in [4, 1024]");
    }
    m.Read("detail_radius_m", &c.mesh.detail_radius_m);
    m.CheckRange("detail_radius_m", c.mesh.detail_radius_m, 0.0, 1e7);
    m.Finish();
  }
  {
    const ConfigNode g = node.Child("gl");
    if (g.Has("platform")) {
      std::string pl;
      g.Read("platform", &pl);
      try {
        c.gl.platform = StringToEglPlatform(pl);
      } catch (const ConfigError& ex) {
        g.Fail("platform", ex.message());
      }
    }
    g.Read("shadow_map_size", &c.gl.shadow_map_size);
    g.CheckRange("shadow_map_size", c.gl.shadow_map_size, 16, 16384);
    g.Read("lod_pixels", &c.gl.lod_pixels);
    g.CheckRange("lod_pixels", c.gl.lod_pixels, 0.0, 64.0, true);
    g.Finish();
  }
  double budget = c.gl.gpu_memory_budget_mb;
  node.Read("gpu_memory_budget_mb", &budget);
  node.CheckPositive("gpu_memory_budget_mb", budget);
  c.gl.gpu_memory_budget_mb = budget;
  c.mesh.gpu_memory_budget_mb = budget;
  {
    const ConfigNode m = node.Child("mounting");
    m.Read("position_m", &c.mounting.p_BC_B);
    Eigen::Vector3d rpy_deg = c.mounting.rpy_rad * kRadToDeg;
    m.Read("rpy_deg", &rpy_deg);
    c.mounting.rpy_rad = rpy_deg * kDegToRad;
    m.Finish();
  }
  node.Finish();
  return c;
}

CameraConfig LoadCameraConfigFile(const std::filesystem::path& path) {
  return LoadCameraConfig(ConfigNode::LoadFile(path));
}

CameraIntrinsics CalcIntrinsics(const CameraConfig& c) {
  CameraIntrinsics k;
  k.width = c.width;
  k.height = c.height;
  if (c.fx > 0.0) {
    k.fx = c.fx;
    k.fy = c.fy;
    k.cx = c.cx;
    k.cy = c.cy;
  } else {
    if (!(c.fov_rad > 0.0 && c.fov_rad < kPi)) {
      throw std::invalid_argument("camera field of view must be in (0, 180) deg");
    }
    k.fx = k.fy = 0.5 * c.width / std::tan(0.5 * c.fov_rad);
    k.cx = 0.5 * (c.width - 1);
    k.cy = 0.5 * (c.height - 1);
  }
  k.distortion = c.distortion;
  return k;
}

// ---------------------------------------------------------------------------
// Renderer
// ---------------------------------------------------------------------------

bool IsSoftwareGlRenderer(std::string_view egl_description) {
  std::string d(egl_description);
  std::transform(d.begin(), d.end(), d.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  for (const char* name : {"llvmpipe", "softpipe", "swrast"}) {
    if (d.find(name) != std::string::npos) return true;
  }
  return false;
}

CameraBackendChoice ChooseAutoCameraBackend(bool egl_available, const std::string& egl_probe) {
  if (!egl_available) {
    return {CameraBackend::kRayCast, fmt::format("auto: no EGL context ({})", egl_probe)};
  }
  if (IsSoftwareGlRenderer(egl_probe)) {
    return {CameraBackend::kRayCast, fmt::format("auto: EGL renders in software ({})", egl_probe)};
  }
  return {CameraBackend::kEgl, fmt::format("auto: EGL runs on a hardware device ({})", egl_probe)};
}

CameraBackendChoice ChooseCameraBackend(const CameraConfig& config) {
  CameraBackendChoice choice;
  if (config.backend != CameraBackend::kAuto) {
    choice = {config.backend, fmt::format("renderer: {} in the camera configuration",
                                          CameraBackendToString(config.backend))};
  } else if (!HasEglRenderer()) {
    choice = {CameraBackend::kRayCast, "auto: trnsim was built without EGL"};
  } else {
    bool ok = true;
    std::string probe;
    try {
      probe = DescribeEglContext(config.gl.platform);
    } catch (const std::exception& e) {
      ok = false;
      probe = e.what();
    }
    choice = ChooseAutoCameraBackend(ok, probe);
  }
  spdlog::info("camera {}: renderer {} ({})", config.name, CameraBackendToString(choice.backend),
               choice.reason);
  return choice;
}

std::unique_ptr<SceneRenderer> MakeCameraRenderer(const CameraConfig& config,
                                                  const CameraBackendChoice& choice,
                                                  const TerrainSource& terrain,
                                                  const LandingFrame& L, const AlbedoMap* albedo,
                                                  const RayCaster* caster) {
  TRNSIM_DEMAND(choice.backend != CameraBackend::kAuto);
  if (choice.backend == CameraBackend::kRayCast) {
    if (caster == nullptr) {
      throw ConfigError("", 0, "renderer",
                        "the raycast camera renderer needs a ray caster (the terrain's Embree "
                        "scene) and none was given");
    }
    return std::make_unique<RayCastRenderer>(*caster, L, albedo, config.raycast);
  }
  const TerrainMesh mesh = TerrainMesh::Build(terrain, L, config.mesh);
  return MakeGlRenderer(mesh, albedo, config.gl);
}

std::unique_ptr<SceneRenderer> MakeCameraRenderer(const CameraConfig& config,
                                                  const TerrainSource& terrain,
                                                  const LandingFrame& L, const AlbedoMap* albedo,
                                                  const RayCaster* caster) {
  return MakeCameraRenderer(config, ChooseCameraBackend(config), terrain, L, albedo, caster);
}

// ---------------------------------------------------------------------------
// Camera
// ---------------------------------------------------------------------------

namespace {

// Separable Gaussian blur (sigma in pixels), edges clamped.
void GaussianBlur(std::vector<float>* img, int w, int h, double sigma) {
  if (sigma <= 0.0) return;
  const int r = std::max(1, static_cast<int>(std::ceil(3.0 * sigma)));
  std::vector<double> k(2 * r + 1);
  double sum = 0.0;
  for (int i = -r; i <= r; ++i) sum += k[i + r] = std::exp(-0.5 * i * i / (sigma * sigma));
  for (double& x : k) x /= sum;
  std::vector<float> tmp(img->size());
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      double acc = 0.0;
      for (int i = -r; i <= r; ++i) {
        acc += k[i + r] * (*img)[static_cast<size_t>(v) * w + std::clamp(u + i, 0, w - 1)];
      }
      tmp[static_cast<size_t>(v) * w + u] = static_cast<float>(acc);
    }
  }
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      double acc = 0.0;
      for (int i = -r; i <= r; ++i) {
        acc += k[i + r] * tmp[static_cast<size_t>(std::clamp(v + i, 0, h - 1)) * w + u];
      }
      (*img)[static_cast<size_t>(v) * w + u] = static_cast<float>(acc);
    }
  }
}

}  // namespace

Camera::Camera(CameraConfig config, std::unique_ptr<SceneRenderer> renderer,
               const TerrainSource& terrain, const LandingFrame& L, CameraBackendChoice choice)
    : config_(std::move(config)),
      intrinsics_(CalcIntrinsics(config_)),
      renderer_(std::move(renderer)),
      terrain_(terrain),
      frame_(L),
      choice_(std::move(choice)) {
  if (!renderer_) throw std::invalid_argument("Camera needs a renderer");
  if (choice_.reason.empty()) {
    choice_.backend = dynamic_cast<const RayCastRenderer*>(renderer_.get()) != nullptr
                          ? CameraBackend::kRayCast
                          : CameraBackend::kEgl;
    choice_.reason = "renderer given to the camera";
  }
  // The ideal view: the same intrinsics, or (with distortion) a padded view
  // covering the undistorted field of every border pixel, and the undistorted
  // normalized coordinates of every sensor pixel (the same for every frame).
  const CameraIntrinsics& K = intrinsics_;
  ideal_view_.fx = K.fx;
  ideal_view_.fy = K.fy;
  ideal_view_.near_m = config_.near_m;
  if (K.distortion.is_zero()) {
    ideal_view_.width = K.width;
    ideal_view_.height = K.height;
    ideal_view_.cx = K.cx;
    ideal_view_.cy = K.cy;
    return;
  }
  undistorted_.resize(static_cast<size_t>(K.width) * K.height);
  // Rows over the cores (each value depends on its pixel only).
  ParallelFor(K.height, CalcAvailableThreads(), [&](int v) {
    for (int u = 0; u < K.width; ++u) {
      undistorted_[static_cast<size_t>(v) * K.width + u] =
          K.distortion.Undistort(Eigen::Vector2d((u - K.cx) / K.fx, (v - K.cy) / K.fy));
    }
  });
  double u_min = 0, u_max = K.width - 1.0, v_min = 0, v_max = K.height - 1.0;
  auto visit = [&](int u, int v) {
    const Eigen::Vector2d& x = undistorted_[static_cast<size_t>(v) * K.width + u];
    u_min = std::min(u_min, K.fx * x.x() + K.cx);
    u_max = std::max(u_max, K.fx * x.x() + K.cx);
    v_min = std::min(v_min, K.fy * x.y() + K.cy);
    v_max = std::max(v_max, K.fy * x.y() + K.cy);
  };
  for (int u = 0; u < K.width; ++u) {
    visit(u, 0);
    visit(u, K.height - 1);
  }
  for (int v = 0; v < K.height; ++v) {
    visit(0, v);
    visit(K.width - 1, v);
  }
  const int pad_u = static_cast<int>(std::ceil(-u_min)) + 2;
  const int pad_v = static_cast<int>(std::ceil(-v_min)) + 2;
  ideal_view_.cx = K.cx + pad_u;
  ideal_view_.cy = K.cy + pad_v;
  ideal_view_.width = static_cast<int>(std::ceil(u_max)) + pad_u + 3;
  ideal_view_.height = static_cast<int>(std::ceil(v_max)) + pad_v + 3;
}

CameraFrame Camera::CalcFrame(const Pose& X_MC, const Eigen::Vector3d& to_sun_M, SimTime t,
                              Rng* rng) const {
  const CameraIntrinsics& K = intrinsics_;
  CameraFrame f;
  f.t = t;
  f.X_MC = X_MC;
  f.to_sun_M = to_sun_M.normalized();
  f.intrinsics = K;
  f.bits = config_.bits;
  f.renderer = renderer_->description();
  f.renderer_reason = choice_.reason;
  const size_t n = static_cast<size_t>(K.width) * K.height;
  f.dn = {K.width, K.height, std::vector<uint16_t>(n, 0)};
  f.depth_m = {K.width, K.height, std::vector<float>(n, std::numeric_limits<float>::quiet_NaN())};
  const Eigen::Vector3d p_MC_M = X_MC.translation();
  const Geodetic g = frame_.ellipsoid().CalcGeodetic(p_MC_M);
  const Eigen::Vector3d up_M = frame_.ellipsoid().CalcNormal(g.lat_rad, g.lon_rad);
  f.sun_elevation_rad = std::asin(std::clamp(up_M.dot(f.to_sun_M), -1.0, 1.0));

  const double h = terrain_.CalcHeightAboveTerrain(p_MC_M);
  if (std::isfinite(h) && h < 0.0) {
    f.valid = false;
    f.flag = fmt::format("camera is {:.2f} m below the terrain", -h);
    return f;
  }

  // The ideal view: the same intrinsics, or (with distortion) the padded view
  // computed once in the constructor.
  RenderView view = ideal_view_;
  view.X_MC = X_MC;
  const bool distorted = !K.distortion.is_zero();
  RenderLighting light;
  light.to_sun_M = f.to_sun_M;
  light.photometry = config_.photometry;
  light.shadows = config_.shadows;
  const RenderedImage ideal = renderer_->Render(view, light);

  // Radiance and depth on the sensor grid.
  std::vector<float> radiance(n, 0.0f);
  int lit = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const size_t i = static_cast<size_t>(v) * K.width + u;
      if (!distorted) {
        radiance[i] = ideal.radiance[i];
        f.depth_m.pixels[i] = ideal.depth_m[i];
        lit += (std::isfinite(ideal.depth_m[i]) && ideal.visibility[i] > 0.5f) ? 1 : 0;
        continue;
      }
      const Eigen::Vector2d& x = undistorted_[i];
      const double ui = view.fx * x.x() + view.cx, vi = view.fy * x.y() + view.cy;
      const int u0 = static_cast<int>(std::floor(ui)), v0 = static_cast<int>(std::floor(vi));
      if (u0 < 0 || v0 < 0 || u0 + 1 >= view.width || v0 + 1 >= view.height) continue;
      const double a = ui - u0, b = vi - v0;
      auto at = [&](const std::vector<float>& img, int uu, int vv) {
        return static_cast<double>(img[static_cast<size_t>(vv) * view.width + uu]);
      };
      radiance[i] = static_cast<float>(
          (1 - b) * ((1 - a) * at(ideal.radiance, u0, v0) + a * at(ideal.radiance, u0 + 1, v0)) +
          b * ((1 - a) * at(ideal.radiance, u0, v0 + 1) + a * at(ideal.radiance, u0 + 1, v0 + 1)));
      const int un = static_cast<int>(std::lround(ui)), vn = static_cast<int>(std::lround(vi));
      const size_t j = static_cast<size_t>(vn) * view.width + un;
      f.depth_m.pixels[i] = ideal.depth_m[j];
      lit += (std::isfinite(ideal.depth_m[j]) && ideal.visibility[j] > 0.5f) ? 1 : 0;
    }
  }
  for (float d : f.depth_m.pixels) f.valid_pixels += std::isfinite(d) ? 1 : 0;
  f.lit_pixels = lit;

  // Optics, then the detector.
  GaussianBlur(&radiance, K.width, K.height, config_.psf_sigma_px);
  const CameraExposureConfig& e = config_.exposure;
  const double max_dn = std::ldexp(1.0, config_.bits) - 1.0;
  const double gain_e_per_dn = e.full_well_e / max_dn;
  const double dark_e = e.dark_current_e_per_s * e.time_s;
  for (size_t i = 0; i < n; ++i) {
    const double mean_e =
        std::max(0.0, static_cast<double>(radiance[i])) * e.signal_e_per_s_at_unit_if * e.time_s +
        dark_e;
    double electrons = mean_e;
    if (config_.noise && rng != nullptr) {
      electrons = static_cast<double>(rng->Poisson(mean_e)) + rng->Normal(0.0, e.read_noise_e);
    }
    electrons = std::min(electrons, e.full_well_e);
    const double dn = std::round(electrons / gain_e_per_dn + e.black_level_dn);
    f.dn.pixels[i] = static_cast<uint16_t>(std::clamp(dn, 0.0, max_dn));
  }

  // Never pass a black frame off as a result.
  if (f.valid_pixels == 0) {
    f.valid = false;
    f.flag = "no terrain in view";
  } else if (f.lit_pixels == 0 && f.sun_elevation_rad > 0.0) {
    f.valid = false;
    f.flag = fmt::format("no lit pixel although the sun is {:.2f} deg above the horizon",
                         f.sun_elevation_rad * kRadToDeg);
  }
  return f;
}

std::string Camera::CalcSidecarJson(const CameraFrame& f) const {
  using nlohmann::json;
  auto vec = [](const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); };
  auto mat = [](const Eigen::Matrix3d& m) {
    json rows = json::array();
    for (int r = 0; r < 3; ++r) rows.push_back(json::array({m(r, 0), m(r, 1), m(r, 2)}));
    return rows;
  };
  const Pose X_LC = frame_.X_ML().inverse() * f.X_MC;
  const Eigen::Quaterniond q_MC(f.X_MC.linear());
  const Eigen::Vector3d to_sun_C = f.X_MC.linear().transpose() * f.to_sun_M;
  const Eigen::Vector3d to_sun_L = frame_.R_ML().transpose() * f.to_sun_M;
  const double sun_az_L = std::atan2(to_sun_L.x(), to_sun_L.y());
  json j;
  j["camera"] = config_.name;
  j["t_us"] = f.t.us();
  j["t_s"] = f.t.seconds();
  j["valid"] = f.valid;
  j["flag"] = f.flag;
  j["X_MC"] = {{"R", mat(f.X_MC.linear())},
               {"p_m", vec(f.X_MC.translation())},
               {"q_wxyz", json::array({q_MC.w(), q_MC.x(), q_MC.y(), q_MC.z()})}};
  j["X_LC"] = {{"R", mat(X_LC.linear())}, {"p_m", vec(X_LC.translation())}};
  j["landing_frame"] = {{"lat_deg", frame_.lat_rad() * kRadToDeg},
                        {"lon_deg", frame_.lon_rad() * kRadToDeg}};
  const CameraIntrinsics& K = f.intrinsics;
  j["intrinsics"] = {{"width", K.width},
                     {"height", K.height},
                     {"fx", K.fx},
                     {"fy", K.fy},
                     {"cx", K.cx},
                     {"cy", K.cy},
                     {"model", "pinhole_brown_conrady"},
                     {"distortion",
                      {{"k1", K.distortion.k1},
                       {"k2", K.distortion.k2},
                       {"k3", K.distortion.k3},
                       {"p1", K.distortion.p1},
                       {"p2", K.distortion.p2}}}};
  j["sun"] = {{"to_sun_M", vec(f.to_sun_M)},
              {"to_sun_C", vec(to_sun_C)},
              {"to_sun_L", vec(to_sun_L)},
              {"azimuth_deg_L", sun_az_L * kRadToDeg},
              {"elevation_deg_L", std::asin(std::clamp(to_sun_L.z(), -1.0, 1.0)) * kRadToDeg},
              {"elevation_deg_at_nadir", f.sun_elevation_rad * kRadToDeg}};
  const CameraExposureConfig& e = config_.exposure;
  j["exposure"] = {{"bits", f.bits},
                   {"time_s", e.time_s},
                   {"gain_e_per_dn", e.full_well_e / (std::ldexp(1.0, f.bits) - 1.0)},
                   {"black_level_dn", e.black_level_dn},
                   {"noise", config_.noise},
                   {"psf_sigma_px", config_.psf_sigma_px}};
  j["photometry"] = {{"model", PhotometricModelToString(config_.photometry.model)},
                     {"albedo", config_.photometry.albedo},
                     {"ambient", config_.photometry.ambient}};
  j["depth"] = "float32 metres along the optical axis (z_C), NaN where no terrain";
  j["valid_pixels"] = f.valid_pixels;
  j["lit_pixels"] = f.lit_pixels;
  j["renderer"] = f.renderer;
  j["renderer_backend"] = CameraBackendToString(choice_.backend);
  j["renderer_reason"] = f.renderer_reason;
  if (choice_.backend == CameraBackend::kRayCast) {
    j["raycast"] = {{"samples_per_pixel", config_.raycast.samples_per_pixel}};
  }
  return j.dump(2) + "\n";
}

CameraFramePaths SingleFramePaths(const std::filesystem::path& dir, int bits) {
  return {dir / (bits > 8 ? "image.tif" : "image.png"), dir / "depth.tif", dir / "frame.json"};
}

CameraFramePaths SequenceFramePaths(const std::filesystem::path& dir, const std::string& name,
                                    int index, int bits) {
  const std::string stem = fmt::format("{}_{:06d}", name, index);
  return {dir / (stem + (bits > 8 ? ".tif" : ".png")), dir / (stem + "_depth.tif"),
          dir / (stem + ".json")};
}

void WriteCameraFrame(const Camera& camera, const CameraFrame& frame,
                      const CameraFramePaths& paths) {
  WriteGrayImage(paths.image, frame.dn, frame.bits);
  WriteFloatTiff(paths.depth, frame.depth_m);
  WriteFileAtomically(paths.sidecar, camera.CalcSidecarJson(frame));
}

}  // namespace trnsim
