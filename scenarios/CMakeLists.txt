add_library(climb_scenarios
  src/climb.cc
  src/generators.cc
  src/scenario.cc
)
target_include_directories(climb_scenarios PUBLIC include PRIVATE src)
target_link_libraries(climb_scenarios PUBLIC climb_models climb_sim climb_sensors climb_tem climb_planner PRIVATE yaml-cpp fmt::fmt)

add_executable(climbsim
  src/climbsim_main.cc
  src/cli_common.cc
  src/model_command.cc
  src/output_dir.cc
  src/plan_command.cc
)
target_include_directories(climbsim PRIVATE src ${CLI11_INCLUDE_DIR})
target_link_libraries(climbsim PRIVATE climb_planner climb_scenarios climb_sensors climb_sim climb_models
  mujoco::mujoco spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(climbsim PRIVATE CLIMBSIM_VERSION="${PROJECT_VERSION}"
  CLIMB_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
