#include "sensors/noise.h"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <stdexcept>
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

models::DepthImage ApplyNoise(const models::DepthImage& clean,
                              const models::CameraIntrinsics& K,
                              const NoiseParams& p, std::uint64_t seed,
                              std::uint64_t frame, NoiseSummary* summary) {
  NoiseSummary s;
  const int W = clean.width, H = clean.height;
  models::DepthImage out(W, H);
  if (!p.enabled) {
    out = clean;
    s.input_returns = s.output_returns = clean.ValidCount();
    if (summary) *summary = s;
    return out;
  }
  const std::vector<float>& normal = NormalTable();
  SplitMix64 rng{Mix(seed, frame)};
  const float thresh = static_cast<float>(p.flying_pixel_threshold);
  const float cos_grazing = static_cast<float>(std::cos(p.grazing_angle));
  const float lateral = static_cast<float>(p.lateral_sigma_px);
  const float inv_fx = static_cast<float>(1.0 / K.fx),
              inv_fy = static_cast<float>(1.0 / K.fy);
  const float cx = static_cast<float>(K.cx), cy = static_cast<float>(K.cy);
  const std::uint64_t mask = kNormalSize - 1;

  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      // lateral jitter: this pixel reports the depth of a nearby pixel
      int su = u, sv = v;
      if (lateral > 0) {
        const std::uint64_t r = rng.Next();
        su = std::clamp(
            u + static_cast<int>(std::lround(lateral * normal[r & mask])), 0,
            W - 1);
        sv = std::clamp(v + static_cast<int>(std::lround(
                                lateral * normal[(r >> 16) & mask])),
                        0, H - 1);
      }
      const float z = clean.at(su, sv);
      if (!(z > 0)) continue;
      ++s.input_returns;
      // 4-neighbours: a depth jump marks a silhouette (flying pixels there)
      const int ul = std::max(su - 1, 0), ur = std::min(su + 1, W - 1);
      const int vu = std::max(sv - 1, 0), vd = std::min(sv + 1, H - 1);
      const float zl = clean.at(ul, sv), zr = clean.at(ur, sv);
      const float zu = clean.at(su, vu), zd = clean.at(su, vd);
      float zfar = z;
      bool edge = false;
      for (float zn : {zl, zr, zu, zd}) {
        if (!(zn > 0) || std::abs(zn - z) > thresh) {
          edge = true;
          if (zn > zfar) zfar = zn;
        }
      }
      float zo = z;
      if (edge) {
        if (p.drop_flying_pixels) {
          ++s.flying_dropped;
          continue;
        }
        // a mixed pixel: somewhere between the near and the far surface
        // (towards the background when there is no far return)
        const float far = zfar > z ? zfar : z + 4 * thresh;
        zo = z + rng.Uniform() * (far - z);
        ++s.flying_mixed;
      }
      // incidence angle from the surface normal of the neighbourhood
      float theta = 0.0f;
      if (!edge) {
        const float xn = (su - cx) * inv_fx, yn = (sv - cy) * inv_fy;
        const float dxl = (ul - cx) * inv_fx, dxr = (ur - cx) * inv_fx;
        const float dyu = (vu - cy) * inv_fy, dyd = (vd - cy) * inv_fy;
        // tangent vectors in O from the neighbours' back-projections
        const float tx[3] = {zr * dxr - zl * dxl, zr * yn - zl * yn, zr - zl};
        const float ty[3] = {zd * xn - zu * xn, zd * dyd - zu * dyu, zd - zu};
        const float n[3] = {tx[1] * ty[2] - tx[2] * ty[1],
                            tx[2] * ty[0] - tx[0] * ty[2],
                            tx[0] * ty[1] - tx[1] * ty[0]};
        const float ray[3] = {xn, yn, 1.0f};
        const float nn = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        const float rn = std::sqrt(xn * xn + yn * yn + 1.0f);
        if (nn > 0) {
          const float c =
              std::abs(n[0] * ray[0] + n[1] * ray[1] + n[2] * ray[2]) /
              (nn * rn);
          if (c < cos_grazing) {
            ++s.grazing_dropped;
            continue;
          }
          theta = std::acos(std::min(c, 1.0f));
        }
      }
      const float sigma = static_cast<float>(AxialSigma(p, zo, theta));
      const std::uint64_t r = rng.Next();
      zo += sigma * normal[r & mask];
      // random dropout from the remaining bits
      if (p.dropout > 0 &&
          static_cast<double>(r >> 40) * (1.0 / 16777216.0) < p.dropout) {
        ++s.random_dropped;
        continue;
      }
      out.at(u, v) = zo > 0 ? zo : 0.0f;
    }
  }
  s.output_returns = out.ValidCount();
  if (summary) *summary = s;
  return out;
}

}  // namespace climb::sensors
