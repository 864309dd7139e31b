// The Python bindings of the kinematic episode's stretches (stretch.hpp), added by NB_MODULE.
#pragma once

#include <nanobind/nanobind.h>

namespace flyswatter {

void bind_stretch(nanobind::module_& m);

}  // namespace flyswatter
