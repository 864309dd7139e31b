// The Python bindings of the safety filter's exact check (filter_check.hpp), added by
// NB_MODULE after SelfBodies and HullDistances, which its constructor takes.
#pragma once

#include <nanobind/nanobind.h>

namespace flyswatter {

void bind_filter_check(nanobind::module_& m);

}  // namespace flyswatter
