// Headless rendering of a MuJoCo model with MuJoCo's own renderer: an OpenGL
// context from EGL on Mesa's surfaceless platform (no display, no X server),
// MuJoCo's offscreen framebuffer, and the pixels read back as RGB. For videos of
// runs (peic_replay); never on a control path.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

namespace peic::render {

struct RenderOptions {
  int width = 640;               ///< pixels, even (H.264's 4:2:0 needs even sizes)
  int height = 480;
  double azimuth_deg = 135.0;    ///< free camera about the model's centre (MuJoCo's convention)
  double elevation_deg = -20.0;
  double distance = 0.0;         ///< metres from the centre; 0: 1.5 x the model's extent (MuJoCo's default)
  bool floor = true;             ///< a grey ground plane at z = 0 for depth
  double ghost_alpha = 0.35;     ///< opacity of the ghost's (green) geoms (render's `ghost` argument), (0, 1]

  /// Throws peic::Error naming the field and the accepted range.
  void validate() const;
};

/// Text drawn over a frame (MuJoCo's overlay font): each string may hold several lines
/// ("\n"); a line "name\tvalue" is drawn in two aligned columns.
struct Overlay {
  std::string top_left, top_right, bottom_left, bottom_right;
};

class OffscreenRenderer {
 public:
  /// Makes the EGL context and MuJoCo's render context for model (whose offscreen
  /// buffer it sizes to the options). Throws peic::Error saying which Debian
  /// packages give headless OpenGL when EGL cannot.
  OffscreenRenderer(mjModel& model, const RenderOptions& options);
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  /// Renders the state in data (positions: call mj_forward or mj_kinematics first), and, if
  /// ghost is not null, the moving bodies of a second state half transparent over it, with the
  /// overlay. rgb: width x height x 3 bytes, the top row first (as video frames are stored).
  void render(mjData& data, mjData* ghost, const Overlay& overlay, std::vector<unsigned char>& rgb);

  int width() const { return options_.width; }
  int height() const { return options_.height; }
  /// The OpenGL renderer that draws the frames and its version ("llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5 ...").
  const std::string& gl_renderer() const { return gl_renderer_; }

 private:
  struct Egl;
  mjModel& model_;
  RenderOptions options_;
  std::unique_ptr<Egl> egl_;
  mjvScene scene_;
  mjvCamera camera_;
  mjvOption vis_;
  mjrContext context_;
  std::vector<unsigned char> flipped_;
  std::string gl_renderer_;
};

}  // namespace peic::render
