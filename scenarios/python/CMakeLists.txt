# climbsim for Python: the loop's library (climb_scenarios) bound with
# pybind11. The module lands in BUILD/python, the folder `./climb python`
# and the tests put on PYTHONPATH.
pybind11_add_module(climbsim_python MODULE NO_EXTRAS
  bindings.cc
  convert.cc
  frames.cc
  loop.cc
)
set_target_properties(climbsim_python PROPERTIES
  OUTPUT_NAME climbsim
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(climbsim_python PRIVATE climb_scenarios fmt::fmt)
