#include "servo.hpp"

#include <cmath>
#include <stdexcept>

namespace flyswatter {

JointServo::JointServo(InverseDynamics& dynamics, const Joints& q, const Joints& limits,
                       int delay_periods)
    : reference(q),
      disturbance(Joints::Zero()),
      dynamics_(dynamics),
      limits_(limits),
      delay_periods_(delay_periods) {
  if (dynamics.nv() != 6) throw std::invalid_argument("the servo drives 6 joints");
  if (delay_periods < 0) throw std::invalid_argument("delay_periods must be >= 0");
}

Joints JointServo::inverse_dynamics(const Joints& q, const Joints& qd, const Joints& qdd) {
  Joints tau;
  dynamics_.torques(q.data(), qd.data(), qdd.data(), 1, tau.data());
  return tau;
}

Joints JointServo::torque(const Joints& q, const Joints& qd, const Joints& command,
                          const Joints& acceleration, double dt, const ServoGains& gains) {
  if (sent_) {
    // the observer: the last period's torque against what the model says its motion took
    Joints measured, q_mid, qd_mid;
    for (int i = 0; i < 6; ++i) {
      measured[i] = (qd[i] - qd0_[i]) / dt;
      q_mid[i] = 0.5 * (q0_[i] + q[i]);
      qd_mid[i] = 0.5 * (qd0_[i] + qd[i]);
    }
    const Joints model = inverse_dynamics(q_mid, qd_mid, measured);
    const double gain = dt / (gains.observer_time + dt);
    for (int i = 0; i < 6; ++i) {
      const double d = disturbance[i] + gain * (tau0_[i] - model[i] - disturbance[i]);
      const double bound = gains.authority * limits_[i];
      disturbance[i] = clip(d, -bound, bound);
    }
  }
  const double half = dt / 2;
  Joints q_mid, qd_mid, target;
  for (int i = 0; i < 6; ++i) {
    q_mid[i] = q[i] + qd[i] * half;
    qd_mid[i] = qd[i] + acceleration[i] * half;
    target[i] = acceleration[i] + gains.kp * (reference[i] + command[i] * half - q_mid[i]);
    target[i] = target[i] + gains.kd * (command[i] - qd_mid[i]);
    reference[i] = reference[i] + command[i] * dt;
  }
  Joints tau = inverse_dynamics(q_mid, qd_mid, target);
  for (int i = 0; i < 6; ++i) tau[i] = tau[i] + disturbance[i];
  return tau;
}

void JointServo::sent(const Joints& q, const Joints& qd, const Joints& tau) {
  q0_ = q;
  qd0_ = qd;
  tau0_ = tau;
  sent_ = true;
}

Joints JointServo::drive(const Joints& q, const Joints& qd, const Joints& tau, double& ratio) {
  ratio = -INFINITY;
  bool nan = false;  // NumPy's max: a NaN wins
  Joints applied;
  for (int i = 0; i < 6; ++i) {
    const double r = std::fabs(tau[i]) / limits_[i];
    if (r != r) nan = true;
    if (r > ratio) ratio = r;
    applied[i] = clip(tau[i], -limits_[i], limits_[i]);
  }
  if (nan) ratio = NAN;
  sent(q, qd, applied);
  if (delay_periods_ == 0) return applied;
  if (late_.empty()) late_.assign(static_cast<std::size_t>(delay_periods_), applied);
  late_.push_back(applied);
  const Joints now = late_.front();
  late_.pop_front();
  return now;
}

}  // namespace flyswatter
