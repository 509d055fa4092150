#include "sensors/renderer.h"

#include <GL/osmesa.h>
#include <fmt/format.h>
#include <mujoco/mujoco.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <fstream>
#include <mutex>
#include <set>

#include "models/check.h"

namespace climb::sensors {
namespace {

enum Mode { kDepth = 0, kRgb = 1, kLabels = 2 };

constexpr int kPbufferSize = 16;  // MuJoCo renders into its own framebuffer

}  // namespace

void RendererOptions::Validate() const {
  const char* s = "RendererOptions";
  models::RequireField(std::isfinite(near) && near > 0, s, "near", near,
                       "0 < near < far (metres)");
  models::RequireField(std::isfinite(far) && far > near, s, "far", far,
                       fmt::format("far > near = {} (metres)", near));
}

struct Renderer::Impl {
  OSMesaContext osmesa{nullptr};
  std::vector<unsigned char> pbuffer;
  const mjModel* model{nullptr};
  mjvScene scene;
  mjvOption option;
  mjvCamera camera;
  mjrContext context;
  bool scene_made{false};
  bool context_made{false};
  std::vector<unsigned char> rgb;  // read-back scratch
  std::vector<float> depth;

  ~Impl() {
    if (context_made) mjr_freeContext(&context);
    if (scene_made) mjv_freeScene(&scene);
    if (osmesa) {
      OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);  // unbind before destroying
      OSMesaDestroyContext(osmesa);
    }
  }
};

Renderer::Renderer(const sim::World& world, const RendererOptions& options)
    : impl_(std::make_unique<Impl>()), options_(options) {
  options_.Validate();
  // an OSMesa context current on a tiny buffer; MuJoCo draws off-screen
  impl_->osmesa = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!impl_->osmesa)
    throw RenderError("OSMesaCreateContextExt failed (libosmesa6)");
  impl_->pbuffer.resize(kPbufferSize * kPbufferSize * 4);
  if (!OSMesaMakeCurrent(impl_->osmesa, impl_->pbuffer.data(), GL_UNSIGNED_BYTE,
                         kPbufferSize, kPbufferSize)) {
    throw RenderError("OSMesaMakeCurrent failed");
  }
  const char* renderer =
      reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  gl_renderer_ = fmt::format("{} (OpenGL {})", renderer ? renderer : "?",
                             version ? version : "?");
  static std::once_flag logged;
  std::call_once(logged,
                 [&] { spdlog::info("OSMesa GL renderer: {}", gl_renderer_); });

  impl_->model = world.model();
  mjv_defaultScene(&impl_->scene);
  mjv_makeScene(impl_->model, &impl_->scene, 4000);
  impl_->scene_made = true;
  mjv_defaultOption(&impl_->option);
  // sites (grasp centres) are markers, not surfaces a sensor sees
  for (int i = 0; i < mjNGROUP; ++i) impl_->option.sitegroup[i] = 0;
  mjv_defaultCamera(&impl_->camera);
  mjr_defaultContext(&impl_->context);
  try {
    mjr_makeContext(impl_->model, &impl_->context, mjFONTSCALE_100);
  } catch (const std::exception& e) {
    throw RenderError(fmt::format("mjr_makeContext failed: {}", e.what()));
  }
  impl_->context_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &impl_->context);
  if (impl_->context.currentBuffer != mjFB_OFFSCREEN) {
    throw RenderError("MuJoCo could not select its off-screen framebuffer");
  }
}

Renderer::~Renderer() = default;

int Renderer::max_width() const { return impl_->context.offWidth; }
int Renderer::max_height() const { return impl_->context.offHeight; }

void Renderer::Prepare(sim::World& world, const Eigen::Isometry3d& X_WO,
                       const models::CameraIntrinsics& K, int mode) {
  K.Validate();
  if (world.model() != impl_->model) {
    throw RenderError(
        "Renderer: the world is not the one this renderer was made for");
  }
  if (K.width > impl_->context.offWidth ||
      K.height > impl_->context.offHeight) {
    throw RenderError(fmt::format(
        "requested image {}x{} is larger than the off-screen buffer {}x{}; "
        "raise the "
        "scene's off-screen size (<visual><global offwidth offheight>, "
        "SceneOptions.offscreen_width/height)",
        K.width, K.height, impl_->context.offWidth, impl_->context.offHeight));
  }
  if (std::abs(K.fx - K.fy) > 1e-6 * K.fy) {
    throw RenderError(
        fmt::format("intrinsics fx = {} and fy = {} differ; MuJoCo's "
                    "projection needs square pixels",
                    K.fx, K.fy));
  }
  if (!X_WO.matrix().allFinite())
    throw RenderError("camera pose X_WO is not finite");

  mjvScene& scn = impl_->scene;
  mjv_updateScene(impl_->model, world.data(), &impl_->option, nullptr,
                  &impl_->camera, mjCAT_ALL, &scn);
  const bool rgb = mode == kRgb;
  scn.flags[mjRND_SHADOW] = rgb && options_.rgb_shadows;
  scn.flags[mjRND_REFLECTION] = rgb && options_.rgb_shadows;
  scn.flags[mjRND_SKYBOX] = rgb;
  scn.flags[mjRND_SEGMENT] = mode == kLabels;
  scn.flags[mjRND_IDCOLOR] = mode == kLabels;

  // the GL camera from the optical frame: forward = +z_O, up = −y_O; the
  // frustum at the near plane covers pixel edges −0.5 .. W−0.5 (MuJoCo sets
  // left/right from the aspect ratio around frustum_center)
  const double n = options_.near;
  const Eigen::Vector3d p = X_WO.translation();
  const Eigen::Vector3d forward = X_WO.linear().col(2);
  const Eigen::Vector3d up = -X_WO.linear().col(1);
  for (int e = 0; e < 2; ++e) {
    mjvGLCamera& c = scn.camera[e];
    for (int i = 0; i < 3; ++i) {
      c.pos[i] = static_cast<float>(p[i]);
      c.forward[i] = static_cast<float>(forward[i]);
      c.up[i] = static_cast<float>(up[i]);
    }
    c.frustum_near = static_cast<float>(n);
    c.frustum_far = static_cast<float>(options_.far);
    c.frustum_top = static_cast<float>(n * (K.cy + 0.5) / K.fy);
    c.frustum_bottom = static_cast<float>(-n * (K.height - 0.5 - K.cy) / K.fy);
    c.frustum_center =
        static_cast<float>(n * (0.5 * (K.width - 1) - K.cx) / K.fx);
  }
  const mjrRect viewport{0, 0, K.width, K.height};
  mjr_render(viewport, &scn, &impl_->context);
}

void Renderer::RenderRawDepth(sim::World& world, const Eigen::Isometry3d& X_WO,
                              const models::CameraIntrinsics& K,
                              std::vector<float>* raw) {
  Prepare(world, X_WO, K, kDepth);
  raw->resize(static_cast<size_t>(K.width) * K.height);
  mjr_readPixels(nullptr, raw->data(), mjrRect{0, 0, K.width, K.height},
                 &impl_->context);
}

models::DepthImage Renderer::LinearizeDepth(const std::vector<float>& raw,
                                            int width, int height) const {
  models::DepthImage out;
  LinearizeDepth(raw, width, height, &out);
  return out;
}

void Renderer::LinearizeDepth(const std::vector<float>& raw, int width,
                              int height, models::DepthImage* out) const {
  // z = n / (1 − d (1 − n/f)) for GL depth d in [0, 1]; d = 1 is no hit.
  // Rows come back bottom-up: row v of the image is GL row height − 1 − v.
  out->width = width;
  out->height = height;
  out->depth.resize(static_cast<size_t>(width) * height);
  const float n = static_cast<float>(options_.near);
  const float k = static_cast<float>(1.0 - options_.near / options_.far);
  for (int v = 0; v < height; ++v) {
    const float* src = raw.data() + static_cast<size_t>(height - 1 - v) * width;
    float* dst = out->depth.data() + static_cast<size_t>(v) * width;
    for (int u = 0; u < width; ++u) {
      const float d = src[u];
      dst[u] = d < 1.0f ? n / (1.0f - d * k) : 0.0f;
    }
  }
}

models::DepthImage Renderer::RenderDepth(sim::World& world,
                                         const Eigen::Isometry3d& X_WO,
                                         const models::CameraIntrinsics& K) {
  models::DepthImage out;
  RenderDepth(world, X_WO, K, &out);
  return out;
}

void Renderer::RenderDepth(sim::World& world, const Eigen::Isometry3d& X_WO,
                           const models::CameraIntrinsics& K,
                           models::DepthImage* out) {
  RenderRawDepth(world, X_WO, K, &impl_->depth);
  LinearizeDepth(impl_->depth, K.width, K.height, out);
}

void Renderer::ReadColour(const models::CameraIntrinsics& K) {
  impl_->rgb.resize(static_cast<size_t>(K.width) * K.height * 3);
  mjr_readPixels(impl_->rgb.data(), nullptr, mjrRect{0, 0, K.width, K.height},
                 &impl_->context);
}

models::RgbImage Renderer::RenderRgb(sim::World& world,
                                     const Eigen::Isometry3d& X_WO,
                                     const models::CameraIntrinsics& K,
                                     const TextOverlay* text) {
  Prepare(world, X_WO, K, kRgb);
  if (text) {
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, mjrRect{0, 0, K.width, K.height},
                text->labels.c_str(), text->values.c_str(), &impl_->context);
  }
  ReadColour(K);
  models::RgbImage out;
  out.width = K.width;
  out.height = K.height;
  out.rgb.resize(impl_->rgb.size());
  const size_t row = static_cast<size_t>(K.width) * 3;
  for (int v = 0; v < K.height; ++v) {
    std::copy_n(impl_->rgb.data() + (K.height - 1 - v) * row, row,
                out.rgb.data() + v * row);
  }
  return out;
}

models::LabelImage Renderer::RenderLabels(sim::World& world,
                                          const Eigen::Isometry3d& X_WO,
                                          const models::CameraIntrinsics& K) {
  Prepare(world, X_WO, K, kLabels);
  ReadColour(K);
  // segid + 1 is drawn as the colour r + 256 g + 65536 b; map each scene geom
  // to its label
  const mjvScene& scn = impl_->scene;
  std::vector<std::uint16_t> label_of_segid(scn.ngeom, kLabelOther);
  for (int i = 0; i < scn.ngeom; ++i) {
    const mjvGeom& g = scn.geoms[i];
    if (g.segid < 0 || g.segid >= scn.ngeom) continue;
    std::uint16_t label = kLabelOther;
    if (g.objtype == mjOBJ_GEOM) {
      using Kind = sim::World::GeomKind;
      const sim::World::GeomInfo info = world.Geom(g.objid);
      switch (info.kind) {
        case Kind::kMember:
          label = static_cast<std::uint16_t>(info.index + 1);
          break;
        case Kind::kLinker:
          label = static_cast<std::uint16_t>(kLabelLinkerBase + info.index);
          break;
        case Kind::kGround:
          label = kLabelGround;
          break;
        case Kind::kRobot:
        case Kind::kGripper1:
        case Kind::kGripper2:
          label = static_cast<std::uint16_t>(kLabelRobotBase + info.index);
          break;
        default:
          break;
      }
    }
    label_of_segid[g.segid] = label;
  }
  models::LabelImage out;
  out.width = K.width;
  out.height = K.height;
  out.label.assign(static_cast<size_t>(K.width) * K.height, 0);
  for (int v = 0; v < K.height; ++v) {
    const unsigned char* src =
        impl_->rgb.data() + static_cast<size_t>(K.height - 1 - v) * K.width * 3;
    for (int u = 0; u < K.width; ++u) {
      const int id = src[3 * u] + 256 * src[3 * u + 1] + 65536 * src[3 * u + 2];
      if (id > 0 && id - 1 < static_cast<int>(label_of_segid.size())) {
        out.label[static_cast<size_t>(v) * K.width + u] =
            label_of_segid[id - 1];
      }
    }
  }
  return out;
}

std::vector<std::string> LoadedLibraries(const std::string& pattern) {
  std::ifstream maps("/proc/self/maps");
  std::set<std::string> found;
  std::string line;
  while (std::getline(maps, line)) {
    const auto slash = line.find('/');
    if (slash == std::string::npos) continue;
    const std::string path = line.substr(slash);
    const std::string file = path.substr(path.rfind('/') + 1);
    if (file.find(pattern) != std::string::npos) found.insert(path);
  }
  return {found.begin(), found.end()};
}

}  // namespace climb::sensors
