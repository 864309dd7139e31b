// The Python bindings of the separation proof (separation.hpp), added to the module by
// NB_MODULE after InverseDynamics, whose model the proof's constructor takes.
#pragma once

#include <nanobind/nanobind.h>

namespace flyswatter {

void bind_separation(nanobind::module_& m);

}  // namespace flyswatter
