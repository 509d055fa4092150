add_library(climb_models
  src/camera.cc
  src/check.cc
  src/climbot.cc
  src/files.cc
  src/truss.cc
)
target_include_directories(climb_models PUBLIC include PRIVATE src)
target_link_libraries(climb_models PUBLIC Eigen3::Eigen PRIVATE fmt::fmt nlohmann_json::nlohmann_json)
