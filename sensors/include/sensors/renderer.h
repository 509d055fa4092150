#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "models/camera.h"
#include "sim/world.h"

namespace climb::sensors {

/// A rendering failure or a request the renderer cannot serve.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RendererOptions {
  /// Clip planes of the GL projection (metres along the optical axis). Depth
  /// is linearised with exactly these, so they need not match the model's.
  double near{0.05};
  double far{12.0};
  /// Shadows and reflections in the RGB path (never in depth or labels).
  bool rgb_shadows{true};

  void Validate() const;
};

/// Label values in LabelImage, one 16-bit number per pixel:
/// 0 background (nothing rendered), 1..9999 member index + 1 (the order of
/// the scene's members), 10000 + i linker i, 20000 the ground,
/// 30000 + b robot body b (MuJoCo body id), 40000 anything else.
inline constexpr int kLabelLinkerBase = 10000;
inline constexpr int kLabelGround = 20000;
inline constexpr int kLabelRobotBase = 30000;
inline constexpr int kLabelOther = 40000;

/// Text drawn over an RGB image's top-left corner by MuJoCo's own overlay
/// (mjr_overlay: its bitmap font on a translucent box): two columns, one
/// line per '\n', e.g. labels "time\nstep" and values "1.20 s\n2 of 5".
struct TextOverlay {
  std::string labels;
  std::string values;
};

/// Off-screen MuJoCo renderer on an OSMesa context (llvmpipe on this
/// machine). Owns the OSMesa context, MuJoCo's mjrContext, scene and
/// options (RAII). The context is current on the thread that created the
/// renderer; use it from that thread only. The requested image size must
/// fit the model's off-screen buffer (<visual><global offwidth offheight>).
class Renderer {
 public:
  /// Throws RenderError when OSMesa or MuJoCo's GL context cannot be made.
  explicit Renderer(const sim::World& world,
                    const RendererOptions& options = RendererOptions{});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Metric depth seen from X_WO (optical frame) with intrinsics K: the
  /// fast path (no shadows, reflections, skybox). Pixels beyond the far
  /// plane, or with no geometry, are 0. Requires K.fx == K.fy (MuJoCo's
  /// projection has square pixels); the principal point may be anywhere.
  models::DepthImage RenderDepth(sim::World& world,
                                 const Eigen::Isometry3d& X_WO,
                                 const models::CameraIntrinsics& K);
  /// RGB image with MuJoCo's lighting (shadows per options), with `text`
  /// drawn over it when given.
  models::RgbImage RenderRgb(sim::World& world, const Eigen::Isometry3d& X_WO,
                             const models::CameraIntrinsics& K,
                             const TextOverlay* text = nullptr);
  /// Per-pixel instance labels (see kLabel* above), via MuJoCo's
  /// segmentation rendering with id colours.
  models::LabelImage RenderLabels(sim::World& world,
                                  const Eigen::Isometry3d& X_WO,
                                  const models::CameraIntrinsics& K);

  /// The bare cost baseline: update the scene, render depth-only and read
  /// the raw depth buffer back (bottom-up, non-linear). For benchmarks.
  void RenderRawDepth(sim::World& world, const Eigen::Isometry3d& X_WO,
                      const models::CameraIntrinsics& K,
                      std::vector<float>* raw);

  /// Converts a raw buffer from RenderRawDepth into metric depth in image
  /// order (flips rows, linearises, 0 for no hit). Reads only the options
  /// fixed at construction, so it may run on another thread while this
  /// renderer draws.
  models::DepthImage LinearizeDepth(const std::vector<float>& raw, int width,
                                    int height) const;
  /// Same, into `out` (its storage is reused between frames).
  void LinearizeDepth(const std::vector<float>& raw, int width, int height,
                      models::DepthImage* out) const;
  /// RenderDepth into `out`, reusing its storage.
  void RenderDepth(sim::World& world, const Eigen::Isometry3d& X_WO,
                   const models::CameraIntrinsics& K, models::DepthImage* out);

  /// GL_RENDERER / GL_VERSION strings of the context, e.g. "llvmpipe ...".
  const std::string& gl_renderer() const { return gl_renderer_; }
  int max_width() const;
  int max_height() const;

 private:
  struct Impl;
  void Prepare(sim::World& world, const Eigen::Isometry3d& X_WO,
               const models::CameraIntrinsics& K, int mode);
  // reads the colour buffer (bottom-up) into the scratch buffer
  void ReadColour(const models::CameraIntrinsics& K);
  std::unique_ptr<Impl> impl_;
  RendererOptions options_;
  std::string gl_renderer_;
};

/// Shared libraries loaded in this process whose file name matches
/// `pattern` (from /proc/self/maps), e.g. "libEGL".
std::vector<std::string> LoadedLibraries(const std::string& pattern);

}  // namespace climb::sensors
