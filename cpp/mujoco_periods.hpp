// The MuJoCo backend's control periods run natively (flyswatter.physics.mujoco.periods): the
// periods whose steps MuJoCo takes with nothing for the backend's Python code to do between
// them: the servo's torque (servo.hpp), the motors' command, MujocoPhysics._steps' steps (1 ms
// away from the ball; near it 100 us, and 10 us within a medium step's reach of a touch, as
// its near test says, computed in its order with the BLAS dot product NumPy's norm takes)
// with the state's kinematics and contacts after each, and the period's record row.
//
// A step after which a touch of the ball by a moving body of the arm begins or ends, or
// after which the flying ball could have reached the ground, hands the period back to
// Python (which processes that step and runs the rest); a period whose instants Python
// holds back (an impact's contact in progress) is not run. MuJoCo's functions are the
// library the mujoco module loaded, looked up in it by name.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <string>

#include "servo.hpp"

namespace flyswatter {

// BLAS's ddot (SciPy's cython_blas exports it): NumPy's dot product of two vectors.
using DotProduct = double(int*, double*, int*, double*, int*);

// The functions of the MuJoCo library already loaded from `path` (the mujoco module's); its
// version must be the headers' this core was built with.
struct MujocoLibrary {
  explicit MujocoLibrary(const std::string& path);

  void (*step)(const mjModel*, mjData*) = nullptr;
  void (*kinematics)(const mjModel*, mjData*) = nullptr;
  void (*collision)(const mjModel*, mjData*) = nullptr;
  void (*object_velocity)(const mjModel*, const mjData*, int, int, mjtNum*, int) = nullptr;
};

// The backend's numbers (flyswatter.physics.mujoco.backend): the model's ids and constants.
struct MujocoWorld {
  int plate_geom = -1, ball_geom = -1, ball_qpos = -1, ball_dof = -1;
  double coarse_step = 0.0;   // [s]: MuJoCo's step away from the ball
  double plate_reach = 0.0;   // [m]: no plate point is farther from a joint axis
  double plate_corner = 0.0;  // [m]: the plate's centre to a corner
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();  // [m] of the plate's box
  double ball_radius = 0.0;   // [m]
  double near = 0.0;          // [m] of slack on twice a period's travel (NEAR)
  double fine_step = 0.0;     // [s]: MuJoCo's step at a contact
  long medium_ticks = 0;      // fine steps in a medium step (MEDIUM_TICKS)
  double near_medium = 0.0;   // [m] of slack on twice a medium step's travel (NEAR_MEDIUM)
  double gravity = 0.0;       // [m/s^2]: the scenario's, which the flying ball feels
  double rest_speed = 0.0;    // [rad/s]: a joint slower than this has come to rest
  // [rad/s]: a joint faster than this (or NaN) after a period is out of the servo's hands:
  // the run stops there (RUNAWAY_SPEED times the UR10's limits; the backend brakes)
  Joints runaway = Joints::Constant(std::numeric_limits<double>::infinity());
};

// The ball's state (flyswatter.physics.ball.BallState's values).
enum BallStateValue { kWaiting = 0, kFlying = 1, kResting = 2 };

// Why a run of periods stopped.
enum class PeriodStop {
  kCount = 0,  // it ran the periods asked
  kPending = 1,  // Python holds the next period's instants back: it runs it
  kStep = 2,   // the last period is unfinished: a step of it needs Python's code
  kRest = 3,   // after the last period the ball is not flying and the arm is at rest
  kTime = 4,   // the clock is past the episode's end
  kRunaway = 5,  // after the last period a joint is faster than its runaway speed, or
                 // MuJoCo's integration diverged (it warned of a bad position, speed or
                 // acceleration)
};

// What the backend's Python object holds between periods, and a handed-back step.
struct PeriodState {
  double t = 0.0;       // [s]: the next period's start
  long periods = 0;     // the periods run
  int ball = kWaiting;  // BallStateValue
  bool touching = false;
  bool pending = false;  // an impact's instant is held back until its contact ends
  double peak = 0.0;    // the largest torque ratio asked so far
  // kStep: the last period's steps taken (in units of its step), fine or not, the last
  // step's length [s], and the ball before it
  long ticks = 0;
  bool fine = false;
  double step = 0.0;
  Eigen::Vector3d before_position = Eigen::Vector3d::Zero();
  Eigen::Vector3d before_velocity = Eigen::Vector3d::Zero();
};

// One row per period started: its start's instant (flyswatter.physics.base.Instant).
struct PeriodRows {
  double* t;
  double* q;
  double* qd;
  double* ball_position;
  double* ball_velocity;
};

class MujocoPeriods {
 public:
  MujocoPeriods(mjModel* model, mjData* data, MujocoLibrary library, JointServo& servo,
                MujocoWorld world, DotProduct* ddot);

  // MujocoPhysics._near(dt, slack) is False: the ball at rest, or out of the plate's reach
  // over dt.
  bool quiet(const PeriodState& state, double dt, double slack);

  // Runs at most `count` periods of the command (qd, acceleration) from `state`, one
  // row each; `noise` (count, 6) is each period's encoder noise, or null. With `until_rest`
  // it stops after a period that leaves the ball not flying and the arm at rest. Returns
  // the periods started (the last unfinished if stop is kStep).
  std::size_t run(PeriodState& state, const Joints& command, const Joints& acceleration,
                  double dt, double max_time, std::size_t count, const double* noise,
                  const ServoGains& gains, bool until_rest, const PeriodRows& rows,
                  PeriodStop& stop);

  // The period's steps from its step k on (in units of the fine step if `fine`, else the
  // coarse one) until one Python's code must see (true: `state` says which) or its end.
  bool steps(PeriodState& state, double dt, bool fine, long k);

  bool at_rest() const;
  // the arm's joints now [rad]
  Joints joints() const { return Eigen::Map<const Joints>(data_->qpos); }

 private:
  // np.linalg.norm of a 3-vector: the square root of BLAS's dot product
  double norm(const double* v) const;
  // whether a contact of the state now has the ball and a body other than the world's
  bool arm_contact() const;

  mjModel* model_;
  mjData* data_;
  MujocoLibrary library_;
  JointServo& servo_;
  MujocoWorld world_;
  DotProduct* ddot_;
};

}  // namespace flyswatter
