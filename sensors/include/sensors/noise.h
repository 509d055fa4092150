#pragma once

#include <cstdint>

#include "models/camera.h"
#include "sensors/sensor_config.h"

namespace climb::sensors {

/// Checks every noise parameter; throws std::invalid_argument naming the
/// field, its value and the allowed range.
void ValidateNoise(const NoiseParams& params);

/// The axial σ of either model as one polynomial, in mm with z in metres:
/// σ = c0 + c1 z + c2 z² + c3 z^1.5 θ²/(π/2 − θ)². kinect2: the axial_c*
/// fields; stereo: c2 = 1000 · subpixel / (fx · baseline), the rest 0.
struct AxialModel {
  double c0{0}, c1{0}, c2{0}, c3{0};
};
AxialModel AxialCoefficients(const NoiseParams& params,
                             const models::CameraIntrinsics& K);

/// Axial standard deviation (metres) at depth z (m) and incidence angle
/// theta (rad) for a camera with intrinsics K.
double AxialSigma(const NoiseParams& params, const models::CameraIntrinsics& K,
                  double z, double theta);

/// What the noise model did to one frame.
struct NoiseSummary {
  size_t input_returns{0};
  size_t grazing_dropped{0};
  size_t flying_dropped{0};
  size_t flying_mixed{0};
  size_t random_dropped{0};
  size_t output_returns{0};
};

/// Applies the noise model to a clean metric depth image.
/// Deterministic: the same (seed, frame) gives the same image on every run.
/// Incidence angles come from the surface normal of neighbouring pixels.
models::DepthImage ApplyNoise(const models::DepthImage& clean,
                              const models::CameraIntrinsics& K,
                              const NoiseParams& params, std::uint64_t seed,
                              std::uint64_t frame,
                              NoiseSummary* summary = nullptr);

/// Same, writing into `out` (its storage is reused between frames).
void ApplyNoise(const models::DepthImage& clean,
                const models::CameraIntrinsics& K, const NoiseParams& params,
                std::uint64_t seed, std::uint64_t frame,
                models::DepthImage* out, NoiseSummary* summary = nullptr);

/// For tests: allows (the default) or forbids the AVX2 loops of ApplyNoise;
/// both give the same bits. Returns whether AVX2 is now used (false on a
/// machine without it).
bool AllowAvx2Noise(bool allowed);

/// Sets depths outside [min_range, max_range] to 0 (no return); returns how
/// many were cleared.
size_t ApplyRangeLimits(models::DepthImage* depth, double min_range,
                        double max_range);

}  // namespace climb::sensors
