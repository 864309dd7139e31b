// The MuJoCo arm's joint controller (flyswatter.physics.mujoco.servo.JointServo): computed
// torque by the compiled RNEA, PD feedback and a disturbance observer, then the drive: the
// torque limits' ratio, the clipping to them and the motors' delay of whole periods.
//
// Every step is NumPy's elementwise arithmetic in the Python code's order (the build turns
// off fused multiply-add), and the inverse dynamics is InverseDynamics::torques, which is
// Pinocchio's Python binding's to the last bit: the torques are the Python servo's, bit for
// bit.
#pragma once

#include <Eigen/Core>
#include <deque>

#include "dynamics.hpp"

namespace flyswatter {

using Joints = Eigen::Matrix<double, 6, 1>;

// The servo's gains (the Python class's attributes, read at each call: tests change them).
struct ServoGains {
  double kp = 0.0;             // [1/s^2]
  double kd = 0.0;             // [1/s]
  double observer_time = 0.0;  // [s]
  double authority = 0.0;      // the largest |d_i| as a share of joint i's torque limit
};

class JointServo {
 public:
  // The arm at rest at q; limits: the motors' torque limits [N m]; delay_periods: the whole
  // periods a torque takes to reach the motors.
  JointServo(InverseDynamics& dynamics, const Joints& q, const Joints& limits,
             int delay_periods);

  // The unclipped motor torques for the period from the measured (q, qd) with the velocity
  // command and the plan's acceleration (JointServo.torque); updates the observer first.
  Joints torque(const Joints& q, const Joints& qd, const Joints& command,
                const Joints& acceleration, double dt, const ServoGains& gains);

  // The torque sent to the motors for the period that starts at (q, qd) (JointServo.sent).
  void sent(const Joints& q, const Joints& qd, const Joints& tau);

  // The drive of a requested torque: its ratio max_i |tau_i| / limit_i (NaN if a torque is
  // NaN), the torque clipped to the limits and sent, and the torque that reaches the motors
  // now (the one asked delay_periods periods ago; before the first arrives, the first).
  Joints drive(const Joints& q, const Joints& qd, const Joints& tau, double& ratio);

  Joints reference;            // [rad]: where the reference is at the period's start
  Joints disturbance;          // [N m]: the observer's estimate
  const Joints& limits() const { return limits_; }

 private:
  // RNEA plus the drives' friction at one state
  Joints inverse_dynamics(const Joints& q, const Joints& qd, const Joints& qdd);

  InverseDynamics& dynamics_;
  Joints limits_;
  int delay_periods_;
  bool sent_ = false;  // a torque was sent: the observer has a period to compare
  Joints q0_, qd0_, tau0_;
  std::deque<Joints> late_;  // the torques on their way to the motors
};

// NumPy's clip of x to [low, high]: NaN stays NaN.
inline double clip(double x, double low, double high) {
  if (x != x) return x;
  return x < low ? low : (x > high ? high : x);
}

}  // namespace flyswatter
