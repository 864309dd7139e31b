// The Python bindings of the UR arm's inverse kinematics (ur_inverse.hpp), added to the
// module by NB_MODULE.
#pragma once

#include <nanobind/nanobind.h>

namespace flyswatter {

void bind_ur_inverse(nanobind::module_& m);

}  // namespace flyswatter
