// The Python bindings of the kinematic episode's stretches (stretch.hpp), added by NB_MODULE.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include "stretch.hpp"

namespace flyswatter {

void bind_stretch(nanobind::module_& m);

using StretchVector =
    nanobind::ndarray<const double, nanobind::ndim<1>, nanobind::c_contig, nanobind::device::cpu>;

// The C++ stretch of a Python KinematicStretch (the binding's object).
KinematicStretch& kinematic_stretch(nanobind::handle stretch);

// Its state from KinematicStretch.run's arguments (q, period, the filter's certificate and
// the commands it covered), checked as run checks them.
StretchState stretch_state(nanobind::handle stretch, const StretchVector& q, long period,
                           const StretchVector& certified_q, const StretchVector& slack,
                           const StretchVector& revolved, long covered);

// The filter's exact check, calling back Python's `exact` as run does (None: none).
ExactCheck exact_check(nanobind::handle stretch, const nanobind::object& exact);

}  // namespace flyswatter
