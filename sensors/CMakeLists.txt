add_library(climb_sensors
  src/dataset.cc
  src/noise.cc
  src/renderer.cc
  src/scan.cc
)
target_include_directories(climb_sensors PUBLIC include PRIVATE src ${LODEPNG_INCLUDE_DIR})
target_link_libraries(climb_sensors PUBLIC climb_sim climb_models
  PRIVATE mujoco::mujoco PkgConfig::OSMESA ${LODEPNG_LIBRARY} PNG::PNG fmt::fmt spdlog::spdlog
  nlohmann_json::nlohmann_json)
# no errno from sqrt and no FP traps (we never read either): lets the noise
# model's per-pixel loops vectorise; no fused multiply-adds, so that the
# AVX2 and the baseline loops give the same bits whatever -march says
target_compile_options(climb_sensors PRIVATE -fno-math-errno -fno-trapping-math
  -ffp-contract=off)
