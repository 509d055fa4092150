#include "sensors/noise.h"

#include <fmt/format.h>
#include <immintrin.h>

#include <array>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "models/check.h"
#include "worker.h"

namespace climb::sensors {
namespace {

// splitmix64: a small, fast generator whose output is the same everywhere
// (std:: distributions differ between standard libraries). Its state only
// ever grows by kGamma, so output k of a stream is SplitMix(state + k γ):
// the noise loops compute each pixel's output from its index, with no state
// carried from pixel to pixel, and vectorise.
constexpr std::uint64_t kGamma = 0x9E3779B97F4A7C15ull;
constexpr std::uint64_t kMix1 = 0xBF58476D1CE4E5B9ull;
constexpr std::uint64_t kMix2 = 0x94D049BB133111EBull;

__attribute__((always_inline)) inline std::uint64_t SplitMix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * kMix1;
  z = (z ^ (z >> 27)) * kMix2;
  return z ^ (z >> 31);
}

struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t Next() { return SplitMix(state += kGamma); }
  // uniform in [0, 1) from the top 24 bits
  float Uniform() {
    return static_cast<float>(Next() >> 40) * (1.0f / 16777216.0f);
  }
};

// standard normal quantiles at (i + 0.5)/N: a standard normal sample is one
// lookup in a table that stays in L1 (variance 1 − 5e-4; tails cut at ±3.5σ)
constexpr int kNormalBits = 12;
constexpr int kNormalSize = 1 << kNormalBits;
constexpr std::uint32_t kNormalMask = kNormalSize - 1;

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
  const char* s = "sensor.noise";
  models::RequireField(p.model == "kinect2" || p.model == "stereo", s, "model",
                       p.model, "'kinect2' or 'stereo'");
  models::RequireField(std::isfinite(p.stereo_baseline) &&
                           p.stereo_baseline > 0 && p.stereo_baseline <= 1,
                       s, "stereo_baseline", p.stereo_baseline, "0 < b <= 1 m");
  models::RequireField(std::isfinite(p.stereo_subpixel) &&
                           p.stereo_subpixel >= 0 && p.stereo_subpixel <= 5,
                       s, "stereo_subpixel", p.stereo_subpixel, "0..5 pixels");
  models::RequireField(std::isfinite(p.axial_c0), s, "axial_c0", p.axial_c0,
                       "a finite number (mm)");
  models::RequireField(std::isfinite(p.axial_c1), s, "axial_c1", p.axial_c1,
                       "a finite number (mm/m)");
  models::RequireField(std::isfinite(p.axial_c2), s, "axial_c2", p.axial_c2,
                       "a finite number (mm/m²)");
  models::RequireField(std::isfinite(p.axial_c3) && p.axial_c3 >= 0, s,
                       "axial_c3", p.axial_c3, "a finite number >= 0");
  models::RequireField(std::isfinite(p.lateral_sigma_px) &&
                           p.lateral_sigma_px >= 0 && p.lateral_sigma_px <= 10,
                       s, "lateral_sigma_px", p.lateral_sigma_px,
                       "0..10 pixels");
  models::RequireField(p.grazing_angle > 0 && p.grazing_angle <= M_PI / 2, s,
                       "grazing_angle", p.grazing_angle,
                       "0 < angle <= pi/2 rad");
  models::RequireField(
      std::isfinite(p.flying_pixel_threshold) && p.flying_pixel_threshold > 0,
      s, "flying_pixel_threshold", p.flying_pixel_threshold, "> 0 m");
  models::RequireField(p.dropout >= 0 && p.dropout < 1, s, "dropout", p.dropout,
                       "0 <= dropout < 1");
}

NoiseParams NoiseParams::NearRangeStereo() {
  NoiseParams p;
  p.model = "stereo";
  // a stereo matcher's disparity noise shows as depth noise only: no
  // pixel-position jitter beyond the Kinect's; its dropout is of the same
  // order (texture-less patches are filled by the projector's pattern)
  p.lateral_sigma_px = 0.3;
  p.flying_pixel_threshold = 0.01;  // at 10–50 cm, 1 cm is an edge
  return p;
}

AxialModel AxialCoefficients(const NoiseParams& p,
                             const models::CameraIntrinsics& K) {
  if (p.model == "stereo")
    return {0, 0, 1e3 * p.stereo_subpixel / (K.fx * p.stereo_baseline), 0};
  return {p.axial_c0, p.axial_c1, p.axial_c2, p.axial_c3};
}

double AxialSigma(const NoiseParams& p, const models::CameraIntrinsics& K,
                  double z, double theta) {
  const AxialModel c = AxialCoefficients(p, K);
  const double t = std::min(theta, M_PI / 2 - 1e-3);
  const double angular = t * t / ((M_PI / 2 - t) * (M_PI / 2 - t));
  const double mm =
      c.c0 + c.c1 * z + c.c2 * z * z + c.c3 * z * std::sqrt(z) * angular;
  return std::max(mm, 0.0) * 1e-3;
}

size_t ApplyRangeLimits(models::DepthImage* depth, double min_range,
                        double max_range) {
  // branch-free, so that it vectorises
  size_t cleared = 0;
  const float lo = static_cast<float>(min_range),
              hi = static_cast<float>(max_range);
  for (float& z : depth->depth) {
    const bool out = (z > 0) & ((z < lo) | (z > hi));
    z = out ? 0.0f : z;
    cleared += out;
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
// (locals, restrict pointers, selects instead of branches), and compiled
// twice: with AVX2 (8 lanes) for the machines that have it, chosen when the
// program loads, and for the baseline x86-64 (4 lanes). Neither contracts to
// FMA, so both give the same bits.
__attribute__((target_clones("avx2", "default"))) void SurfaceRow(
    const models::DepthImage& clean, const Geometry& g, int v,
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
  const float* term;  // pass 1's result, per pixel
  models::DepthImage* out;
  const NoiseParams* p;
  const float* normal;
  const std::int32_t* lateral;  // 256 pixel offsets with the jitter's law
  // the same offsets as a step function of the index (they never fall):
  // lateral[i] = lateral[0] + #{k : i >= steps[k]}, when there are at most
  // 8 steps (σ below about 1.55 px); n_steps = -1 otherwise
  int n_steps;
  std::int32_t steps[8];
  float thresh;
  std::uint64_t seed;
};

// A pixel's random bits: output u + 1 of its row's splitmix64 stream, as
// its low (a) and high (b) 32 bits. a: [0,12) axial normal, [16,24) u
// jitter, [24,32) v jitter; b: [8,32) dropout or mixing.
__attribute__((always_inline)) inline void PixelBits(std::uint64_t row_state,
                                                     int u, std::uint32_t* a,
                                                     std::uint32_t* b) {
  const std::uint64_t bits =
      SplitMix(row_state + kGamma * static_cast<std::uint64_t>(u + 1));
  *a = static_cast<std::uint32_t>(bits);
  *b = static_cast<std::uint32_t>(bits >> 32);
}

// what pass 2's main loop counts over a row
struct Counts {
  std::int32_t returns{0}, grazing{0}, dropped{0}, kept{0}, edges{0};
};

// pass 2's main loop over pixels [u0, u1) of row v, one at a time: noise,
// jitter, dropout, and each pixel's pass-1 flag into `flag` (edges are
// handled after). No branch and no state carried between pixels.
template <bool kJitter>
void NoisePixels(const Row& r, std::uint64_t key, int v, int u0, int u1,
                 float* __restrict flag, Counts* c) {
  const int W = r.clean->width, H = r.clean->height;
  const std::uint32_t dropout =
      static_cast<std::uint32_t>(r.p->dropout * 16777216.0);
  const float* __restrict term = r.term;
  const float* __restrict depth = r.clean->depth.data();
  float* __restrict dst = r.out->depth.data() + static_cast<size_t>(v) * W;
  for (int u = u0; u < u1; ++u) {
    std::uint32_t a, b;
    PixelBits(key, u, &a, &b);
    // lateral jitter: this pixel reports the depth of a nearby pixel
    int su = u, sv = v;
    if (kJitter) {
      su = std::clamp(u + r.lateral[(a >> 16) & 0xff], 0, W - 1);
      sv = std::clamp(v + r.lateral[a >> 24], 0, H - 1);
    }
    const int src = sv * W + su;
    const float t = term[src];
    const bool surface = t >= 0;
    const bool drop = (b >> 8) < dropout;
    // axial noise, σ from the Fankhauser model (meaningless off a surface,
    // where it is not kept); a product then a sum, as the AVX2 loop does
    const float zo = depth[src] + t * r.normal[a & kNormalMask];
    const bool keep = surface & !drop & (zo > 0);
    dst[u] = keep ? zo : 0.0f;
    flag[u] = t;
    c->returns += t != kNoReturn;
    c->grazing += t == kGrazing;
    c->dropped += surface & drop;
    c->kept += keep;
    c->edges += t == kEdge;
  }
}

// x · c mod 2^64 in 4 lanes (AVX2 multiplies 32 × 32 → 64 bits)
__attribute__((target("avx2"), always_inline)) inline __m256i Mul64(
    __m256i x, std::uint64_t c) {
  const __m256i c_lo =
      _mm256_set1_epi64x(static_cast<long long>(c & 0xFFFFFFFFu));
  const __m256i c_hi = _mm256_set1_epi64x(static_cast<long long>(c >> 32));
  const __m256i cross =
      _mm256_add_epi64(_mm256_mul_epu32(_mm256_srli_epi64(x, 32), c_lo),
                       _mm256_mul_epu32(x, c_hi));
  return _mm256_add_epi64(_mm256_mul_epu32(x, c_lo),
                          _mm256_slli_epi64(cross, 32));
}

// SplitMix in 4 lanes
__attribute__((target("avx2"), always_inline)) inline __m256i SplitMixAvx2(
    __m256i z) {
  z = Mul64(_mm256_xor_si256(z, _mm256_srli_epi64(z, 30)), kMix1);
  z = Mul64(_mm256_xor_si256(z, _mm256_srli_epi64(z, 27)), kMix2);
  return _mm256_xor_si256(z, _mm256_srli_epi64(z, 31));
}

// how many of 8 lanes a compare's mask has set
__attribute__((target("avx2"), always_inline)) inline int Count(__m256 m) {
  return __builtin_popcount(static_cast<unsigned>(_mm256_movemask_ps(m)));
}

// what NoisePixelsAvx2 keeps in registers across its loop, in 8 lanes
struct Avx2Consts {
  __m256i dropout, lane, zero_i, w_max, h_max, width, vv, byte, nmask;
  __m256i lateral0;        // lateral[0], where the offsets' steps start
  __m256i steps0, steps1;  // k γ for lanes k = 0..7: the stream's strides
  __m256 zero, no_return, grazing, edge;
};

// the loop's constants for row v, computed once per call
__attribute__((target("avx2"), always_inline)) inline Avx2Consts MakeAvx2Consts(
    const Row& r, int v) {
  const int W = r.clean->width, H = r.clean->height;
  Avx2Consts k;
  k.dropout =
      _mm256_set1_epi32(static_cast<std::int32_t>(r.p->dropout * 16777216.0));
  k.lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  k.zero_i = _mm256_setzero_si256();
  k.w_max = _mm256_set1_epi32(W - 1);
  k.h_max = _mm256_set1_epi32(H - 1);
  k.width = _mm256_set1_epi32(W);
  k.vv = _mm256_set1_epi32(v);
  k.byte = _mm256_set1_epi32(0xff);
  k.nmask = _mm256_set1_epi32(static_cast<int>(kNormalMask));
  k.lateral0 = _mm256_set1_epi32(r.lateral[0]);
  const auto gamma = [](int i) {
    return static_cast<long long>(kGamma * static_cast<std::uint64_t>(i));
  };
  k.steps0 = _mm256_setr_epi64x(0, gamma(1), gamma(2), gamma(3));
  k.steps1 = _mm256_setr_epi64x(gamma(4), gamma(5), gamma(6), gamma(7));
  k.zero = _mm256_setzero_ps();
  k.no_return = _mm256_set1_ps(kNoReturn);
  k.grazing = _mm256_set1_ps(kGrazing);
  k.edge = _mm256_set1_ps(kEdge);
  return k;
}

// the random bits of pixels u0 .. u0 + 7: outputs u0 + 1 .. u0 + 8 of the
// row's stream, in two 4-lane halves, split into their low (a) and high (b)
// 32 bits, in pixel order (as PixelBits gives them one at a time)
__attribute__((target("avx2"), always_inline)) inline void PixelBitsAvx2(
    const Avx2Consts& k, std::uint64_t key, int u0, __m256i* a, __m256i* b) {
  const std::uint64_t first = key + kGamma * static_cast<std::uint64_t>(u0 + 1);
  const __m256i z0 = SplitMixAvx2(_mm256_add_epi64(
      _mm256_set1_epi64x(static_cast<long long>(first)), k.steps0));
  const __m256i z1 = SplitMixAvx2(_mm256_add_epi64(
      _mm256_set1_epi64x(static_cast<long long>(first)), k.steps1));
  const __m256 p0 = _mm256_castsi256_ps(z0), p1 = _mm256_castsi256_ps(z1);
  *a = _mm256_permute4x64_epi64(
      _mm256_castps_si256(_mm256_shuffle_ps(p0, p1, _MM_SHUFFLE(2, 0, 2, 0))),
      _MM_SHUFFLE(3, 1, 2, 0));
  *b = _mm256_permute4x64_epi64(
      _mm256_castps_si256(_mm256_shuffle_ps(p0, p1, _MM_SHUFFLE(3, 1, 3, 1))),
      _MM_SHUFFLE(3, 1, 2, 0));
}

// the image indices of the pixels whose depths pixels u0 .. u0 + 7 of row v
// report (the lateral jitter, from bits [16, 32) of a); the offsets by
// compares when they are a few steps, by two gathers otherwise
__attribute__((target("avx2"), always_inline)) inline __m256i
JitteredSourceAvx2(const Row& r, const Avx2Consts& k, int u0, __m256i a) {
  const __m256i u = _mm256_add_epi32(_mm256_set1_epi32(u0), k.lane);
  const __m256i iu = _mm256_and_si256(_mm256_srli_epi32(a, 16), k.byte);
  const __m256i iv = _mm256_srli_epi32(a, 24);
  __m256i du, dv;
  if (r.n_steps >= 0) {
    // compares instead of two gathers (a compare's true is −1)
    du = dv = k.lateral0;
    for (int i = 0; i < r.n_steps; ++i) {
      const __m256i below = _mm256_set1_epi32(r.steps[i] - 1);
      du = _mm256_sub_epi32(du, _mm256_cmpgt_epi32(iu, below));
      dv = _mm256_sub_epi32(dv, _mm256_cmpgt_epi32(iv, below));
    }
  } else {
    du = _mm256_i32gather_epi32(r.lateral, iu, 4);
    dv = _mm256_i32gather_epi32(r.lateral, iv, 4);
  }
  const __m256i su = _mm256_min_epi32(
      _mm256_max_epi32(_mm256_add_epi32(u, du), k.zero_i), k.w_max);
  const __m256i sv = _mm256_min_epi32(
      _mm256_max_epi32(_mm256_add_epi32(k.vv, dv), k.zero_i), k.h_max);
  return _mm256_add_epi32(_mm256_mullo_epi32(sv, k.width), su);
}

// The same as NoisePixels, 8 pixels at a time with AVX2: gathers for the
// jittered source pixels and the normal table (GCC 12 does not vectorise
// gathers for generic tuning), the jitter's offsets by compares when they
// are few. Same operations in the same order, so the same bits as
// NoisePixels. Returns the end of what it did (a multiple of 8); the caller
// does the rest.
template <bool kJitter>
__attribute__((target("avx2"))) int NoisePixelsAvx2(const Row& r,
                                                    std::uint64_t key, int v,
                                                    float* flag, Counts* c) {
  const int W = r.clean->width;
  const int end = W - W % 8;
  const Avx2Consts k = MakeAvx2Consts(r, v);
  float* dst = r.out->depth.data() + static_cast<size_t>(v) * W;
  for (int u0 = 0; u0 < end; u0 += 8) {
    __m256i a, b;
    PixelBitsAvx2(k, key, u0, &a, &b);
    // the source pixels' pass-1 term and clean depth
    __m256 t, z;
    if (kJitter) {
      const __m256i src = JitteredSourceAvx2(r, k, u0, a);
      t = _mm256_i32gather_ps(r.term, src, 4);
      z = _mm256_i32gather_ps(r.clean->depth.data(), src, 4);
    } else {
      const size_t at = static_cast<size_t>(v) * W + u0;
      t = _mm256_loadu_ps(r.term + at);
      z = _mm256_loadu_ps(r.clean->depth.data() + at);
    }
    // noise, dropout and the kept depth, as NoisePixels computes them
    const __m256 n =
        _mm256_i32gather_ps(r.normal, _mm256_and_si256(a, k.nmask), 4);
    const __m256 surface = _mm256_cmp_ps(t, k.zero, _CMP_GE_OQ);
    // b >> 8 < 2^24, so the signed compare is the unsigned one
    const __m256 drop = _mm256_castsi256_ps(
        _mm256_cmpgt_epi32(k.dropout, _mm256_srli_epi32(b, 8)));
    const __m256 zo = _mm256_add_ps(z, _mm256_mul_ps(t, n));
    const __m256 keep = _mm256_and_ps(_mm256_andnot_ps(drop, surface),
                                      _mm256_cmp_ps(zo, k.zero, _CMP_GT_OQ));
    _mm256_storeu_ps(dst + u0, _mm256_and_ps(keep, zo));
    _mm256_storeu_ps(flag + u0, t);
    c->returns += Count(_mm256_cmp_ps(t, k.no_return, _CMP_NEQ_UQ));
    c->grazing += Count(_mm256_cmp_ps(t, k.grazing, _CMP_EQ_OQ));
    c->dropped += Count(_mm256_and_ps(surface, drop));
    c->kept += Count(keep);
    c->edges += Count(_mm256_cmp_ps(t, k.edge, _CMP_EQ_OQ));
  }
  return end;
}

std::atomic<bool> avx2_allowed{true};

bool UseAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has && avx2_allowed.load(std::memory_order_relaxed);
}

// pass 2 over one row. Each row has its own key, so the result does not
// depend on how rows are split between threads. Edge pixels are marked in
// the main loop and mixed or dropped after it.
template <bool kJitter>
void NoiseRow(const Row& r, int v, float* flags, NoiseSummary* s) {
  const models::DepthImage& clean = *r.clean;
  const NoiseParams& p = *r.p;
  const int W = clean.width, H = clean.height;
  const std::uint64_t key =
      r.seed ^ (0xD1B54A32D192ED03ull * static_cast<std::uint64_t>(v + 1));
  const std::int32_t* lateral = r.lateral;
  const float* normal = r.normal;
  float* dst = r.out->depth.data() + static_cast<size_t>(v) * W;
  float* flag = flags;
  Counts c;
  const int done =
      UseAvx2() ? NoisePixelsAvx2<kJitter>(r, key, v, flag, &c) : 0;
  NoisePixels<kJitter>(r, key, v, done, W, flag, &c);
  s->input_returns += c.returns;
  s->grazing_dropped += c.grazing;
  s->random_dropped += c.dropped;
  s->output_returns += c.kept;
  if (c.edges == 0) return;
  if (p.drop_flying_pixels) {
    s->flying_dropped += c.edges;
    return;
  }
  for (int u = 0; u < W; ++u) {
    if (flag[u] != kEdge) continue;
    std::uint32_t a, b;
    PixelBits(key, u, &a, &b);
    int su = u, sv = v;
    if (kJitter) {
      su = std::clamp(u + lateral[(a >> 16) & 0xff], 0, W - 1);
      sv = std::clamp(v + lateral[a >> 24], 0, H - 1);
    }
    const float z = clean.at(su, sv);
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
    float zo = z + ((b >> 8) * (1.0f / 16777216.0f)) * (zother - z);
    zo += Sigma(*r.g, zo, 0.0f) * normal[a & kNormalMask];
    ++s->flying_mixed;
    dst[u] = zo > 0 ? zo : 0.0f;
    s->output_returns += zo > 0;
  }
}

// the jitter's pixel offsets: the Gaussian's 256 quantiles, rounded, into
// lateral[0..255]; returns the largest offset (in rows), how far pass 2 of
// a row reads from it
int LateralOffsets(double sigma_px, std::int32_t* lateral) {
  int reach = 0;
  for (int i = 0; i < 256; ++i) {
    const double o = std::round(sigma_px * InverseNormalCdf((i + 0.5) / 256));
    lateral[i] = static_cast<std::int32_t>(std::clamp(o, -100.0, 100.0));
    reach = std::max(reach, std::abs(lateral[i]));
  }
  return reach;
}

// the camera and the noise model as pass 1 reads them, in float
Geometry MakeGeometry(const models::CameraIntrinsics& K, const NoiseParams& p) {
  const double cg = std::cos(p.grazing_angle);
  const AxialModel c = AxialCoefficients(p, K);
  return Geometry{static_cast<float>(1.0 / K.fx),
                  static_cast<float>(1.0 / K.fy),
                  static_cast<float>(K.cx),
                  static_cast<float>(K.cy),
                  static_cast<float>(p.flying_pixel_threshold),
                  static_cast<float>(cg * cg),
                  static_cast<float>(c.c0),
                  static_cast<float>(c.c1),
                  static_cast<float>(c.c2),
                  static_cast<float>(c.c3)};
}

// the offsets' steps into row->steps, when few (the AVX2 loop compares
// instead of gathering); row->n_steps stays -1 otherwise
void FindSteps(const std::int32_t* lateral, Row* row) {
  bool rising = true;
  for (int i = 1; i < 256; ++i) rising = rising && lateral[i] >= lateral[i - 1];
  if (rising && lateral[255] - lateral[0] <= 8) {
    row->n_steps = 0;
    for (int i = 1; i < 256; ++i) {
      for (int k = lateral[i - 1]; k < lateral[i]; ++k)
        row->steps[row->n_steps++] = i;
    }
  }
}

// one thread's half of the image, rows [v0, v1): pass 1 on them and the
// rows within the jitter's reach, into `term` (a full image), then pass 2
// on them, counting into `sum`; `flags` holds a row
void NoiseHalf(const Row& base, int reach, int v0, int v1,
               std::vector<float>* term, float* flags, NoiseSummary* sum) {
  const models::DepthImage& clean = *base.clean;
  const int W = clean.width, H = clean.height;
  const bool jitter = base.p->lateral_sigma_px > 0;
  for (int v = std::max(v0 - reach, 0); v < std::min(v1 + reach, H); ++v)
    SurfaceRow(clean, *base.g, v, term->data() + static_cast<size_t>(v) * W);
  Row row = base;
  row.term = term->data();
  for (int v = v0; v < v1; ++v) {
    if (jitter) {
      NoiseRow<true>(row, v, flags, sum);
    } else {
      NoiseRow<false>(row, v, flags, sum);
    }
  }
}

// adds the other half's counts to s
void AddCounts(const NoiseSummary& other, NoiseSummary* s) {
  s->input_returns += other.input_returns;
  s->grazing_dropped += other.grazing_dropped;
  s->flying_dropped += other.flying_dropped;
  s->flying_mixed += other.flying_mixed;
  s->random_dropped += other.random_dropped;
  s->output_returns += other.output_returns;
}

}  // namespace

bool AllowAvx2Noise(bool allowed) {
  avx2_allowed = allowed;
  return UseAvx2();
}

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
  // faults that were 40% of the time on this (virtual) machine; pass 2
  // writes every pixel
  out->width = W;
  out->height = H;
  out->depth.resize(static_cast<size_t>(W) * H);
  // the jitter's offsets, and the camera as pass 1 sees it
  std::int32_t lateral[256];
  const int reach = LateralOffsets(p.lateral_sigma_px, lateral);
  const Geometry g = MakeGeometry(K, p);
  // the top and the bottom half of the image on two threads (two cores
  // here). Pass 2 of a row reads pass 1 of the rows within the jitter's
  // reach, so each thread runs pass 1 on its half and that margin, into its
  // own buffer, and the threads never wait for each other. Rows have their
  // own generators: the split changes no result.
  thread_local std::vector<float> term_top, term_bottom;
  thread_local std::vector<float> flags_top, flags_bottom;  // a row each
  flags_top.resize(W);
  flags_bottom.resize(W);
  term_top.resize(static_cast<size_t>(W) * H);
  term_bottom.resize(static_cast<size_t>(W) * H);
  const std::uint64_t frame_seed = Mix(seed, frame);
  Row base{&g,      &clean, nullptr, out,      &p,        NormalTable().data(),
           lateral, -1,     {},      g.thresh, frame_seed};
  FindSteps(lateral, &base);
  const int split = H / 2;
  NoiseSummary s2;
  // the names of thread_local buffers mean the worker's own inside its
  // lambda: hand it this thread's by pointer. The worker thread is this
  // thread's, kept from call to call.
  std::vector<float>* bottom = &term_bottom;
  float* bottom_flags = flags_bottom.data();
  thread_local internal::Worker helper;
  helper.Run(
      [&] { NoiseHalf(base, reach, split, H, bottom, bottom_flags, &s2); });
  try {
    NoiseHalf(base, reach, 0, split, &term_top, flags_top.data(), &s);
  } catch (...) {
    // the helper's half uses this frame's locals: let it finish first
    try {
      helper.Wait();
    } catch (...) {
    }
    throw;
  }
  helper.Wait();
  AddCounts(s2, &s);
  if (summary) *summary = s;
}

}  // namespace climb::sensors
