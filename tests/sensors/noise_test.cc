#include "sensors/noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace climb::sensors {
namespace {

using models::CameraIntrinsics;
using models::DepthImage;

const CameraIntrinsics kK =
    CameraIntrinsics::FromFovy(512, 424, 60.0 * M_PI / 180);

DepthImage Plane(double z) {
  DepthImage d(kK.width, kK.height);
  std::fill(d.depth.begin(), d.depth.end(), static_cast<float>(z));
  return d;
}

// The mean and standard deviation of a noisy plane's depths at z over the
// interior pixels, each residual divided by the σ its pixel should have
// (at the incidence angle of its ray, or at 0).
std::pair<double, double> NormalisedResiduals(const NoiseParams& p,
                                              const CameraIntrinsics& K,
                                              double z, bool incidence) {
  DepthImage plane(K.width, K.height);
  std::fill(plane.depth.begin(), plane.depth.end(), static_cast<float>(z));
  const DepthImage noisy = ApplyNoise(plane, K, p, 42, 0);
  double sum = 0, sum2 = 0;
  size_t n = 0;
  for (int v = 1; v < K.height - 1; ++v) {
    for (int u = 1; u < K.width - 1; ++u) {
      const double theta =
          incidence ? std::acos(1.0 / K.Ray(u, v).norm()) : 0.0;
      const double r = (noisy.at(u, v) - z) / AxialSigma(p, K, z, theta);
      sum += r;
      sum2 += r * r;
      ++n;
    }
  }
  const double mean = sum / n;
  return {mean, std::sqrt(sum2 / n - mean * mean)};
}

TEST(AxialSigma, MatchesTheFankhauserFormula) {
  const NoiseParams p;
  // σ[mm] = 1.5 − 0.5 z + 0.3 z² at θ = 0: 1.3 mm at 1 m, 1.7 at 2, 2.7 at 3
  EXPECT_NEAR(AxialSigma(p, kK, 1.0, 0.0), 1.3e-3, 1e-12);
  EXPECT_NEAR(AxialSigma(p, kK, 2.0, 0.0), 1.7e-3, 1e-12);
  EXPECT_NEAR(AxialSigma(p, kK, 3.0, 0.0), 2.7e-3, 1e-12);
  // at θ = 45° the angular term is 0.1 · z^1.5 · (π/4)²/(π/4)² = 0.1 z^1.5
  EXPECT_NEAR(AxialSigma(p, kK, 2.0, M_PI / 4),
              (1.7 + 0.1 * std::pow(2.0, 1.5)) * 1e-3, 1e-12);
}

TEST(ApplyNoise, StandardDeviationMatchesTheModelAt1To3Metres) {
  NoiseParams p;
  p.lateral_sigma_px = 0;  // a constant plane: jitter changes nothing but θ
  p.dropout = 0;
  for (const double z : {1.0, 2.0, 3.0}) {
    // residuals normalised by the σ each pixel should have (θ = the angle
    // between its ray and the plane normal, up to ~40° at the corners)
    const auto [mean, sd] = NormalisedResiduals(p, kK, z, true);
    // 2e5 samples: the sample σ is within ~0.2% of the truth; float depth
    // rounding at 3 m (2.4e-7 m) is negligible; the issue allows 10%
    EXPECT_NEAR(sd, 1.0, 0.10) << "z = " << z;
    EXPECT_NEAR(mean, 0.0, 0.02) << "z = " << z;
  }
}

TEST(AxialSigma, StereoFollowsTheRmsErrorFormula) {
  // Intel's RMS error formula σ = z² · subpixel / (fx · baseline): the D405
  // profile (18 mm, 0.08 px) in a 424×240 image with 58° vertical field
  // of view (fx = 120 / tan 29° = 216.5 px) gives 0.185 mm at 0.1 m and
  // 4.6 mm at 0.5 m, 25 times as much; the incidence angle adds nothing
  const NoiseParams p = NoiseParams::NearRangeStereo();
  const CameraIntrinsics K =
      CameraIntrinsics::FromFovy(424, 240, 58.0 * M_PI / 180);
  const double fx = 120.0 / std::tan(29.0 * M_PI / 180);
  EXPECT_NEAR(K.fx, fx, 1e-9);
  EXPECT_NEAR(AxialSigma(p, K, 0.1, 0.0), 0.01 * 0.08 / (fx * 0.018), 1e-15);
  EXPECT_NEAR(AxialSigma(p, K, 0.5, 0.0), 25 * AxialSigma(p, K, 0.1, 0.0),
              1e-15);
  EXPECT_NEAR(AxialSigma(p, K, 0.5, 1.0), AxialSigma(p, K, 0.5, 0.0), 1e-15);
  // the same camera at twice the resolution matches half the disparity
  // noise in depth
  const CameraIntrinsics K2 =
      CameraIntrinsics::FromFovy(848, 480, 58.0 * M_PI / 180);
  EXPECT_NEAR(AxialSigma(p, K2, 0.3, 0.0), 0.5 * AxialSigma(p, K, 0.3, 0.0),
              1e-9 * AxialSigma(p, K, 0.3, 0.0));
}

TEST(ApplyNoise, StereoStandardDeviationMatchesTheModelAtHandRange) {
  NoiseParams p = NoiseParams::NearRangeStereo();
  p.lateral_sigma_px = 0;
  p.dropout = 0;
  const CameraIntrinsics K =
      CameraIntrinsics::FromFovy(424, 240, 58.0 * M_PI / 180);
  for (const double z : {0.1, 0.3, 0.5}) {
    // the stereo σ does not depend on the incidence angle
    const auto [mean, sd] = NormalisedResiduals(p, K, z, false);
    // 1e5 samples: the sample σ is within ~0.3% of the truth; at 0.1 m the
    // σ (0.19 mm) is 2500 times a float's rounding there (6e-9 m)
    EXPECT_NEAR(sd, 1.0, 0.05) << "z = " << z;
    EXPECT_NEAR(mean, 0.0, 0.02) << "z = " << z;
  }
}

TEST(ValidateNoise, NamesABadStereoField) {
  NoiseParams p = NoiseParams::NearRangeStereo();
  p.stereo_baseline = 0;
  try {
    ValidateNoise(p);
    FAIL() << "a zero baseline passed";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stereo_baseline"), std::string::npos)
        << e.what();
  }
  p = NoiseParams::NearRangeStereo();
  p.model = "sonar";
  EXPECT_THROW(ValidateNoise(p), std::invalid_argument);
}

TEST(ApplyNoise, SameSeedSameImageOtherFrameOtherImage) {
  const NoiseParams p;
  const DepthImage a = ApplyNoise(Plane(2.0), kK, p, 7, 3);
  const DepthImage b = ApplyNoise(Plane(2.0), kK, p, 7, 3);
  const DepthImage c = ApplyNoise(Plane(2.0), kK, p, 7, 4);
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_NE(a.depth, c.depth);
}

TEST(ApplyNoise, NoReturnAtGrazingIncidence) {
  // a plane seen at 85° everywhere in the middle: z grows steeply with v
  DepthImage d(kK.width, kK.height);
  for (int v = 0; v < kK.height; ++v) {
    for (int u = 0; u < kK.width; ++u) {
      // plane through (0, 0, 2) with normal tilted 85° from the optical axis
      // around x: n = (0, sin 85°, cos 85°); z = 2 cos / (cos + y_n sin)
      const double yn = (v - kK.cy) / kK.fy;
      const double t = 85.0 * M_PI / 180;
      const double denom = std::cos(t) + yn * std::sin(t);
      d.at(u, v) =
          denom > 0.02 ? static_cast<float>(2.0 * std::cos(t) / denom) : 0.0f;
    }
  }
  NoiseParams p;
  p.flying_pixel_threshold = 10.0;  // no discontinuities here
  NoiseSummary s;
  ApplyNoise(d, kK, p, 1, 0, &s);
  // rays near the centre row meet the plane at ~85° > 80°: dropped
  EXPECT_GT(s.grazing_dropped, s.input_returns / 4);
}

TEST(ApplyNoise, FlyingPixelsAtASilhouetteAreDroppedOrMixed) {
  // left half at 1 m, right half at 3 m: one column on each side of the step
  DepthImage d(kK.width, kK.height);
  for (int v = 0; v < kK.height; ++v)
    for (int u = 0; u < kK.width; ++u) d.at(u, v) = u < 256 ? 1.0f : 3.0f;
  NoiseParams p;
  p.lateral_sigma_px = 0;
  p.dropout = 0;
  const DepthImage dropped = ApplyNoise(d, kK, p, 1, 0);
  for (int v = 0; v < kK.height; ++v) {
    EXPECT_EQ(dropped.at(255, v), 0.0f);
    EXPECT_EQ(dropped.at(256, v), 0.0f);
    EXPECT_GT(dropped.at(250, v), 0.9f);
  }
  p.drop_flying_pixels = false;
  NoiseSummary s;
  const DepthImage mixed = ApplyNoise(d, kK, p, 1, 0, &s);
  EXPECT_EQ(s.flying_mixed, 2u * kK.height);
  int between = 0;
  for (int v = 0; v < kK.height; ++v)
    between += mixed.at(255, v) > 1.05f && mixed.at(255, v) < 2.95f;
  // a mixed depth is uniform between the surfaces: ~95% land strictly inside
  EXPECT_GT(between, kK.height * 8 / 10);
}

TEST(ApplyNoise, EdgeAgainstNoReturnIsDroppedNotInvented) {
  // left half at 1 m, right half no return: mixing has nothing to blend with
  DepthImage d(kK.width, kK.height);
  for (int v = 0; v < kK.height; ++v)
    for (int u = 0; u < kK.width; ++u) d.at(u, v) = u < 256 ? 1.0f : 0.0f;
  NoiseParams p;
  p.lateral_sigma_px = 0;
  p.dropout = 0;
  p.drop_flying_pixels = false;
  NoiseSummary s;
  const DepthImage out = ApplyNoise(d, kK, p, 1, 0, &s);
  EXPECT_EQ(s.flying_mixed, 0u);
  EXPECT_EQ(s.flying_dropped, static_cast<size_t>(kK.height));
  for (int v = 0; v < kK.height; ++v) {
    EXPECT_EQ(out.at(255, v), 0.0f);
    EXPECT_EQ(out.at(300, v), 0.0f);  // nothing appears behind the edge
  }
}

TEST(ApplyNoise, LateralJitterMovesPixelsByRoundedGaussianOffsets) {
  // every pixel gets its own depth, so the output says which pixel it came
  // from; axial noise, dropout, edges and grazing are switched off
  DepthImage d(kK.width, kK.height);
  for (int v = 0; v < kK.height; ++v)
    for (int u = 0; u < kK.width; ++u)
      d.at(u, v) = 1.0f + 1e-5f * static_cast<float>(u + kK.width * v);
  NoiseParams p;
  p.axial_c0 = p.axial_c1 = p.axial_c2 = p.axial_c3 = 0;
  p.dropout = 0;
  p.grazing_angle = M_PI / 2;
  p.flying_pixel_threshold = 1.0;
  p.lateral_sigma_px = 1.5;
  const DepthImage out = ApplyNoise(d, kK, p, 3, 0);
  double sum = 0, sum2 = 0;
  size_t n = 0;
  for (int v = 10; v < kK.height - 10; ++v) {
    for (int u = 10; u < kK.width - 10; ++u) {
      const long index = std::lround((out.at(u, v) - 1.0f) / 1e-5f);
      const int du = static_cast<int>(index % kK.width) - u;
      const int dv = static_cast<int>(index / kK.width) - v;
      ASSERT_LE(std::abs(du), 10);
      ASSERT_LE(std::abs(dv), 10);
      sum += du;
      sum2 += du * du;
      ++n;
    }
  }
  // the spread of round(σ n), n ~ N(0, 1): Σ k² P(k) with P(k) the normal
  // mass of [(k − ½)/σ, (k + ½)/σ]
  double expected2 = 0;
  for (int k = -10; k <= 10; ++k) {
    const double lo = (k - 0.5) / p.lateral_sigma_px,
                 hi = (k + 0.5) / p.lateral_sigma_px;
    expected2 +=
        k * k * 0.5 *
        (std::erf(hi / std::sqrt(2.0)) - std::erf(lo / std::sqrt(2.0)));
  }
  const double mean = sum / n;
  // 2e5 offsets: the sample spread is within ~0.3% of the law; the
  // 256-quantile table adds < 1%; 10% allows for both with margin
  EXPECT_NEAR(std::sqrt(sum2 / n - mean * mean), std::sqrt(expected2),
              0.1 * std::sqrt(expected2));
  EXPECT_NEAR(mean, 0.0, 0.02);
}

TEST(ApplyNoise, DropoutRateIsAsConfigured) {
  NoiseParams p;
  p.dropout = 0.05;
  NoiseSummary s;
  ApplyNoise(Plane(2.0), kK, p, 9, 0, &s);
  const double rate = static_cast<double>(s.random_dropped) / s.input_returns;
  // binomial with n ≈ 2e5: σ ≈ 5e-4
  EXPECT_NEAR(rate, 0.05, 0.003);
}

TEST(ApplyNoise, Avx2AndBaselineLoopsGiveTheSameBits) {
  // a scene with everything the loops handle: a slanted plane (axial noise
  // varying with θ), a box in front of it (silhouettes: mixed pixels), a
  // hole (no return), jitter (both of the AVX2 loop's ways), dropout; and
  // widths that leave a remainder after the 8-pixel blocks
  for (const int width : {512, 509}) {
    const CameraIntrinsics K =
        CameraIntrinsics::FromFovy(width, 424, 60.0 * M_PI / 180);
    DepthImage d(K.width, K.height);
    for (int v = 0; v < K.height; ++v) {
      for (int u = 0; u < K.width; ++u) {
        float z = 2.0f + 0.002f * static_cast<float>(v);
        if (u > 200 && u < 300 && v > 100 && v < 250) z = 1.2f;
        if (u > 400 && v > 350) z = 0.0f;
        d.at(u, v) = z;
      }
    }
    // σ = 1 px: offsets −3..3, found by compares; 3 px: by a gather
    for (const auto& [drop_flying, sigma] :
         {std::pair{true, 1.0}, {false, 1.0}, {false, 3.0}}) {
      NoiseParams p;
      p.drop_flying_pixels = drop_flying;
      p.lateral_sigma_px = sigma;
      p.dropout = 0.01;
      NoiseSummary s_simd, s_base;
      const bool simd = AllowAvx2Noise(true);
      const DepthImage a = ApplyNoise(d, K, p, 11, 2, &s_simd);
      AllowAvx2Noise(false);
      const DepthImage b = ApplyNoise(d, K, p, 11, 2, &s_base);
      AllowAvx2Noise(true);
      if (!simd) GTEST_LOG_(INFO) << "no AVX2 here: baseline against itself";
      EXPECT_EQ(a.depth, b.depth) << "width " << width;
      EXPECT_EQ(s_simd.output_returns, s_base.output_returns);
      EXPECT_EQ(s_simd.flying_mixed, s_base.flying_mixed);
      EXPECT_EQ(s_simd.flying_dropped, s_base.flying_dropped);
      EXPECT_EQ(s_simd.random_dropped, s_base.random_dropped);
      EXPECT_EQ(s_simd.input_returns, s_base.input_returns);
      // the scene has what the comparison is meant to cover
      EXPECT_GT(drop_flying ? s_base.flying_dropped : s_base.flying_mixed,
                100u);
      EXPECT_GT(s_base.random_dropped, 100u);
      EXPECT_EQ(s_base.output_returns, b.ValidCount());
    }
  }
}

TEST(ApplyNoise, RejectsBadParameters) {
  NoiseParams p;
  p.dropout = 1.5;
  EXPECT_THROW(ValidateNoise(p), std::invalid_argument);
  p = NoiseParams();
  p.model = "kinect1";
  EXPECT_THROW(ValidateNoise(p), std::invalid_argument);
  EXPECT_NO_THROW(ValidateNoise(NoiseParams()));
}

}  // namespace
}  // namespace climb::sensors
