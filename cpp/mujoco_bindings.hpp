// The Python bindings of the MuJoCo arm's joint servo and quiet periods, added by NB_MODULE.
#pragma once

#include <nanobind/nanobind.h>

namespace flyswatter {

void bind_mujoco(nanobind::module_& m);

}  // namespace flyswatter
