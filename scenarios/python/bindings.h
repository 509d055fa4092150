#pragma once

// The parts of the climbsim module, one per source file; bindings.cc makes
// the module and calls them in this order (types first).

#include <pybind11/pybind11.h>

namespace climb::python {

/// Exceptions, Member, Linker, Truss, Intrinsics, Scenario, load_scenario,
/// versions (bindings.cc).
void BindTypes(pybind11::module_& m);

/// scan (an iterator of frames), write_dataset, map_dataset, read_cloud,
/// write_cloud (frames.cc).
void BindFrames(pybind11::module_& m);

/// model, plan, run, read_run_record, write_run_record (loop.cc).
void BindLoop(pybind11::module_& m);

}  // namespace climb::python
