// The Python bindings of the tracking step (tracking.hpp), added to the module by NB_MODULE.
#pragma once

#include <nanobind/nanobind.h>

namespace flyswatter {

void bind_tracking(nanobind::module_& m);

}  // namespace flyswatter
