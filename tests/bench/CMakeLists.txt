# Benchmarks (Google Benchmark, JSON with --benchmark_out). Not part of ctest:
# timings belong here, never in tests.
find_package(benchmark REQUIRED)
add_executable(sensors_bench sensors_bench.cc)
target_link_libraries(sensors_bench PRIVATE climb_scenarios climb_sensors climb_sim climb_models
  benchmark::benchmark)
target_compile_definitions(sensors_bench PRIVATE CLIMB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(planner_bench planner_bench.cc)
target_link_libraries(planner_bench PRIVATE climb_planner climb_scenarios climb_sim climb_models
  benchmark::benchmark fmt::fmt)
target_compile_definitions(planner_bench PRIVATE CLIMB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# tem_bench times mapping's outlier removal against PCL's filter: it reaches
# tem's private header and PCL
add_executable(tem_bench tem_bench.cc)
find_package(PCL 1.13 REQUIRED COMPONENTS common filters search kdtree)
target_include_directories(tem_bench PRIVATE ${PROJECT_SOURCE_DIR}/tem/src)
target_include_directories(tem_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(tem_bench PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(tem_bench PRIVATE climb_tem climb_scenarios climb_sensors climb_sim
  climb_models benchmark::benchmark ${PCL_LIBRARIES})
target_compile_definitions(tem_bench PRIVATE CLIMB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(execution_bench execution_bench.cc)
target_link_libraries(execution_bench PRIVATE climb_scenarios climb_planner climb_sim climb_models
  benchmark::benchmark)
target_compile_definitions(execution_bench PRIVATE CLIMB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
