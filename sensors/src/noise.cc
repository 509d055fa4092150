#include "sensors/noise.h"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <stdexcept>
#include <thread>
#include <vector>

namespace climb::sensors {
namespace {

// splitmix64: a small, fast generator whose output is the same everywhere
// (std:: distributions differ between standard libraries)
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t Next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // uniform in [0, 1) from the top 24 bits
  float Uniform() {
    return static_cast<float>(Next() >> 40) * (1.0f / 16777216.0f);
  }
};

// standard normal quantiles at (i + 0.5)/N: a standard normal sample is one
// table lookup (variance 1 − 4e-5; tails cut at ±4.4σ)
constexpr int kNormalBits = 16;
constexpr int kNormalSize = 1 << kNormalBits;

double InverseNormalCdf(double p) {
  // Acklam's rational approximation, refined by one Halley step on erfc
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                             -2.759285104469687e+02, 1.383577518672690e+02,
                             -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                             -1.556989798598866e+02, 6.680131188771972e+01,
                             -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                             -2.400758277161838e+00, -2.549732539343734e+00,
                             4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                             2.445134137142996e+00, 3.754408661907416e+00};
  double x;
  if (p < 0.02425) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p > 1 - 0.02425) {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) *
        q / (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

const std::vector<float>& NormalTable() {
  static const std::vector<float> table = [] {
    std::vector<float> t(kNormalSize);
    for (int i = 0; i < kNormalSize; ++i) {
      t[i] = static_cast<float>(InverseNormalCdf((i + 0.5) / kNormalSize));
    }
    return t;
  }();
  return table;
}

std::uint64_t Mix(std::uint64_t seed, std::uint64_t frame) {
  SplitMix64 g{seed * 0x2545F4914F6CDD1Dull ^ (frame + 0x632BE59BD9B4E019ull)};
  return g.Next();
}

}  // namespace

void ValidateNoise(const NoiseParams& p) {
  auto require = [](bool ok, const char* field, double value,
                    const char* rule) {
    if (!ok) {
      throw std::invalid_argument(
          fmt::format("sensor.noise.{} = {} is not allowed; expected {}", field,
                      value, rule));
    }
  };
  if (p.model != "kinect2") {
    throw std::invalid_argument(fmt::format(
        "sensor.noise.model = '{}' is not allowed; expected 'kinect2'",
        p.model));
  }
  require(std::isfinite(p.axial_c0), "axial_c0", p.axial_c0,
          "a finite number (mm)");
  require(std::isfinite(p.axial_c1), "axial_c1", p.axial_c1,
          "a finite number (mm/m)");
  require(std::isfinite(p.axial_c2), "axial_c2", p.axial_c2,
          "a finite number (mm/m²)");
  require(std::isfinite(p.axial_c3) && p.axial_c3 >= 0, "axial_c3", p.axial_c3,
          "a finite number >= 0");
  require(std::isfinite(p.lateral_sigma_px) && p.lateral_sigma_px >= 0 &&
              p.lateral_sigma_px <= 10,
          "lateral_sigma_px", p.lateral_sigma_px, "0..10 pixels");
  require(p.grazing_angle > 0 && p.grazing_angle <= M_PI / 2, "grazing_angle",
          p.grazing_angle, "0 < angle <= pi/2 rad");
  require(
      std::isfinite(p.flying_pixel_threshold) && p.flying_pixel_threshold > 0,
      "flying_pixel_threshold", p.flying_pixel_threshold, "> 0 m");
  require(p.dropout >= 0 && p.dropout < 1, "dropout", p.dropout,
          "0 <= dropout < 1");
}

double AxialSigma(const NoiseParams& p, double z, double theta) {
  const double t = std::min(theta, M_PI / 2 - 1e-3);
  const double angular = t * t / ((M_PI / 2 - t) * (M_PI / 2 - t));
  const double mm = p.axial_c0 + p.axial_c1 * z + p.axial_c2 * z * z +
                    p.axial_c3 * z * std::sqrt(z) * angular;
  return std::max(mm, 0.0) * 1e-3;
}

size_t ApplyRangeLimits(models::DepthImage* depth, double min_range,
                        double max_range) {
  size_t cleared = 0;
  const float lo = static_cast<float>(min_range),
              hi = static_cast<float>(max_range);
  for (float& z : depth->depth) {
    if (z > 0 && (z < lo || z > hi)) {
      z = 0;
      ++cleared;
    }
  }
  return cleared;
}

namespace {

// acos on [0, 1] (Abramowitz & Stegun 4.4.45, |error| < 7e-5 rad)
inline float FastAcos(float x) {
  return std::sqrt(1.0f - x) *
         (1.5707288f + x * (-0.2121144f + x * (0.0742610f - 0.0187293f * x)));
}

struct Row {
  const models::DepthImage* clean;
  models::DepthImage* out;
  const NoiseParams* p;
  const float* normal;
  const std::int8_t* lateral;  // 256 pixel offsets with the jitter's law
  float inv_fx, inv_fy, cx, cy, thresh, cos2_grazing;
  std::uint64_t seed;
};

// one image row; each row has its own generator, so the result does not
// depend on how rows are split between threads
void NoiseRow(const Row& r, int v, NoiseSummary* s) {
  const models::DepthImage& clean = *r.clean;
  const NoiseParams& p = *r.p;
  const int W = clean.width, H = clean.height;
  SplitMix64 rng{r.seed ^
                 (0xD1B54A32D192ED03ull * static_cast<std::uint64_t>(v + 1))};
  const bool jitter = p.lateral_sigma_px > 0;
  const float c0 = static_cast<float>(p.axial_c0),
              c1 = static_cast<float>(p.axial_c1);
  const float c2 = static_cast<float>(p.axial_c2),
              c3 = static_cast<float>(p.axial_c3);
  const float half_pi = static_cast<float>(M_PI / 2);
  const std::uint32_t dropout =
      static_cast<std::uint32_t>(p.dropout * 16777216.0);
  float* dst = r.out->depth.data() + static_cast<size_t>(v) * W;
  for (int u = 0; u < W; ++u) {
    // bits: [0,16) axial normal, [16,24) u jitter, [24,32) v jitter,
    // [40,64) dropout and mixing
    const std::uint64_t bits = rng.Next();
    // lateral jitter: this pixel reports the depth of a nearby pixel
    int su = u, sv = v;
    if (jitter) {
      su = std::clamp(u + r.lateral[(bits >> 16) & 0xff], 0, W - 1);
      sv = std::clamp(v + r.lateral[(bits >> 24) & 0xff], 0, H - 1);
    }
    const float z = clean.at(su, sv);
    if (!(z > 0)) continue;
    ++s->input_returns;
    // 4-neighbours: a depth jump marks a silhouette (flying pixels there)
    const int ul = std::max(su - 1, 0), ur = std::min(su + 1, W - 1);
    const int vu = std::max(sv - 1, 0), vd = std::min(sv + 1, H - 1);
    const float zl = clean.at(ul, sv), zr = clean.at(ur, sv);
    const float zu = clean.at(su, vu), zd = clean.at(su, vd);
    float zfar = z;
    bool edge = false;
    for (float zn : {zl, zr, zu, zd}) {
      if (!(zn > 0) || std::abs(zn - z) > r.thresh) {
        edge = true;
        if (zn > zfar) zfar = zn;
      }
    }
    const std::uint32_t high = static_cast<std::uint32_t>(bits >> 40);
    float zo = z;
    float angular = 0.0f;
    if (edge) {
      if (p.drop_flying_pixels) {
        ++s->flying_dropped;
        continue;
      }
      // a mixed pixel: somewhere between the near and the far surface
      // (towards the background when there is no far return)
      const float far = zfar > z ? zfar : z + 4 * r.thresh;
      zo = z + (high * (1.0f / 16777216.0f)) * (far - z);
      ++s->flying_mixed;
    } else {
      // incidence angle from the normal of the neighbours' back-projections
      const float xn = (su - r.cx) * r.inv_fx, yn = (sv - r.cy) * r.inv_fy;
      const float xl = (ul - r.cx) * r.inv_fx, xr = (ur - r.cx) * r.inv_fx;
      const float yu = (vu - r.cy) * r.inv_fy, yd = (vd - r.cy) * r.inv_fy;
      const float tx0 = zr * xr - zl * xl, tx1 = (zr - zl) * yn, tx2 = zr - zl;
      const float ty0 = (zd - zu) * xn, ty1 = zd * yd - zu * yu, ty2 = zd - zu;
      const float n0 = tx1 * ty2 - tx2 * ty1, n1 = tx2 * ty0 - tx0 * ty2,
                  n2 = tx0 * ty1 - tx1 * ty0;
      const float dot = n0 * xn + n1 * yn + n2;
      const float nn = n0 * n0 + n1 * n1 + n2 * n2,
                  rr = xn * xn + yn * yn + 1.0f;
      if (nn > 0) {
        const float c2n = dot * dot / (nn * rr);  // cos²θ
        if (c2n < r.cos2_grazing) {
          ++s->grazing_dropped;
          continue;
        }
        const float theta = FastAcos(std::min(std::sqrt(c2n), 1.0f));
        const float q = theta / std::max(half_pi - theta, 1e-3f);
        angular = q * q;
      }
    }
    // axial noise, σ from the Fankhauser model
    const float sigma_mm =
        c0 + zo * (c1 + c2 * zo) + c3 * zo * std::sqrt(zo) * angular;
    zo += std::max(sigma_mm, 0.0f) * 1e-3f * r.normal[bits & 0xffff];
    // random dropout from the remaining bits
    if (high < dropout && !edge) {
      ++s->random_dropped;
      continue;
    }
    dst[u] = zo > 0 ? zo : 0.0f;
  }
}

}  // namespace

models::DepthImage ApplyNoise(const models::DepthImage& clean,
                              const models::CameraIntrinsics& K,
                              const NoiseParams& p, std::uint64_t seed,
                              std::uint64_t frame, NoiseSummary* summary) {
  NoiseSummary s;
  const int W = clean.width, H = clean.height;
  if (!p.enabled) {
    s.input_returns = s.output_returns = clean.ValidCount();
    if (summary) *summary = s;
    return clean;
  }
  models::DepthImage out(W, H);
  // the jitter's pixel offsets: the Gaussian's 256 quantiles, rounded
  std::int8_t lateral[256];
  for (int i = 0; i < 256; ++i) {
    const double o =
        std::round(p.lateral_sigma_px * InverseNormalCdf((i + 0.5) / 256));
    lateral[i] = static_cast<std::int8_t>(std::clamp(o, -100.0, 100.0));
  }
  const double cg = std::cos(p.grazing_angle);
  const Row row{&clean,
                &out,
                &p,
                NormalTable().data(),
                lateral,
                static_cast<float>(1.0 / K.fx),
                static_cast<float>(1.0 / K.fy),
                static_cast<float>(K.cx),
                static_cast<float>(K.cy),
                static_cast<float>(p.flying_pixel_threshold),
                static_cast<float>(cg * cg),
                Mix(seed, frame)};
  // two halves of the image on two threads (the machine has two cores)
  NoiseSummary s2;
  const int split = H / 2;
  std::thread worker([&] {
    for (int v = split; v < H; ++v) NoiseRow(row, v, &s2);
  });
  for (int v = 0; v < split; ++v) NoiseRow(row, v, &s);
  worker.join();
  s.input_returns += s2.input_returns;
  s.grazing_dropped += s2.grazing_dropped;
  s.flying_dropped += s2.flying_dropped;
  s.flying_mixed += s2.flying_mixed;
  s.random_dropped += s2.random_dropped;
  s.output_returns = out.ValidCount();
  if (summary) *summary = s;
  return out;
}

}  // namespace climb::sensors
