add_library(climb_scenarios
  src/climb.cc
  src/generators.cc
  src/scenario.cc
)
target_include_directories(climb_scenarios PUBLIC include PRIVATE src)
target_link_libraries(climb_scenarios PUBLIC climb_models climb_sim climb_sensors climb_tem climb_planner PRIVATE yaml-cpp fmt::fmt)

# the subcommands, as a library the CLI tests link too
add_library(climb_cli STATIC
  src/cli_common.cc
  src/eval_command.cc
  src/model_command.cc
  src/output_dir.cc
  src/plan_command.cc
  src/report_command.cc
  src/video.cc
)
target_include_directories(climb_cli PUBLIC src ${CLI11_INCLUDE_DIR})
target_link_libraries(climb_cli PUBLIC climb_planner climb_scenarios climb_sensors climb_sim climb_models
  nlohmann_json::nlohmann_json PRIVATE mujoco::mujoco spdlog::spdlog fmt::fmt)
target_compile_definitions(climb_cli PRIVATE CLIMBSIM_VERSION="${PROJECT_VERSION}"
  CLIMB_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")

add_executable(climbsim src/climbsim_main.cc)
target_link_libraries(climbsim PRIVATE climb_cli climb_planner climb_scenarios climb_sensors climb_sim climb_models
  mujoco::mujoco spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(climbsim PRIVATE CLIMBSIM_VERSION="${PROJECT_VERSION}"
  CLIMB_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
