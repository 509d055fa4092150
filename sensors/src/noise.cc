#include "sensors/noise.h"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <stdexcept>
#include <thread>
#include <vector>

#include "models/check.h"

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
// lookup in a table that stays in L1 (variance 1 − 5e-4; tails cut at ±3.5σ)
constexpr int kNormalBits = 12;
constexpr int kNormalSize = 1 << kNormalBits;
constexpr std::uint64_t kNormalMask = kNormalSize - 1;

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
  const auto require = [](bool ok, const char* field, double value,
                          const char* rule) {
    models::RequireField(ok, "sensor.noise", field, value, rule);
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
__attribute__((always_inline)) inline float FastAcos(float x) {
  return std::sqrt(1.0f - x) *
         (1.5707288f + x * (-0.2121144f + x * (0.0742610f - 0.0187293f * x)));
}

// what pass 1 knows about a source pixel: its axial σ (≥ 0), or one of these
constexpr float kNoReturn = -1.0f;
constexpr float kEdge = -2.0f;
constexpr float kGrazing = -3.0f;

struct Geometry {
  float inv_fx, inv_fy, cx, cy, thresh, cos2_grazing;
  float c0, c1, c2, c3;  // axial model, mm
};

// axial σ in metres at depth z with angular term θ²/(π/2 − θ)²
__attribute__((always_inline)) inline float Sigma(const Geometry& g, float z,
                                                  float angular) {
  const float mm =
      g.c0 + z * (g.c1 + g.c2 * z) + g.c3 * z * std::sqrt(z) * angular;
  return std::max(mm, 0.0f) * 1e-3f;
}

// the axial σ (m, ≥ 0) of pixel (u, v), or a flag, from its 4-neighbours'
// depths; branch-free so that the row loop vectorises
__attribute__((always_inline)) inline float SurfaceTerm(
    const Geometry& g, float z, float zl, float zr, float zu, float zd,
    float xl, float xn, float xr, float yu, float yn, float yd) {
  // a depth jump (or a hole) next to the pixel marks a silhouette
  const bool edge =
      (zl <= 0) | (zr <= 0) | (zu <= 0) | (zd <= 0) |
      (std::fabs(zl - z) > g.thresh) | (std::fabs(zr - z) > g.thresh) |
      (std::fabs(zu - z) > g.thresh) | (std::fabs(zd - z) > g.thresh);
  // incidence angle from the normal of the neighbours' back-projections
  const float tx0 = zr * xr - zl * xl, tx1 = (zr - zl) * yn, tx2 = zr - zl;
  const float ty0 = (zd - zu) * xn, ty1 = zd * yd - zu * yu, ty2 = zd - zu;
  const float n0 = tx1 * ty2 - tx2 * ty1, n1 = tx2 * ty0 - tx0 * ty2,
              n2 = tx0 * ty1 - tx1 * ty0;
  const float dot = n0 * xn + n1 * yn + n2;
  const float nn = n0 * n0 + n1 * n1 + n2 * n2, rr = xn * xn + yn * yn + 1.0f;
  const float c2n =
      std::min(dot * dot / std::max(nn * rr, 1e-30f), 1.0f);  // cos²θ
  const float theta = FastAcos(std::sqrt(c2n));
  const float q = theta / std::max(static_cast<float>(M_PI / 2) - theta, 1e-3f);
  float term = Sigma(g, std::max(z, 0.0f), q * q);
  term = c2n < g.cos2_grazing ? kGrazing : term;
  term = edge ? kEdge : term;
  return z > 0 ? term : kNoReturn;
}

// pass 1 over one row: the interior loop is written so that it vectorises
// (locals, restrict pointers, selects instead of branches)
void SurfaceRow(const models::DepthImage& clean, const Geometry& g, int v,
                float* term_row) {
  const int W = clean.width, H = clean.height;
  const float* __restrict z = clean.depth.data() + static_cast<size_t>(v) * W;
  const float* __restrict zu =
      clean.depth.data() + static_cast<size_t>(std::max(v - 1, 0)) * W;
  const float* __restrict zd =
      clean.depth.data() + static_cast<size_t>(std::min(v + 1, H - 1)) * W;
  float* __restrict term = term_row;
  const float yn = (v - g.cy) * g.inv_fy;
  const float yu = (std::max(v - 1, 0) - g.cy) * g.inv_fy;
  const float yd = (std::min(v + 1, H - 1) - g.cy) * g.inv_fy;
  auto at = [&](int u) {
    const int ul = std::max(u - 1, 0), ur = std::min(u + 1, W - 1);
    return SurfaceTerm(g, z[u], z[ul], z[ur], zu[u], zd[u],
                       (ul - g.cx) * g.inv_fx, (u - g.cx) * g.inv_fx,
                       (ur - g.cx) * g.inv_fx, yu, yn, yd);
  };
  term[0] = at(0);
  const Geometry local = g;
  const float inv_fx = g.inv_fx, x0 = -g.cx * g.inv_fx;
  for (int u = 1; u < W - 1; ++u) {
    const float xn = x0 + static_cast<float>(u) * inv_fx;
    term[u] = SurfaceTerm(local, z[u], z[u - 1], z[u + 1], zu[u], zd[u],
                          xn - inv_fx, xn, xn + inv_fx, yu, yn, yd);
  }
  if (W > 1) term[W - 1] = at(W - 1);
}

struct Row {
  const Geometry* g;
  const models::DepthImage* clean;
  const std::vector<float>* term;  // pass 1's result, per pixel
  models::DepthImage* out;
  const NoiseParams* p;
  const float* normal;
  const std::int8_t* lateral;  // 256 pixel offsets with the jitter's law
  float thresh;
  std::uint64_t seed;
};

// pass 2 over one row; each row has its own generator, so the result does
// not depend on how rows are split between threads
void NoiseRow(const Row& r, int v, NoiseSummary* s) {
  const models::DepthImage& clean = *r.clean;
  const NoiseParams& p = *r.p;
  const int W = clean.width, H = clean.height;
  SplitMix64 rng{r.seed ^
                 (0xD1B54A32D192ED03ull * static_cast<std::uint64_t>(v + 1))};
  const bool jitter = p.lateral_sigma_px > 0;
  const std::uint32_t dropout =
      static_cast<std::uint32_t>(p.dropout * 16777216.0);
  const float* term = r.term->data();
  float* dst = r.out->depth.data() + static_cast<size_t>(v) * W;
  for (int u = 0; u < W; ++u) {
    // bits: [0,16) axial normal, [16,24) u jitter, [24,32) v jitter,
    // [40,64) dropout or mixing
    const std::uint64_t bits = rng.Next();
    // lateral jitter: this pixel reports the depth of a nearby pixel
    int su = u, sv = v;
    if (jitter) {
      su = std::clamp(u + r.lateral[(bits >> 16) & 0xff], 0, W - 1);
      sv = std::clamp(v + r.lateral[(bits >> 24) & 0xff], 0, H - 1);
    }
    const size_t src = static_cast<size_t>(sv) * W + su;
    const float t = term[src];
    if (t == kNoReturn) continue;
    ++s->input_returns;
    const float z = clean.depth[src];
    const std::uint32_t high = static_cast<std::uint32_t>(bits >> 40);
    float zo = z, sigma = t;
    if (t == kGrazing) {
      ++s->grazing_dropped;
      continue;
    }
    if (t == kEdge) {
      if (p.drop_flying_pixels) {
        ++s->flying_dropped;
        continue;
      }
      // a mixed pixel: its depth blends with the neighbour across the
      // discontinuity (the most different one with a return); an edge
      // against no return mixes with nothing, so no point is invented
      // behind the silhouette: the pixel is dropped
      float zother = z;
      const int ul = std::max(su - 1, 0), ur = std::min(su + 1, W - 1);
      const int vu = std::max(sv - 1, 0), vd = std::min(sv + 1, H - 1);
      for (float zn : {clean.at(ul, sv), clean.at(ur, sv), clean.at(su, vu),
                       clean.at(su, vd)}) {
        if (zn > 0 && std::fabs(zn - z) > std::fabs(zother - z)) zother = zn;
      }
      if (!(std::fabs(zother - z) > r.thresh)) {
        ++s->flying_dropped;
        continue;
      }
      zo = z + (high * (1.0f / 16777216.0f)) * (zother - z);
      sigma = Sigma(*r.g, zo, 0.0f);
      ++s->flying_mixed;
    } else if (high < dropout) {
      // random dropout from the remaining bits
      ++s->random_dropped;
      continue;
    }
    // axial noise, σ from the Fankhauser model
    zo += sigma * r.normal[bits & kNormalMask];
    dst[u] = zo > 0 ? zo : 0.0f;
  }
}

}  // namespace

models::DepthImage ApplyNoise(const models::DepthImage& clean,
                              const models::CameraIntrinsics& K,
                              const NoiseParams& p, std::uint64_t seed,
                              std::uint64_t frame, NoiseSummary* summary) {
  models::DepthImage out;
  ApplyNoise(clean, K, p, seed, frame, &out, summary);
  return out;
}

void ApplyNoise(const models::DepthImage& clean,
                const models::CameraIntrinsics& K, const NoiseParams& p,
                std::uint64_t seed, std::uint64_t frame,
                models::DepthImage* out, NoiseSummary* summary) {
  NoiseSummary s;
  const int W = clean.width, H = clean.height;
  if (!p.enabled) {
    *out = clean;
    s.input_returns = s.output_returns = clean.ValidCount();
    if (summary) *summary = s;
    return;
  }
  // reuse the caller's storage: fresh megabyte buffers per frame cost page
  // faults that were 40% of the time on this (virtual) machine
  out->width = W;
  out->height = H;
  out->depth.assign(static_cast<size_t>(W) * H, 0.0f);
  // the jitter's pixel offsets: the Gaussian's 256 quantiles, rounded
  std::int8_t lateral[256];
  for (int i = 0; i < 256; ++i) {
    const double o =
        std::round(p.lateral_sigma_px * InverseNormalCdf((i + 0.5) / 256));
    lateral[i] = static_cast<std::int8_t>(std::clamp(o, -100.0, 100.0));
  }
  const double cg = std::cos(p.grazing_angle);
  const Geometry g{static_cast<float>(1.0 / K.fx),
                   static_cast<float>(1.0 / K.fy),
                   static_cast<float>(K.cx),
                   static_cast<float>(K.cy),
                   static_cast<float>(p.flying_pixel_threshold),
                   static_cast<float>(cg * cg),
                   static_cast<float>(p.axial_c0),
                   static_cast<float>(p.axial_c1),
                   static_cast<float>(p.axial_c2),
                   static_cast<float>(p.axial_c3)};
  thread_local std::vector<float> term;
  term.resize(static_cast<size_t>(W) * H);
  const Row row{&g,      &clean,   &term,
                out,     &p,       NormalTable().data(),
                lateral, g.thresh, Mix(seed, frame)};
  // the bottom half of the image on a second thread (two cores here); pass
  // 2 of a row reads pass 1 of its neighbours, so both halves finish pass 1
  // first. Rows have their own generators: the split changes no result.
  float* term_data = term.data();
  const int split = H / 2;
  NoiseSummary s2;
  std::thread worker([&] {
    for (int v = split; v < H; ++v)
      SurfaceRow(clean, g, v, term_data + size_t(v) * W);
  });
  for (int v = 0; v < split; ++v)
    SurfaceRow(clean, g, v, term_data + size_t(v) * W);
  worker.join();
  std::thread worker2([&] {
    for (int v = split; v < H; ++v) NoiseRow(row, v, &s2);
  });
  for (int v = 0; v < split; ++v) NoiseRow(row, v, &s);
  worker2.join();
  s.input_returns += s2.input_returns;
  s.grazing_dropped += s2.grazing_dropped;
  s.flying_dropped += s2.flying_dropped;
  s.flying_mixed += s2.flying_mixed;
  s.random_dropped += s2.random_dropped;
  s.output_returns = out->ValidCount();
  if (summary) *summary = s;
}

}  // namespace climb::sensors
