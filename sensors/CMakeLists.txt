add_library(climb_sensors
  src/dataset.cc
  src/noise.cc
  src/renderer.cc
  src/scan.cc
)
target_include_directories(climb_sensors PUBLIC include PRIVATE src ${LODEPNG_INCLUDE_DIR})
target_link_libraries(climb_sensors PUBLIC climb_sim climb_models
  PRIVATE mujoco::mujoco PkgConfig::OSMESA ${LODEPNG_LIBRARY} fmt::fmt spdlog::spdlog
  nlohmann_json::nlohmann_json)
