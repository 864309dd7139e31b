#include "time_bounds.hpp"

#include <cmath>

namespace flyswatter {

namespace {

// NumPy's maximum: NaN if either argument is NaN.
double nan_max(double a, double b) { return (a >= b || std::isnan(a)) ? a : b; }

// One joint's bound, as the NumPy form computes it: the value each of its np.where picks,
// with that branch's operations in their order.
double joint_bound(double start, double target, double speed, double V, double A,
                   const double* J) {
  const double travel = target - start;
  const double v = speed * (travel < 0.0 ? -1.0 : 1.0);
  const double d = std::abs(travel);
  const double w = v / A;
  const double cruise_distance = d - (2.0 * V * V - v * v) / (2.0 * A);
  const double t1 = std::sqrt(d / A + 0.5 * w * w);
  const bool reaches = A * t1 <= V;  // the peak speed within the limit
  const double forward = reaches ? 2.0 * t1 - w : (2.0 * V - v) / A + cruise_distance / V;
  const double overshoot =
      reaches ? 2.0 * t1 + std::abs(w) : (2.0 * V + std::abs(v)) / A + cruise_distance / V;
  const double back = 0.5 * w * w - d / A;  // a run-up's t1 squared (below zero: none needed)
  const double run_up = 2.0 * std::sqrt(nan_max(back, 0.0)) + w;
  double bound = v < 0.0 ? overshoot : (v * v <= 2.0 * A * d ? forward : run_up);
  if (J != nullptr) {
    const double magnitude = std::abs(v);
    const double gain = magnitude >= A * A / (2.0 * *J) ? magnitude / A + A / (2.0 * *J)
                                                        : std::sqrt(2.0 * magnitude / *J);
    bound = nan_max(bound, gain);
  }
  return bound;
}

}  // namespace

void minimum_time_bounds(const double* q_start, const double* q_target, const double* qd_target,
                         std::size_t n, std::size_t dofs, const double* velocity,
                         const double* acceleration, const double* jerk, double* out) {
  for (std::size_t k = 0; k < n; ++k) {
    double largest = 0.0;
    for (std::size_t i = 0; i < dofs; ++i) {
      const double bound =
          joint_bound(q_start[i], q_target[k * dofs + i], qd_target[k * dofs + i], velocity[i],
                      acceleration[i], jerk == nullptr ? nullptr : jerk + i);
      largest = i == 0 ? bound : nan_max(largest, bound);
    }
    out[k] = largest;
  }
}

}  // namespace flyswatter
