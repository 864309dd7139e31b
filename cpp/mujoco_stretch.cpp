#include "mujoco_stretch.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace flyswatter {

MujocoStretch::MujocoStretch(KinematicStretch& stretch, MujocoPeriods& periods,
                             RowMatrixX6 acceleration)
    : stretch_(stretch), periods_(periods), acceleration_(std::move(acceleration)) {
  if (acceleration_.rows() != 0 && acceleration_.rows() != stretch.rows()) {
    throw std::invalid_argument("the accelerations must be none or one row per table row");
  }
}

std::size_t MujocoStretch::run(StretchState& state, PeriodState& world, std::size_t capacity,
                               const double* noise, const ServoGains& gains,
                               const StretchRows& rows, int& stop, const ExactCheck& exact) {
  stretch_.check_certificate(state);
  Eigen::VectorXd left(static_cast<Eigen::Index>(stretch_.slacks()));
  const double dt = stretch_.dt();
  std::size_t done = 0;
  stop = static_cast<int>(StretchStop::kCapacity);
  while (done < capacity) {
    int phase = 0;
    StretchStop why = StretchStop::kCapacity;
    if (!stretch_.due(state, phase, why)) {
      stop = static_cast<int>(why);
      break;
    }
    if (world.pending) {
      stop = kStretchPending;
      break;
    }
    double qd[6], q_next[6];
    bool covered = false;
    if (!stretch_.command(state, phase, exact, left.data(), qd, q_next, covered, why)) {
      stop = static_cast<int>(why);
      break;
    }
    state.peak = std::max(state.peak, stretch_.speed_ratio(qd));
    const long k = state.period;
    // Controller.acceleration's: the table's row, or none (zero)
    const Joints acceleration =
        acceleration_.rows() != 0 ? Joints(acceleration_.row(k).transpose()) : Joints::Zero();
    const PeriodRows row{rows.t + done, rows.q + 6 * done, rows.qd + 6 * done,
                         rows.ball_position + 3 * done, rows.ball_velocity + 3 * done};
    PeriodStop period = PeriodStop::kCount;
    periods_.run(world, Eigen::Map<const Joints>(qd), acceleration, dt, INFINITY, 1,
                 noise != nullptr ? noise + 6 * done : nullptr, gains, false, row, period);
    rows.phase[done] = phase;
    if (covered) ++state.covered;
    state.period = k + 1;
    ++done;
    if (period == PeriodStop::kStep) {
      stop = kStretchStep;
      break;
    }
    state.q = periods_.joints();
    if (period == PeriodStop::kRunaway) {
      stop = kStretchRunaway;
      break;
    }
  }
  return done;
}

}  // namespace flyswatter
