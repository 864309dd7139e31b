// The Python bindings of the time scaling (time_scaling.hpp), added to the module by NB_MODULE.
#pragma once

#include <nanobind/nanobind.h>

namespace flyswatter {

void bind_time_scaling(nanobind::module_& m);

}  // namespace flyswatter
