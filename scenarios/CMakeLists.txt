# the loop and its tools, as a library: scenario files, the stages, the run
# loop and its record, batch evaluation and reports
add_library(climb_scenarios
  src/climb.cc
  src/output_text.cc
  src/eval.cc
  src/generators.cc
  src/look.cc
  src/model_outputs.cc
  src/model_stage.cc
  src/output_dir.cc
  src/process.cc
  src/report.cc
  src/run.cc
  src/run_record.cc
  src/scan_stage.cc
  src/scenario.cc
  src/search.cc
)
target_include_directories(climb_scenarios PUBLIC include PRIVATE src)
target_link_libraries(climb_scenarios
  PUBLIC climb_models climb_sim climb_sensors climb_tem climb_planner nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp fmt::fmt)
target_compile_definitions(climb_scenarios PRIVATE CLIMBSIM_VERSION="${PROJECT_VERSION}"
  CLIMB_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")

# the climbsim CLI: one file per subcommand (cli/command.h)
add_executable(climbsim
  cli/common.cc
  cli/dataset.cc
  cli/eval.cc
  cli/main.cc
  cli/map.cc
  cli/model.cc
  cli/plan.cc
  cli/report.cc
  cli/run.cc
  cli/scene.cc
  cli/video.cc
)
target_include_directories(climbsim PRIVATE cli ${CLI11_INCLUDE_DIR})
target_link_libraries(climbsim PRIVATE climb_scenarios spdlog::spdlog fmt::fmt)
target_compile_definitions(climbsim PRIVATE CLIMBSIM_VERSION="${PROJECT_VERSION}"
  CLIMB_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")

# the Python module (scenarios/python)
if(CLIMB_BUILD_PYTHON)
  add_subdirectory(python)
endif()
