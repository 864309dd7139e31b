// Lower bounds on the time of a joint motion from rest to a moving state under speed,
// acceleration and jerk limits (flyswatter.trajectories.time_bounds): the candidate search
// ranks every hit state by them. The same floating-point operations in the same order as
// the NumPy form (tests/reference/time_bounds.py), element by element, so that the bounds,
// and the order of the candidates, are its own to the last bit.
#pragma once

#include <cstddef>

namespace flyswatter {

// For each of the n rows (row-major (n, dofs) arrays of targets q_target and qd_target), the
// largest over the joints of the double integrator's minimum time from rest at q_start
// (dofs,) to the target (and, with jerk non-null, the time to gain the target speed with the
// acceleration ramping up from zero): out (n,). A NaN in a row makes its bound NaN.
void minimum_time_bounds(const double* q_start, const double* q_target, const double* qd_target,
                         std::size_t n, std::size_t dofs, const double* velocity,
                         const double* acceleration, const double* jerk, double* out);

}  // namespace flyswatter
