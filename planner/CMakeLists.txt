add_library(climb_planner
  src/collision_model.cc
  src/grasp_search.cc
  src/grasps.cc
  src/kinematics.cc
  src/motion.cc
  src/plan_json.cc
  src/planner.cc
  src/reach.cc
)
target_include_directories(climb_planner PUBLIC include PRIVATE src)
# OMPL has no CMake target: its include directories stay private (OMPL types
# never appear in a public header of this module)
target_include_directories(climb_planner SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(climb_planner PUBLIC climb_models climb_sim
  PRIVATE ${OMPL_LIBRARIES} fmt::fmt nlohmann_json::nlohmann_json)
