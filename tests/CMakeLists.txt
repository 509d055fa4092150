# one GoogleTest executable per module; tests run from the source tree root
function(climb_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main fmt::fmt)
  target_compile_definitions(${name} PRIVATE CLIMB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endfunction()

climb_test(models_test
  SOURCES models/truss_test.cc models/climbot_test.cc models/check_test.cc
  LIBS climb_models mujoco::mujoco)
climb_test(sim_test
  SOURCES sim/scene_test.cc sim/world_test.cc
  LIBS climb_sim climb_models mujoco::mujoco)
climb_test(scenarios_test
  SOURCES scenarios/scenario_test.cc scenarios/generators_test.cc
  LIBS climb_scenarios climb_sim climb_models)
climb_test(batch_test
  SOURCES scenarios/eval_test.cc scenarios/report_test.cc
    scenarios/run_record_test.cc scenarios/model_outputs_test.cc
    scenarios/process_test.cc
  LIBS climb_scenarios)
climb_test(climb_test
  SOURCES scenarios/climb_test.cc scenarios/run_test.cc
  LIBS climb_scenarios climb_planner climb_sim climb_models)

# end-to-end tests of the CLI (bash, run against the built binary)
# (told whether this is the sanitizer tree: it then leaves out the second
# run of a seed, whose equality the Release tree checks)
if(CLIMB_SANITIZE)
  set(climb_build_kind sanitized)
else()
  set(climb_build_kind release)
endif()
add_test(NAME cli.end_to_end
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/cli/cli_test.sh $<TARGET_FILE:climbsim>
    ${climb_build_kind}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
climb_test(sensors_test
  SOURCES sensors/renderer_test.cc sensors/noise_test.cc sensors/dataset_test.cc
    sensors/scan_test.cc sensors/exp1_dataset_test.cc
  LIBS climb_scenarios climb_sensors climb_sim climb_models mujoco::mujoco)
# the benchmarks time the Release build; the sanitizer build leaves them out
if(CLIMB_BENCHMARKS)
  add_subdirectory(bench)
endif()
# the libFuzzer targets, in the clang sanitizer tree only
if(CLIMB_FUZZ)
  add_subdirectory(fuzz)
endif()
climb_test(tem_test
  SOURCES tem/gaps_test.cc tem/modelling_test.cc tem/mapping_test.cc
    tem/evaluation_test.cc tem/cloud_io_test.cc tem/held_member_test.cc tem/refit_test.cc
    tem/trajectory_test.cc tem/pose_graph_test.cc tem/outliers_test.cc
    tem/shape_fit_test.cc
  LIBS climb_tem climb_models)
# the pose graph, outlier and shape-fit tests reach their private headers; the
# outlier test compares with PCL's own filter
target_include_directories(tem_test PRIVATE ${PROJECT_SOURCE_DIR}/tem/src)
find_package(PCL 1.13 REQUIRED COMPONENTS common filters search kdtree)
target_include_directories(tem_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(tem_test PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(tem_test PRIVATE ${PCL_LIBRARIES})
climb_test(planner_test
  SOURCES planner/kinematics_test.cc planner/grasps_test.cc planner/planner_test.cc
    planner/plan_json_test.cc planner/collision_model_test.cc planner/reach_test.cc
  LIBS climb_planner climb_scenarios climb_sim climb_models)
# the collision model's and the reach tests reach their private headers
target_include_directories(planner_test PRIVATE ${PROJECT_SOURCE_DIR}/planner/src)
add_test(NAME cli.plan
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/cli/plan_cli_test.sh $<TARGET_FILE:climbsim>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# faults of the machine: a full disk, a read-only folder, corrupt results,
# SIGKILLs of an eval
add_test(NAME cli.faults
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/cli/fault_test.sh $<TARGET_FILE:climbsim>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# the end-to-end scripts are the longest tests (minutes under the
# sanitizers): ctest starts them first, so that the unit tests run beside
# them on the other core instead of after them
set_tests_properties(cli.end_to_end PROPERTIES COST 1000)
set_tests_properties(cli.plan PROPERTIES COST 500)
set_tests_properties(cli.faults PROPERTIES COST 400)

# the Python module's tests (pytest), one ctest per file so that they run
# side by side; in the Release tree, where the module is built
if(CLIMB_BUILD_PYTHON)
  foreach(file scenario dataset model loop example)
    add_test(NAME python.${file}
      COMMAND bash ${PROJECT_SOURCE_DIR}/tests/python/run_pytest.sh
        ${Python3_EXECUTABLE} $<TARGET_FILE_DIR:climbsim_python>
        $<TARGET_FILE:climbsim> test_${file}.py)
  endforeach()
  set_tests_properties(python.loop PROPERTIES COST 300)
  # pytest's exit code 5 (nothing collected) fails run_pytest.sh: checked on
  # an empty test file
  add_test(NAME python.nothing_collected_fails
    COMMAND sh -c "d=$(mktemp -d) && touch \"$d/test_nothing.py\" && bash '${PROJECT_SOURCE_DIR}/tests/python/run_pytest.sh' '${Python3_EXECUTABLE}' . true \"$d/test_nothing.py\" 2> \"$d/err\"; rc=$?; grep -q 'collected no tests' \"$d/err\"; found=$?; rm -rf \"$d\"; [ $rc -eq 1 ] && [ $found -eq 0 ]")
elseif(NOT CLIMB_SANITIZE)
  # ./climb installs pybind11-dev and python3-dev: a tree without the
  # module must not pass as if its tests had run
  add_test(NAME python.module_not_built
    COMMAND sh -c "echo 'the Python module was not built: pybind11 (pybind11-dev) or the Python 3 headers (python3-dev) were not found when this tree was configured' >&2; exit 1")
endif()
