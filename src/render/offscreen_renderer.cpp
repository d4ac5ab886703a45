#include "peic/render/offscreen_renderer.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cmath>
#include <cstring>
#include <sstream>

#include "peic/core/error.hpp"

namespace peic::render {

namespace {

constexpr const char* kHowToGetEgl =
    "headless OpenGL needs EGL with Mesa's surfaceless platform: install the Debian packages "
    "libegl1 libegl-mesa0 libgl1-mesa-dri (scripts/setup)";

std::string egl_error(const char* what) {
  std::ostringstream s;
  s << what << " failed (EGL error 0x" << std::hex << eglGetError() << "): " << kHowToGetEgl;
  return s.str();
}

bool has_extension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = std::strstr(list, name); p != nullptr; p = std::strstr(p + n, name))
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

}  // namespace

void RenderOptions::validate() const {
  auto bad = [](const std::string& what) { throw Error("render options: " + what); };
  if (width < 16 || width > 8192 || width % 2 != 0) bad("width must be even, in [16, 8192], got " + std::to_string(width));
  if (height < 16 || height > 8192 || height % 2 != 0)
    bad("height must be even, in [16, 8192], got " + std::to_string(height));
  if (!std::isfinite(azimuth_deg)) bad("azimuth_deg must be finite");
  if (!(elevation_deg >= -90.0 && elevation_deg <= 90.0)) bad("elevation_deg must be in [-90, 90]");
  if (!(distance >= 0.0) || !std::isfinite(distance)) bad("distance must be >= 0 (0: from the model's extent)");
  if (!(ghost_alpha > 0.0 && ghost_alpha <= 1.0)) bad("ghost_alpha must be in (0, 1]");
}

// The EGL display, a pbuffer surface (MuJoCo renders into its own framebuffer object) and the context.
struct OffscreenRenderer::Egl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLSurface surface = EGL_NO_SURFACE;
  EGLContext context = EGL_NO_CONTEXT;

  Egl() {
    // Mesa's surfaceless platform needs no display server; without the extension, EGL's default.
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (has_extension(client, "EGL_MESA_platform_surfaceless")) {
      auto get_platform_display =
          reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
      if (get_platform_display != nullptr)
        display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    }
    if (display == EGL_NO_DISPLAY) display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    if (display == EGL_NO_DISPLAY) throw Error(egl_error("eglGetDisplay"));
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display, &major, &minor)) throw Error(egl_error("eglInitialize"));
    const EGLint config_attributes[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8,
                                        EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8, EGL_DEPTH_SIZE, 24,
                                        EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config;
    EGLint count = 0;
    if (!eglChooseConfig(display, config_attributes, &config, 1, &count) || count < 1) {
      release();
      throw Error(egl_error("eglChooseConfig (RGBA8, depth 24, desktop OpenGL, pbuffer)"));
    }
    const EGLint pbuffer_attributes[] = {EGL_WIDTH, 16, EGL_HEIGHT, 16, EGL_NONE};
    surface = eglCreatePbufferSurface(display, config, pbuffer_attributes);
    if (surface == EGL_NO_SURFACE) {
      release();
      throw Error(egl_error("eglCreatePbufferSurface"));
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
      release();
      throw Error(egl_error("eglBindAPI(EGL_OPENGL_API)"));
    }
    context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr);
    if (context == EGL_NO_CONTEXT || !eglMakeCurrent(display, surface, surface, context)) {
      const std::string what = egl_error("eglCreateContext / eglMakeCurrent");
      release();
      throw Error(what);
    }
  }
  ~Egl() { release(); }
  void release() {
    if (display == EGL_NO_DISPLAY) return;
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
    if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
    eglTerminate(display);
    display = EGL_NO_DISPLAY;
  }
};

OffscreenRenderer::OffscreenRenderer(mjModel& model, const RenderOptions& options)
    : model_(model), options_(options) {
  options_.validate();
  egl_ = std::make_unique<Egl>();
  // glGetString through EGL: this library links no OpenGL of its own (MuJoCo loads it).
  using GetString = const unsigned char* (*)(unsigned int);
  constexpr unsigned int kGlRenderer = 0x1F01, kGlVersion = 0x1F02;
  const auto get_string = reinterpret_cast<GetString>(eglGetProcAddress("glGetString"));
  const unsigned char* renderer = get_string != nullptr ? get_string(kGlRenderer) : nullptr;
  const unsigned char* version = get_string != nullptr ? get_string(kGlVersion) : nullptr;
  gl_renderer_ = renderer != nullptr ? reinterpret_cast<const char*>(renderer) : "unknown OpenGL";
  if (version != nullptr) gl_renderer_ += std::string(", OpenGL ") + reinterpret_cast<const char*>(version);
  // MuJoCo sizes its offscreen framebuffer from the model.
  model_.vis.global.offwidth = options_.width;
  model_.vis.global.offheight = options_.height;
  mjv_defaultScene(&scene_);
  mjv_defaultCamera(&camera_);
  mjv_defaultOption(&vis_);
  mjr_defaultContext(&context_);
  mjv_makeScene(&model_, &scene_, 2000);
  mjr_makeContext(&model_, &context_, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN || context_.offWidth < options_.width ||
      context_.offHeight < options_.height) {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    throw Error("MuJoCo could not make a " + std::to_string(options_.width) + " x " +
                std::to_string(options_.height) + " offscreen framebuffer on " + gl_renderer_);
  }
  mjv_defaultFreeCamera(&model_, &camera_);
  camera_.azimuth = options_.azimuth_deg;
  camera_.elevation = options_.elevation_deg;
  if (options_.distance > 0.0) camera_.distance = options_.distance;
}

OffscreenRenderer::~OffscreenRenderer() {
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
}

void OffscreenRenderer::render(mjData& data, mjData* ghost, const Overlay& overlay, std::vector<unsigned char>& rgb) {
  mjv_updateScene(&model_, &data, &vis_, nullptr, &camera_, mjCAT_ALL, &scene_);
  if (ghost != nullptr) {
    const int first = scene_.ngeom;
    mjv_addGeoms(&model_, ghost, &vis_, nullptr, mjCAT_DYNAMIC, &scene_);
    for (int i = first; i < scene_.ngeom; ++i) {  // green, half transparent
      scene_.geoms[i].rgba[0] = 0.2f;
      scene_.geoms[i].rgba[1] = 0.85f;
      scene_.geoms[i].rgba[2] = 0.3f;
      scene_.geoms[i].rgba[3] = static_cast<float>(options_.ghost_alpha);
      scene_.geoms[i].transparent = 1;
      scene_.geoms[i].segid = -1;
    }
  }
  if (options_.floor && scene_.ngeom < scene_.maxgeom) {
    const double extent = model_.stat.extent > 0 ? model_.stat.extent : 1.0;
    const mjtNum size[3] = {2.0 * extent, 2.0 * extent, 0.1 * extent};
    const mjtNum pos[3] = {model_.stat.center[0], model_.stat.center[1], 0.0};
    const mjtNum mat[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const float grey[4] = {0.35f, 0.37f, 0.40f, 1.0f};
    mjvGeom* g = &scene_.geoms[scene_.ngeom++];
    mjv_initGeom(g, mjGEOM_PLANE, size, pos, mat, grey);
    g->category = mjCAT_DECOR;
  }
  const mjrRect viewport = {0, 0, options_.width, options_.height};
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  mjr_render(viewport, &scene_, &context_);
  const std::pair<int, const std::string*> texts[] = {{mjGRID_TOPLEFT, &overlay.top_left},
                                                      {mjGRID_TOPRIGHT, &overlay.top_right},
                                                      {mjGRID_BOTTOMLEFT, &overlay.bottom_left},
                                                      {mjGRID_BOTTOMRIGHT, &overlay.bottom_right}};
  for (const auto& [grid, text] : texts) {
    if (text->empty()) continue;
    // "name\tvalue" lines: MuJoCo's two aligned columns
    std::string names, values;
    std::istringstream lines(*text);
    bool first_line = true;
    for (std::string line; std::getline(lines, line); first_line = false) {
      const std::size_t tab = line.find('\t');
      if (!first_line) {
        names += '\n';
        values += '\n';
      }
      names += line.substr(0, tab);
      if (tab != std::string::npos) values += line.substr(tab + 1);
    }
    mjr_overlay(mjFONT_NORMAL, grid, viewport, names.c_str(), values.c_str(), &context_);
  }
  const std::size_t row = static_cast<std::size_t>(options_.width) * 3;
  flipped_.resize(row * static_cast<std::size_t>(options_.height));
  mjr_readPixels(flipped_.data(), nullptr, viewport, &context_);  // OpenGL: bottom row first
  rgb.resize(flipped_.size());
  for (int y = 0; y < options_.height; ++y)
    std::memcpy(rgb.data() + static_cast<std::size_t>(y) * row,
                flipped_.data() + static_cast<std::size_t>(options_.height - 1 - y) * row, row);
}

}  // namespace peic::render
