// The precise search's hit velocities: for every hit pose, the joint velocities of the five
// hit tasks (the tip's velocity, no tilt or roll rate), the line of them, its exact interval
// within the joint speed limits, and, where no pose is within them, the least demanding
// velocity of each (flyswatter.planning.precise.hit_states, whose numpy form is the
// reference under tests/reference/hit_states.py).
#pragma once

#include <array>
#include <cstddef>

#include "kinematics.hpp"

namespace flyswatter {

// The numbers every hit pose of a search shares.
struct HitTasks {
  std::array<double, 3> point;      // the tip in tool0's frame [m]
  std::array<double, 6> limit;      // the joint speed limits [rad/s]
  std::array<double, 6> probe;      // the row that completes the five tasks to six
  std::array<int, 2> tilt_roll;     // the tip's axes whose rotation rates are held at zero
  double rank_tolerance;            // |det| at or below which a pose is singular
};

// For n poses q (n, 6) with tip orientations R (n, 3, 3) and tip velocities v (n, 3) [m/s,
// world]: the velocities qd (n, 6), their ratios to the limits (n,; inf where no velocity on
// the line is within them), the unit null directions b (n, 6), the feasible interval of the
// spin about qd (n, 2; empty, lo > hi, where there is none) and whether each pose is well
// posed (n,). With `least_demanding` and no pose within the limits, each well-posed pose's
// velocity is the least demanding on its line and its ratio that velocity's.
void hit_velocities(const DHChain& chain, const HitTasks& tasks, const double* q,
                    const double* R, const double* v, std::size_t n, bool least_demanding,
                    double* qd, double* ratio, double* b, double* null_range,
                    bool* well_posed);

}  // namespace flyswatter
