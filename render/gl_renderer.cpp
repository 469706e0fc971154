#include "render/gl_renderer.h"

#ifdef TRNSIM_HAS_EGL
#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>
#endif  // TRNSIM_HAS_EGL
#include <fmt/format.h>
#include <malloc.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>

#include "core/errors.h"

namespace trnsim {

std::string EglPlatformToString(EglPlatform platform) {
  switch (platform) {
    case EglPlatform::kAuto:
      return "auto";
    case EglPlatform::kDevice:
      return "device";
    case EglPlatform::kSurfaceless:
      return "surfaceless";
  }
  return "unknown";
}

EglPlatform StringToEglPlatform(std::string_view name) {
  for (EglPlatform p : {EglPlatform::kAuto, EglPlatform::kDevice, EglPlatform::kSurfaceless}) {
    if (EglPlatformToString(p) == name) return p;
  }
  throw ConfigError(
      "", 0, "gl.platform",
      fmt::format("unknown EGL platform '{}' (expected auto, device or surfaceless)", name));
}

void GlRendererConfig::Validate() const {
  if (shadow_map_size < 16 || shadow_map_size > 16384) {
    throw ConfigError("", 0, "gl.shadow_map_size", "must be in [16, 16384]");
  }
  if (!(lod_pixels > 0.0)) throw ConfigError("", 0, "gl.lod_pixels", "must be > 0");
  if (!(gpu_memory_budget_mb > 0.0)) {
    throw ConfigError("", 0, "gpu_memory_budget_mb", "must be > 0");
  }
}

void TuneMallocForSoftwareRendering() {
  static std::once_flag once;
  std::call_once(once, [] {
    // REFERENCE.md: with glibc's defaults llvmpipe returns its buffers to the
    // kernel and re-faults them every frame. Keep freed memory (trim threshold
    // at the int maximum) and serve large buffers from the heap up to 32 MiB
    // (the largest mmap threshold glibc accepts on 64-bit).
    mallopt(M_TRIM_THRESHOLD, INT_MAX);
    mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  });
}

#ifdef TRNSIM_HAS_EGL
// ---------------------------------------------------------------------------
// EGL context
// ---------------------------------------------------------------------------
namespace {

std::string EglErrorString(EGLint e) {
  switch (e) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    default:
      return fmt::format("EGL error 0x{:04x}", e);
  }
}

bool HasExtension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  }
  return false;
}

class EglContext {
 public:
  EglContext() = default;
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;
  ~EglContext() {
    if (display_ != EGL_NO_DISPLAY) {
      eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
      // eglTerminate would also end other renderers' contexts on the same
      // (shared, per-platform) display, so the display stays initialized.
    }
  }

  /// Tries the platforms of `platform` in order; throws naming all attempts.
  void Create(EglPlatform platform) {
    std::vector<std::string> tried;
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    const bool want_device = platform != EglPlatform::kSurfaceless;
    const bool want_surfaceless = platform != EglPlatform::kDevice;

    std::vector<EGLDeviceEXT> hardware, software;
    if (want_device) {
      if (!HasExtension(client, "EGL_EXT_device_enumeration") ||
          !HasExtension(client, "EGL_EXT_platform_device")) {
        tried.push_back(
            "EGL device platform: client lacks EGL_EXT_device_enumeration/EGL_EXT_platform_device");
      } else {
        auto query_devices =
            reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
        auto query_device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
            eglGetProcAddress("eglQueryDeviceStringEXT"));
        EGLint n = 0;
        if (query_devices == nullptr || !query_devices(0, nullptr, &n) || n <= 0) {
          tried.push_back("EGL device platform: eglQueryDevicesEXT found no device");
        } else {
          std::vector<EGLDeviceEXT> devices(static_cast<size_t>(n));
          query_devices(n, devices.data(), &n);
          devices.resize(static_cast<size_t>(n));
          for (EGLDeviceEXT d : devices) {
            const char* ext =
                query_device_string != nullptr ? query_device_string(d, EGL_EXTENSIONS) : nullptr;
            (HasExtension(ext, "EGL_MESA_device_software") ? software : hardware).push_back(d);
          }
        }
      }
    }
    auto try_device = [&](EGLDeviceEXT d, int index, const char* kind) {
      const std::string name = fmt::format("EGL device {} ({})", index, kind);
      EGLDisplay dpy = eglGetPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, d, nullptr);
      return TryDisplay(dpy, name, &tried);
    };
    for (size_t i = 0; i < hardware.size(); ++i) {
      if (try_device(hardware[i], static_cast<int>(i), "hardware")) return;
    }
    if (want_device && hardware.empty() && tried.empty()) {
      tried.push_back("EGL device platform: no hardware device");
    }
    if (want_surfaceless) {
      if (!HasExtension(client, "EGL_MESA_platform_surfaceless")) {
        tried.push_back("Mesa surfaceless platform: client lacks EGL_MESA_platform_surfaceless");
      } else {
        EGLDisplay dpy =
            eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (TryDisplay(dpy, "EGL surfaceless", &tried)) return;
      }
    }
    for (size_t i = 0; i < software.size(); ++i) {
      if (try_device(software[i], static_cast<int>(i), "software")) return;
    }
    std::string msg =
        fmt::format("no headless OpenGL 4.5 core context (EGL platform '{}'); tried: ",
                    EglPlatformToString(platform));
    for (size_t i = 0; i < tried.size(); ++i) msg += (i ? "; " : "") + tried[i];
    throw std::runtime_error(msg);
  }

  void MakeCurrent() const {
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
      throw std::runtime_error("eglMakeCurrent failed: " + EglErrorString(eglGetError()));
    }
  }
  const std::string& description() const { return description_; }

 private:
  bool TryDisplay(EGLDisplay dpy, const std::string& name, std::vector<std::string>* tried) {
    if (dpy == EGL_NO_DISPLAY) {
      tried->push_back(name + ": no display (" + EglErrorString(eglGetError()) + ")");
      return false;
    }
    EGLint major = 0, minor = 0;
    if (!eglInitialize(dpy, &major, &minor)) {
      tried->push_back(name + ": eglInitialize failed (" + EglErrorString(eglGetError()) + ")");
      return false;
    }
    const char* ext = eglQueryString(dpy, EGL_EXTENSIONS);
    if (!HasExtension(ext, "EGL_KHR_surfaceless_context")) {
      tried->push_back(name + ": lacks EGL_KHR_surfaceless_context");
      return false;
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
      tried->push_back(name + ": eglBindAPI(EGL_OPENGL_API) failed");
      return false;
    }
    EGLConfig config = nullptr;
    EGLint count = 0;
    const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    const bool configless = HasExtension(ext, "EGL_KHR_no_config_context");
    if (!eglChooseConfig(dpy, config_attribs, &config, 1, &count) || count < 1) {
      if (!configless) {
        tried->push_back(name + ": no EGLConfig with EGL_OPENGL_BIT");
        return false;
      }
      config = EGL_NO_CONFIG_KHR;
    }
    const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                  4,
                                  EGL_CONTEXT_MINOR_VERSION,
                                  5,
                                  EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                  EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                  EGL_NONE};
    EGLContext ctx = eglCreateContext(dpy, config, EGL_NO_CONTEXT, ctx_attribs);
    if (ctx == EGL_NO_CONTEXT) {
      tried->push_back(name + ": no OpenGL 4.5 core context (" + EglErrorString(eglGetError()) +
                       ")");
      return false;
    }
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
      tried->push_back(name + ": eglMakeCurrent without surface failed (" +
                       EglErrorString(eglGetError()) + ")");
      eglDestroyContext(dpy, ctx);
      return false;
    }
    display_ = dpy;
    context_ = ctx;
    const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    description_ =
        fmt::format("{}: {}, OpenGL {}", name, renderer ? renderer : "?", version ? version : "?");
    return true;
  }

  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  std::string description_;
};

// ---------------------------------------------------------------------------
// GL helpers
// ---------------------------------------------------------------------------

void CheckGl(const char* what) {
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR)
    throw std::runtime_error(fmt::format("OpenGL error 0x{:04x} in {}", e, what));
}

GLuint CompileShader(GLenum type, const std::string& source, const char* name) {
  GLuint s = glCreateShader(type);
  const char* src = source.c_str();
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    std::array<char, 4096> log{};
    glGetShaderInfoLog(s, static_cast<GLsizei>(log.size()), nullptr, log.data());
    glDeleteShader(s);
    throw std::runtime_error(fmt::format("GLSL compile error in {}: {}", name, log.data()));
  }
  return s;
}

GLuint LinkProgram(const std::string& vs, const std::string& fs, const char* name) {
  GLuint v = CompileShader(GL_VERTEX_SHADER, vs, name);
  GLuint f = CompileShader(GL_FRAGMENT_SHADER, fs, name);
  GLuint p = glCreateProgram();
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    std::array<char, 4096> log{};
    glGetProgramInfoLog(p, static_cast<GLsizei>(log.size()), nullptr, log.data());
    glDeleteProgram(p);
    throw std::runtime_error(fmt::format("GLSL link error in {}: {}", name, log.data()));
  }
  return p;
}

// Camera pass. Positions are relative to the tile origin (a_pos); u_rel_L is
// the tile origin minus the camera position, in L (formed in double).
const char* kMainVs = R"GLSL(#version 450 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
uniform mat3 u_R_CL;
uniform vec3 u_rel_L;
uniform vec4 u_proj;
uniform float u_near;
uniform mat3 u_R_SL;
uniform vec3 u_rel_S;
uniform vec4 u_shadow_xy;
uniform vec2 u_shadow_z;
uniform float u_normal_offset_m;
uniform vec2 u_albedo_uv0;
uniform vec2 u_albedo_uv_scale;
out vec3 v_rel_L;
out vec3 v_normal_L;
out vec3 v_shadow;
out float v_depth;
out vec2 v_albedo_uv;
void main() {
  vec3 rel_L = a_pos + u_rel_L;
  vec3 p_C = u_R_CL * rel_L;
  v_rel_L = rel_L;
  v_normal_L = a_normal;
  v_depth = p_C.z;
  vec3 p_S = u_R_SL * (a_pos + u_normal_offset_m * a_normal) + u_rel_S;
  v_shadow = vec3(p_S.xy * u_shadow_xy.xy + u_shadow_xy.zw, p_S.z * u_shadow_z.x + u_shadow_z.y);
  v_albedo_uv = u_albedo_uv0 + a_pos.xy * u_albedo_uv_scale;
  gl_Position = vec4(u_proj.x * p_C.x + u_proj.z * p_C.z, u_proj.y * p_C.y + u_proj.w * p_C.z,
                     u_near, p_C.z);
}
)GLSL";

const char* kMainFsHead = R"GLSL(
in vec3 v_rel_L;
in vec3 v_normal_L;
in vec3 v_shadow;
in float v_depth;
in vec2 v_albedo_uv;
uniform vec3 u_to_sun_L;
uniform vec4 u_hapke;
uniform float u_inv_rstd;
uniform float u_ambient;
uniform float u_albedo_const;
uniform int u_shadows;
uniform float u_shadow_bias;
uniform sampler2DShadow u_shadow_map;
uniform sampler2D u_albedo_map;
layout(location = 0) out vec4 o_color;
)GLSL";

const char* kMainFsBody = R"GLSL(
void main() {
  vec3 n = normalize(v_normal_L);
  vec3 to_view = normalize(-v_rel_L);
  float mu0 = dot(n, u_to_sun_L);
  float mu = dot(n, to_view);
  float cos_g = dot(u_to_sun_L, to_view);
  float vis = mu0 > 0.0 ? 1.0 : 0.0;
  if (u_shadows != 0 && vis > 0.0) {
    float tan_t = sqrt(max(1.0 - mu0 * mu0, 0.0)) / max(mu0, 0.05);
    float bias = u_shadow_bias * (1.0 + min(tan_t, 10.0));
    vis = texture(u_shadow_map, vec3(v_shadow.xy, v_shadow.z - bias));
  }
#if TRNSIM_HAS_ALBEDO
  float albedo = texture(u_albedo_map, v_albedo_uv).r;
#else
  float albedo = u_albedo_const;
#endif
  // The model is a compile-time constant: the other models' code is folded away.
  float r = trnsimReflectance(TRNSIM_MODEL, mu0, mu, cos_g, u_hapke) * u_inv_rstd;
  o_color = vec4(albedo * (vis * r + u_ambient), vis, v_depth, 1.0);
}
)GLSL";

// Shadow pass: light frame S, z toward the sun; depth = z * u_shadow_z.x + y.
const char* kShadowVs = R"GLSL(#version 450 core
layout(location = 0) in vec3 a_pos;
uniform mat3 u_R_SL;
uniform vec3 u_rel_S;
uniform vec4 u_shadow_xy;
uniform vec2 u_shadow_z;
void main() {
  vec3 p_S = u_R_SL * a_pos + u_rel_S;
  vec2 uv = p_S.xy * u_shadow_xy.xy + u_shadow_xy.zw;
  gl_Position = vec4(uv * 2.0 - 1.0, p_S.z * u_shadow_z.x + u_shadow_z.y, 1.0);
}
)GLSL";

const char* kShadowFs = R"GLSL(#version 450 core
void main() {}
)GLSL";

// Bare draw for the benchmark: same projection, constant output.
const char* kBareVs = R"GLSL(#version 450 core
layout(location = 0) in vec3 a_pos;
uniform mat3 u_R_CL;
uniform vec3 u_rel_L;
uniform vec4 u_proj;
uniform float u_near;
void main() {
  vec3 p_C = u_R_CL * (a_pos + u_rel_L);
  gl_Position = vec4(u_proj.x * p_C.x + u_proj.z * p_C.z, u_proj.y * p_C.y + u_proj.w * p_C.z,
                     u_near, p_C.z);
}
)GLSL";

const char* kBareFs = R"GLSL(#version 450 core
layout(location = 0) out vec4 o_color;
void main() { o_color = vec4(1.0, 1.0, gl_FragCoord.z, 1.0); }
)GLSL";

// Photometry probe: one texel of inputs (mu0, mu, cos g) per output texel.
const char* kProbeVs = R"GLSL(#version 450 core
void main() {
  vec2 p = vec2(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID & 2) * 2 - 1));
  gl_Position = vec4(p, 0.0, 1.0);
}
)GLSL";

const char* kProbeFsBody = R"GLSL(
uniform sampler2D u_inputs;
uniform int u_model;
uniform vec4 u_hapke;
layout(location = 0) out vec4 o_color;
void main() {
  vec4 in_ = texelFetch(u_inputs, ivec2(gl_FragCoord.xy), 0);
  o_color = vec4(trnsimReflectance(u_model, in_.x, in_.y, in_.z, u_hapke), 0.0, 0.0, 1.0);
}
)GLSL";

struct LevelRange {
  GLint base_vertex = 0;
  int quads = 0;
};

struct TileInfo {
  Eigen::Vector3d p_LO_L;
  Eigen::AlignedBox3d box_L;
  int first_level = 0;
  std::vector<LevelRange> levels;  // index level - first_level
};

struct IndexRange {
  size_t offset_bytes = 0;
  GLsizei count = 0;
};

Eigen::Matrix3f ToFloat(const Eigen::Matrix3d& m) { return m.cast<float>(); }

class EglGlRenderer final : public GlRenderer {
 public:
  EglGlRenderer(const TerrainMesh& mesh, const AlbedoMap* albedo, const GlRendererConfig& config)
      : frame_(mesh.frame()),
        config_(config),
        num_levels_(mesh.num_levels()),
        finest_spacing_m_(mesh.finest_spacing_m()),
        mesh_box_L_(mesh.box_L()) {
    config_.Validate();
    if (albedo != nullptr && !albedo->empty()) {
      albedo->Validate();
      albedo_ = *albedo;
      albedo_.values.clear();
      albedo_.values.shrink_to_fit();
      has_albedo_ = true;
    }
    // Memory budget: mesh, shadow map, albedo texture (targets are checked per frame).
    size_t index_bytes = 0;
    for (int k = 0; k < num_levels_; ++k) {
      index_bytes += TerrainMesh::MakeLevelIndices(mesh.config().tile_quads >> k).size() * 4;
    }
    static_bytes_ = mesh.vertex_bytes() + index_bytes +
                    static_cast<size_t>(config_.shadow_map_size) * config_.shadow_map_size * 4 +
                    (albedo != nullptr ? albedo->values.size() * 4 : 0);
    CheckBudget(static_bytes_, "terrain mesh, shadow map and albedo map");

    TuneMallocForSoftwareRendering();
    context_.Create(config_.platform);
    context_.MakeCurrent();
    GLint max_tex = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_tex);
    max_texture_size_ = max_tex;
    if (config_.shadow_map_size > max_texture_size_) {
      throw ConfigError("", 0, "gl.shadow_map_size",
                        fmt::format("{} exceeds the device's GL_MAX_TEXTURE_SIZE {}",
                                    config_.shadow_map_size, max_texture_size_));
    }

    for (PhotometricModel m : {PhotometricModel::kLambert, PhotometricModel::kLommelSeeliger,
                               PhotometricModel::kLunarLambert, PhotometricModel::kHapke}) {
      main_programs_[static_cast<size_t>(m)] = LinkProgram(
          kMainVs,
          fmt::format("#version 450 core\n#define TRNSIM_MODEL {}\n#define TRNSIM_HAS_ALBEDO {}\n",
                      static_cast<int>(m), has_albedo_ ? 1 : 0) +
              kMainFsHead + PhotometryGlsl() + kMainFsBody,
          "camera pass");
    }
    shadow_program_ = LinkProgram(kShadowVs, kShadowFs, "shadow pass");
    bare_program_ = LinkProgram(kBareVs, kBareFs, "bare draw");
    probe_program_ =
        LinkProgram(kProbeVs, std::string("#version 450 core\n") + PhotometryGlsl() + kProbeFsBody,
                    "photometry probe");

    Upload(mesh, albedo);
    CreateShadowTarget();
    CheckGl("renderer setup");
  }

  ~EglGlRenderer() override {
    try {
      context_.MakeCurrent();
    } catch (...) {
      return;
    }
    for (GLuint p : main_programs_) glDeleteProgram(p);
    glDeleteProgram(shadow_program_);
    glDeleteProgram(bare_program_);
    glDeleteProgram(probe_program_);
    glDeleteBuffers(1, &vbo_);
    glDeleteBuffers(1, &ibo_);
    glDeleteVertexArrays(1, &vao_);
    glDeleteTextures(1, &shadow_tex_);
    glDeleteFramebuffers(1, &shadow_fbo_);
    if (albedo_tex_) glDeleteTextures(1, &albedo_tex_);
    DeleteTarget();
  }

  std::string description() const override { return context_.description(); }
  const FrameStats& last_stats() const override { return stats_; }

  RenderedImage Render(const RenderView& view, const RenderLighting& lighting) override {
    view.Validate();
    lighting.photometry.Validate();
    context_.MakeCurrent();
    EnsureTarget(view.width, view.height);
    const FrameSetup f = Prepare(view, lighting.to_sun_M);
    stats_ = {};

    const bool shadows = lighting.shadows && f.sun_up;
    if (shadows) DrawShadowPass(f);
    stats_.triangles = 0;  // count the camera pass only

    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glViewport(0, 0, view.width, view.height);
    const float clear_color[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    glClearBufferfv(GL_COLOR, 0, clear_color);
    const float clear_depth = 0.0f;  // reversed Z
    glClearBufferfv(GL_DEPTH, 0, &clear_depth);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    const PhotometryConfig& ph = lighting.photometry;
    const GLuint program = main_programs_[static_cast<size_t>(ph.model)];
    glUseProgram(program);
    SetViewUniforms(program, view, f);
    glUniform3fv(Loc(program, "u_to_sun_L"), 1, f.to_sun_L.cast<float>().eval().data());
    glUniform4f(Loc(program, "u_hapke"), static_cast<float>(ph.hapke.single_scattering_albedo),
                static_cast<float>(ph.hapke.opposition_amplitude),
                static_cast<float>(ph.hapke.opposition_width),
                static_cast<float>(ph.hapke.asymmetry));
    glUniform1f(Loc(program, "u_inv_rstd"), static_cast<float>(1.0 / CalcStandardReflectance(ph)));
    glUniform1f(Loc(program, "u_ambient"), static_cast<float>(ph.ambient));
    glUniform1f(Loc(program, "u_albedo_const"), static_cast<float>(ph.albedo));
    if (has_albedo_) {
      glUniform2f(Loc(program, "u_albedo_uv_scale"),
                  static_cast<float>(1.0 / (albedo_.spacing_m * albedo_.cols)),
                  static_cast<float>(1.0 / (albedo_.spacing_m * albedo_.rows)));
    }
    glUniform1i(Loc(program, "u_shadows"), shadows ? 1 : 0);
    glUniform1f(Loc(program, "u_shadow_bias"), static_cast<float>(f.shadow_bias_depth));
    glUniform1f(Loc(program, "u_normal_offset_m"),
                static_cast<float>(shadows ? 0.75 * f.shadow_texel_m : 0.0));
    glUniformMatrix3fv(Loc(program, "u_R_SL"), 1, GL_FALSE, ToFloat(f.R_SL).data());
    glUniform4fv(Loc(program, "u_shadow_xy"), 1, f.shadow_xy.data());
    glUniform2fv(Loc(program, "u_shadow_z"), 1, f.shadow_z.data());
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, shadow_tex_);
    glUniform1i(Loc(program, "u_shadow_map"), 0);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, albedo_tex_);
    glUniform1i(Loc(program, "u_albedo_map"), 1);
    const GLint loc_rel_L = Loc(program, "u_rel_L");
    const GLint loc_rel_S = Loc(program, "u_rel_S");
    const GLint loc_uv0 = Loc(program, "u_albedo_uv0");
    glBindVertexArray(vao_);
    for (const DrawItem& d : f.visible) {
      const TileInfo& t = tiles_[d.tile];
      SetTileOffsets(loc_rel_L, loc_rel_S, t, f);
      if (has_albedo_) {
        const Eigen::Vector2d uv0(
            (((t.p_LO_L.x() - albedo_.east0_m) / albedo_.spacing_m) + 0.5) / albedo_.cols,
            (((t.p_LO_L.y() - albedo_.north0_m) / albedo_.spacing_m) + 0.5) / albedo_.rows);
        glUniform2f(loc_uv0, static_cast<float>(uv0.x()), static_cast<float>(uv0.y()));
      }
      DrawTileLevel(t, d.level);
    }
    stats_.tiles_drawn = static_cast<int>(f.visible.size());
    glBindVertexArray(0);
    CheckGl("camera pass");

    std::vector<float> rgba(static_cast<size_t>(view.width) * view.height * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, 0, view.width, view.height, GL_RGBA, GL_FLOAT, rgba.data());
    CheckGl("read-back");

    RenderedImage img;
    img.width = view.width;
    img.height = view.height;
    const size_t n = static_cast<size_t>(view.width) * view.height;
    img.radiance.resize(n);
    img.visibility.resize(n);
    img.depth_m.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const bool valid = rgba[4 * i + 3] > 0.5f;
      img.radiance[i] = valid ? rgba[4 * i] : 0.0f;
      img.visibility[i] = valid ? rgba[4 * i + 1] : 0.0f;
      img.depth_m[i] = valid ? rgba[4 * i + 2] : std::numeric_limits<float>::quiet_NaN();
    }
    return img;
  }

  int DrawBare(const RenderView& view, const Eigen::Vector3d& to_sun_M, bool shadow_pass) override {
    view.Validate();
    context_.MakeCurrent();
    EnsureTarget(view.width, view.height);
    const FrameSetup f = Prepare(view, to_sun_M);
    stats_ = {};
    if (shadow_pass && f.sun_up) DrawShadowPass(f);
    stats_.triangles = 0;
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glViewport(0, 0, view.width, view.height);
    const float clear_color[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    glClearBufferfv(GL_COLOR, 0, clear_color);
    const float clear_depth = 0.0f;
    glClearBufferfv(GL_DEPTH, 0, &clear_depth);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    glUseProgram(bare_program_);
    SetViewUniforms(bare_program_, view, f);
    const GLint loc_rel_L = Loc(bare_program_, "u_rel_L");
    glBindVertexArray(vao_);
    for (const DrawItem& d : f.visible) {
      const TileInfo& t = tiles_[d.tile];
      const Eigen::Vector3d rel = t.p_LO_L - f.p_LC_L;
      glUniform3f(loc_rel_L, static_cast<float>(rel.x()), static_cast<float>(rel.y()),
                  static_cast<float>(rel.z()));
      DrawTileLevel(t, d.level);
    }
    stats_.tiles_drawn = static_cast<int>(f.visible.size());
    glBindVertexArray(0);
    std::vector<float> rgba(static_cast<size_t>(view.width) * view.height * 4);
    glReadPixels(0, 0, view.width, view.height, GL_RGBA, GL_FLOAT, rgba.data());
    CheckGl("bare draw");
    int covered = 0;
    for (size_t i = 3; i < rgba.size(); i += 4) covered += rgba[i] > 0.5f ? 1 : 0;
    return covered;
  }

  std::vector<double> CalcReflectanceOnGpu(const PhotometryConfig& config,
                                           const std::vector<Eigen::Vector3d>& in) override {
    config.Validate();
    context_.MakeCurrent();
    if (in.empty()) return {};
    const int w = static_cast<int>(std::min<size_t>(in.size(), 256));
    const int h = static_cast<int>((in.size() + w - 1) / w);
    std::vector<float> data(static_cast<size_t>(w) * h * 4, 0.0f);
    for (size_t i = 0; i < in.size(); ++i) {
      for (int c = 0; c < 3; ++c) data[4 * i + c] = static_cast<float>(in[i][c]);
    }
    GLuint tex = 0;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA32F, w, h);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, h, GL_RGBA, GL_FLOAT, data.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    EnsureTarget(w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glViewport(0, 0, w, h);
    glDisable(GL_DEPTH_TEST);
    glUseProgram(probe_program_);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, tex);
    glUniform1i(Loc(probe_program_, "u_inputs"), 0);
    glUniform1i(Loc(probe_program_, "u_model"), static_cast<int>(config.model));
    glUniform4f(Loc(probe_program_, "u_hapke"),
                static_cast<float>(config.hapke.single_scattering_albedo),
                static_cast<float>(config.hapke.opposition_amplitude),
                static_cast<float>(config.hapke.opposition_width),
                static_cast<float>(config.hapke.asymmetry));
    glBindVertexArray(vao_);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    std::vector<float> out(static_cast<size_t>(w) * h * 4);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, out.data());
    glDeleteTextures(1, &tex);
    CheckGl("photometry probe");
    std::vector<double> r(in.size());
    for (size_t i = 0; i < in.size(); ++i) r[i] = out[4 * i];
    return r;
  }

 private:
  struct DrawItem {
    int tile = 0;
    int level = 0;
  };
  struct FrameSetup {
    Eigen::Vector3d p_LC_L;
    Eigen::Matrix3d R_CL;
    Eigen::Vector3d to_sun_L;
    bool sun_up = false;
    std::vector<DrawItem> visible;
    std::vector<DrawItem> casters;
    // Light frame S (z toward the sun) with origin p_LS_L.
    Eigen::Matrix3d R_SL = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p_LS_L = Eigen::Vector3d::Zero();
    Eigen::Vector4f shadow_xy = Eigen::Vector4f::Zero();
    Eigen::Vector2f shadow_z = Eigen::Vector2f::Zero();
    double shadow_texel_m = 0.0;
    double shadow_bias_depth = 0.0;
  };

  GLint Loc(GLuint program, const char* name) const { return glGetUniformLocation(program, name); }

  void CheckBudget(size_t bytes, const char* what) const {
    const double mib = static_cast<double>(bytes) / (1024.0 * 1024.0);
    if (mib > config_.gpu_memory_budget_mb) {
      throw ConfigError("", 0, "gpu_memory_budget_mb",
                        fmt::format("{} need {:.0f} MiB, more than the GPU memory budget of {:.0f} "
                                    "MiB",
                                    what, mib, config_.gpu_memory_budget_mb));
    }
  }

  void Upload(const TerrainMesh& mesh, const AlbedoMap* albedo) {
    size_t floats = 0;
    for (const TerrainTile& t : mesh.tiles()) {
      for (const TerrainTileLevel& l : t.levels) floats += l.vertices.size();
    }
    glGenVertexArrays(1, &vao_);
    glBindVertexArray(vao_);
    glGenBuffers(1, &vbo_);
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(floats * sizeof(float)), nullptr,
                 GL_STATIC_DRAW);
    size_t offset = 0;
    tiles_.clear();
    for (const TerrainTile& t : mesh.tiles()) {
      TileInfo info;
      info.p_LO_L = t.p_LO_L;
      info.box_L = t.box_L;
      info.first_level = t.first_level;
      for (const TerrainTileLevel& l : t.levels) {
        glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(offset * sizeof(float)),
                        static_cast<GLsizeiptr>(l.vertices.size() * sizeof(float)),
                        l.vertices.data());
        info.levels.push_back({static_cast<GLint>(offset / 6), l.quads});
        offset += l.vertices.size();
      }
      tiles_.push_back(std::move(info));
    }
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<const void*>(3 * sizeof(float)));
    glEnableVertexAttribArray(0);
    glEnableVertexAttribArray(1);
    std::vector<uint32_t> all;
    index_ranges_.clear();
    for (int k = 0; k < num_levels_; ++k) {
      const std::vector<uint32_t> idx =
          TerrainMesh::MakeLevelIndices(mesh.config().tile_quads >> k);
      index_ranges_.push_back({all.size() * sizeof(uint32_t), static_cast<GLsizei>(idx.size())});
      all.insert(all.end(), idx.begin(), idx.end());
    }
    glGenBuffers(1, &ibo_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(all.size() * sizeof(uint32_t)),
                 all.data(), GL_STATIC_DRAW);
    glBindVertexArray(0);

    glGenTextures(1, &albedo_tex_);
    glBindTexture(GL_TEXTURE_2D, albedo_tex_);
    if (has_albedo_) {
      if (albedo->cols > max_texture_size_ || albedo->rows > max_texture_size_) {
        throw DataError("albedo map", fmt::format("{}x{} exceeds GL_MAX_TEXTURE_SIZE {}",
                                                  albedo->cols, albedo->rows, max_texture_size_));
      }
      glTexStorage2D(GL_TEXTURE_2D, 1, GL_R32F, albedo->cols, albedo->rows);
      glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
      glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, albedo->cols, albedo->rows, GL_RED, GL_FLOAT,
                      albedo->values.data());
    } else {
      const float one = 1.0f;
      glTexStorage2D(GL_TEXTURE_2D, 1, GL_R32F, 1, 1);
      glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, 1, 1, GL_RED, GL_FLOAT, &one);
    }
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    CheckGl("upload");
  }

  void CreateShadowTarget() {
    const int s = config_.shadow_map_size;
    glGenTextures(1, &shadow_tex_);
    glBindTexture(GL_TEXTURE_2D, shadow_tex_);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_DEPTH_COMPONENT32F, s, s);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_BORDER);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_BORDER);
    const float border[4] = {1.0f, 1.0f, 1.0f, 1.0f};  // outside the map: lit
    glTexParameterfv(GL_TEXTURE_2D, GL_TEXTURE_BORDER_COLOR, border);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    glGenFramebuffers(1, &shadow_fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo_);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, shadow_tex_, 0);
    glDrawBuffer(GL_NONE);
    glReadBuffer(GL_NONE);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      throw std::runtime_error("shadow framebuffer incomplete");
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
  }

  void DeleteTarget() {
    if (fbo_) glDeleteFramebuffers(1, &fbo_);
    if (color_rb_) glDeleteRenderbuffers(1, &color_rb_);
    if (depth_rb_) glDeleteRenderbuffers(1, &depth_rb_);
    fbo_ = color_rb_ = depth_rb_ = 0;
  }

  void EnsureTarget(int w, int h) {
    if (w == target_w_ && h == target_h_ && fbo_) return;
    if (w > max_texture_size_ || h > max_texture_size_) {
      throw DataError("camera", fmt::format("image {}x{} exceeds the device's maximum {}", w, h,
                                            max_texture_size_));
    }
    CheckBudget(static_bytes_ + static_cast<size_t>(w) * h * 20,
                "terrain mesh, shadow map and "
                "frame targets");
    DeleteTarget();
    glGenFramebuffers(1, &fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glGenRenderbuffers(1, &color_rb_);
    glBindRenderbuffer(GL_RENDERBUFFER, color_rb_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb_);
    glGenRenderbuffers(1, &depth_rb_);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
    const GLenum bufs[1] = {GL_COLOR_ATTACHMENT0};
    glDrawBuffers(1, bufs);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      throw std::runtime_error("camera framebuffer incomplete");
    }
    target_w_ = w;
    target_h_ = h;
    CheckGl("frame target");
  }

  // Level selection, frustum culling and the shadow frustum fit.
  FrameSetup Prepare(const RenderView& view, const Eigen::Vector3d& to_sun_M) const {
    FrameSetup f;
    const Pose X_LC = frame_.X_ML().inverse() * view.X_MC;
    f.p_LC_L = X_LC.translation();
    f.R_CL = X_LC.linear().transpose();
    f.to_sun_L = (frame_.R_ML().transpose() * to_sun_M).normalized();
    const double focal = std::max(view.fx, view.fy);
    std::vector<int> level(tiles_.size());
    for (size_t i = 0; i < tiles_.size(); ++i) {
      const TileInfo& t = tiles_[i];
      const double d = std::max(t.box_L.exteriorDistance(f.p_LC_L), 1e-3);
      const double ratio = config_.lod_pixels * d / (focal * finest_spacing_m_);
      int k = ratio >= 1.0 ? static_cast<int>(std::floor(std::log2(ratio))) : 0;
      level[i] = std::clamp(k, t.first_level, num_levels_ - 1);
      if (InFrustum(t.box_L, view, f)) f.visible.push_back({static_cast<int>(i), level[i]});
    }
    // Sun up anywhere in the mesh: the sun is above the horizon of some normal
    // that faces it; a sun below the L horizon by more than the terrain can tilt
    // still gives a shadow pass (cheap to decide: any mu0 > 0 is possible).
    f.sun_up = f.to_sun_L.z() > -0.5;
    if (!f.sun_up || f.visible.empty()) return f;

    // Light frame: z toward the sun, x horizontal.
    Eigen::Vector3d z = f.to_sun_L;
    Eigen::Vector3d x = Eigen::Vector3d::UnitZ().cross(z);
    if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
    x.normalize();
    const Eigen::Vector3d y = z.cross(x);
    f.R_SL.row(0) = x.transpose();
    f.R_SL.row(1) = y.transpose();
    f.R_SL.row(2) = z.transpose();
    Eigen::AlignedBox3d visible_box;
    visible_box.setEmpty();
    for (const DrawItem& d : f.visible) visible_box.extend(tiles_[d.tile].box_L);
    f.p_LS_L = visible_box.center();
    // xy: the receivers (visible tiles); z: everything (casters may be anywhere).
    Eigen::AlignedBox2d xy;
    xy.setEmpty();
    for (const DrawItem& d : f.visible) {
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d p_S =
            f.R_SL * (tiles_[d.tile].box_L.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)) -
                      f.p_LS_L);
        xy.extend(p_S.head<2>());
      }
    }
    double z_min = std::numeric_limits<double>::infinity(), z_max = -z_min;
    for (int c = 0; c < 8; ++c) {
      const double zs =
          (f.R_SL *
           (mesh_box_L_.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)) - f.p_LS_L))
              .z();
      z_min = std::min(z_min, zs);
      z_max = std::max(z_max, zs);
    }
    // The map fits the receivers' footprint tightly (texels may be oblong).
    const Eigen::Vector2d c = xy.center();
    const Eigen::Vector2d half = 0.5 * xy.sizes() * 1.01 + Eigen::Vector2d::Constant(1e-3);
    const int s = config_.shadow_map_size;
    f.shadow_texel_m = 2.0 * half.maxCoeff() / s;
    // uv = (p - (c - half)) / (2 half)
    const Eigen::Vector2d a(1.0 / (2.0 * half.x()), 1.0 / (2.0 * half.y()));
    f.shadow_xy = Eigen::Vector4f(static_cast<float>(a.x()), static_cast<float>(a.y()),
                                  static_cast<float>(-(c.x() - half.x()) * a.x()),
                                  static_cast<float>(-(c.y() - half.y()) * a.y()));
    // depth = (z_max - z) / (z_max - z_min): 0 at the sun-most point.
    const double dz = std::max(z_max - z_min, 1e-3) * 1.001;
    z_max += 1e-3 * dz;
    f.shadow_z = Eigen::Vector2f(static_cast<float>(-1.0 / dz), static_cast<float>(z_max / dz));
    f.shadow_bias_depth = 1.0 * f.shadow_texel_m / dz;
    // Casters: tiles whose light-space footprint meets the map.
    const Eigen::AlignedBox2d map_box(c - half, c + half);
    for (size_t i = 0; i < tiles_.size(); ++i) {
      Eigen::AlignedBox2d tb;
      tb.setEmpty();
      for (int k = 0; k < 8; ++k) {
        tb.extend(
            (f.R_SL *
             (tiles_[i].box_L.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)) - f.p_LS_L))
                .head<2>());
      }
      if (tb.intersects(map_box)) f.casters.push_back({static_cast<int>(i), level[i]});
    }
    return f;
  }

  bool InFrustum(const Eigen::AlignedBox3d& box_L, const RenderView& v, const FrameSetup& f) const {
    std::array<Eigen::Vector3d, 8> p;
    for (int c = 0; c < 8; ++c) {
      p[c] = f.R_CL * (box_L.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)) - f.p_LC_L);
    }
    auto all = [&](auto pred) {
      for (const auto& q : p) {
        if (!pred(q)) return false;
      }
      return true;
    };
    if (all([&](const Eigen::Vector3d& q) { return q.z() < v.near_m; })) return false;
    // u = fx x/z + cx in [-0.5, W - 0.5] <=> fx x + (cx + 0.5) z >= 0 and ...
    if (all([&](const Eigen::Vector3d& q) { return v.fx * q.x() + (v.cx + 0.5) * q.z() < 0; })) {
      return false;
    }
    if (all([&](const Eigen::Vector3d& q) {
          return v.fx * q.x() + (v.cx + 0.5 - v.width) * q.z() > 0;
        })) {
      return false;
    }
    if (all([&](const Eigen::Vector3d& q) { return v.fy * q.y() + (v.cy + 0.5) * q.z() < 0; })) {
      return false;
    }
    if (all([&](const Eigen::Vector3d& q) {
          return v.fy * q.y() + (v.cy + 0.5 - v.height) * q.z() > 0;
        })) {
      return false;
    }
    return true;
  }

  void SetViewUniforms(GLuint program, const RenderView& v, const FrameSetup& f) const {
    glUniformMatrix3fv(Loc(program, "u_R_CL"), 1, GL_FALSE, ToFloat(f.R_CL).data());
    // Clip from C: x_clip = (2 fx / W) x + (2 (cx + 0.5) / W - 1) z (pixel centres
    // at integer u, row 0 at the bottom of the GL target = top of the image).
    glUniform4f(Loc(program, "u_proj"), static_cast<float>(2.0 * v.fx / v.width),
                static_cast<float>(2.0 * v.fy / v.height),
                static_cast<float>(2.0 * (v.cx + 0.5) / v.width - 1.0),
                static_cast<float>(2.0 * (v.cy + 0.5) / v.height - 1.0));
    glUniform1f(Loc(program, "u_near"), static_cast<float>(v.near_m));
  }

  void SetTileOffsets(GLint loc_rel_L, GLint loc_rel_S, const TileInfo& t,
                      const FrameSetup& f) const {
    const Eigen::Vector3d rel_L = t.p_LO_L - f.p_LC_L;
    glUniform3f(loc_rel_L, static_cast<float>(rel_L.x()), static_cast<float>(rel_L.y()),
                static_cast<float>(rel_L.z()));
    const Eigen::Vector3d rel_S = f.R_SL * (t.p_LO_L - f.p_LS_L);
    glUniform3f(loc_rel_S, static_cast<float>(rel_S.x()), static_cast<float>(rel_S.y()),
                static_cast<float>(rel_S.z()));
  }

  void DrawTileLevel(const TileInfo& t, int level) {
    const LevelRange& r = t.levels[static_cast<size_t>(level - t.first_level)];
    const IndexRange& ir = index_ranges_[static_cast<size_t>(level)];
    glDrawElementsBaseVertex(GL_TRIANGLES, ir.count, GL_UNSIGNED_INT,
                             reinterpret_cast<const void*>(ir.offset_bytes), r.base_vertex);
    stats_.triangles += ir.count / 3;
  }

  void DrawShadowPass(const FrameSetup& f) {
    const int s = config_.shadow_map_size;
    glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo_);
    glViewport(0, 0, s, s);
    const float clear_depth = 1.0f;
    glClearBufferfv(GL_DEPTH, 0, &clear_depth);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glUseProgram(shadow_program_);
    glUniformMatrix3fv(Loc(shadow_program_, "u_R_SL"), 1, GL_FALSE, ToFloat(f.R_SL).data());
    glUniform4fv(Loc(shadow_program_, "u_shadow_xy"), 1, f.shadow_xy.data());
    glUniform2fv(Loc(shadow_program_, "u_shadow_z"), 1, f.shadow_z.data());
    const GLint loc_rel_S = Loc(shadow_program_, "u_rel_S");
    glBindVertexArray(vao_);
    for (const DrawItem& d : f.casters) {
      const TileInfo& t = tiles_[d.tile];
      const Eigen::Vector3d rel_S = f.R_SL * (t.p_LO_L - f.p_LS_L);
      glUniform3f(loc_rel_S, static_cast<float>(rel_S.x()), static_cast<float>(rel_S.y()),
                  static_cast<float>(rel_S.z()));
      DrawTileLevel(t, d.level);
    }
    glBindVertexArray(0);
    stats_.shadow_tiles_drawn = static_cast<int>(f.casters.size());
    stats_.shadow_triangles = stats_.triangles;
    stats_.shadow_texel_m = f.shadow_texel_m;
    CheckGl("shadow pass");
  }

  LandingFrame frame_;
  GlRendererConfig config_;
  int num_levels_ = 0;
  double finest_spacing_m_ = 0.0;
  Eigen::AlignedBox3d mesh_box_L_;
  AlbedoMap albedo_;  // geometry only (values live in the texture)
  bool has_albedo_ = false;
  size_t static_bytes_ = 0;
  int max_texture_size_ = 0;

  EglContext context_;
  std::array<GLuint, 4> main_programs_{};
  GLuint shadow_program_ = 0, bare_program_ = 0, probe_program_ = 0;
  GLuint vao_ = 0, vbo_ = 0, ibo_ = 0;
  GLuint shadow_tex_ = 0, shadow_fbo_ = 0, albedo_tex_ = 0;
  GLuint fbo_ = 0, color_rb_ = 0, depth_rb_ = 0;
  int target_w_ = 0, target_h_ = 0;
  std::vector<TileInfo> tiles_;
  std::vector<IndexRange> index_ranges_;
  FrameStats stats_;
};

}  // namespace
#endif  // TRNSIM_HAS_EGL

bool HasEglRenderer() {
#ifdef TRNSIM_HAS_EGL
  return true;
#else
  return false;
#endif
}

std::unique_ptr<GlRenderer> MakeGlRenderer(const TerrainMesh& mesh, const AlbedoMap* albedo,
                                           const GlRendererConfig& config) {
#ifdef TRNSIM_HAS_EGL
  return std::make_unique<EglGlRenderer>(mesh, albedo, config);
#else
  (void)mesh, (void)albedo, (void)config;
  throw std::runtime_error(
      "trnsim was built without EGL: no OpenGL renderer available (use renderer: raycast)");
#endif
}

std::string DescribeEglContext(EglPlatform platform) {
#ifdef TRNSIM_HAS_EGL
  TuneMallocForSoftwareRendering();
  EglContext ctx;
  ctx.Create(platform);
  return ctx.description();
#else
  (void)platform;
  throw std::runtime_error(
      "trnsim was built without EGL: no OpenGL renderer available (use renderer: raycast)");
#endif
}

}  // namespace trnsim
