// The Python bindings of the clearances (clearance.hpp), added to the module by NB_MODULE.
#pragma once

#include <nanobind/nanobind.h>

namespace flyswatter {

void bind_clearance(nanobind::module_& m);

}  // namespace flyswatter
