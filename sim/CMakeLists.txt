add_library(climb_sim
  src/scene.cc
  src/execution.cc
  src/world.cc
)
target_include_directories(climb_sim PUBLIC include PRIVATE src)
target_link_libraries(climb_sim PUBLIC climb_models PRIVATE mujoco::mujoco fmt::fmt)
