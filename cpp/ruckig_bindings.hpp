// The Python bindings of Ruckig's motions (ruckig_motion.hpp), added to the module by
// NB_MODULE after the trajectories (a motion's phases are a RuckigPhases).
#pragma once

#include <nanobind/nanobind.h>

namespace flyswatter {

void bind_ruckig(nanobind::module_& m);

}  // namespace flyswatter
