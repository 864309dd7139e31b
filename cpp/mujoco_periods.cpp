#include "mujoco_periods.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace flyswatter {
namespace {

template <typename Function>
Function* symbol(void* handle, const char* name) {
  void* pointer = dlsym(handle, name);
  if (pointer == nullptr) throw std::runtime_error(std::string("MuJoCo has no ") + name);
  return reinterpret_cast<Function*>(pointer);
}

}  // namespace

MujocoLibrary::MujocoLibrary(const std::string& path) {
  // RTLD_NOLOAD: the very library the mujoco module uses, not a second copy of it
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL | RTLD_NOLOAD);
  if (handle == nullptr) {
    throw std::invalid_argument("MuJoCo's library " + path + " is not loaded (import mujoco)");
  }
  const int version = symbol<int()>(handle, "mj_version")();
  if (version != mjVERSION_HEADER) {
    dlclose(handle);
    throw std::invalid_argument("MuJoCo's library is version " + std::to_string(version) +
                                ", the compiled core was built with " +
                                std::to_string(mjVERSION_HEADER) + "'s headers: rebuild it");
  }
  step = symbol<void(const mjModel*, mjData*)>(handle, "mj_step");
  kinematics = symbol<void(const mjModel*, mjData*)>(handle, "mj_kinematics");
  collision = symbol<void(const mjModel*, mjData*)>(handle, "mj_collision");
  object_velocity = symbol<void(const mjModel*, const mjData*, int, int, mjtNum*, int)>(
      handle, "mj_objectVelocity");
  // the handle stays open: the mujoco module holds the library for the process's life
}

MujocoPeriods::MujocoPeriods(mjModel* model, mjData* data, MujocoLibrary library,
                             JointServo& servo, MujocoWorld world, DotProduct* ddot)
    : model_(model), data_(data), library_(library), servo_(servo), world_(world), ddot_(ddot) {
  const auto inside = [](int index, int size) { return index >= 0 && index < size; };
  if (world.medium_ticks < 1 || !(world.fine_step > 0.0)) {
    throw std::invalid_argument("the fine step and the medium step's ticks must be positive");
  }
  if (model->nu != 6 || model->nv < 6 + 6 || !inside(world.plate_geom, model->ngeom) ||
      !inside(world.ball_geom, model->ngeom) || !inside(world.ball_qpos, model->nq) ||
      !inside(world.ball_qpos + 6, model->nq) || !inside(world.ball_dof, model->nv) ||
      !inside(world.ball_dof + 5, model->nv)) {
    throw std::invalid_argument("the model is not the arm's with its six motors and the ball");
  }
}

double MujocoPeriods::norm(const double* v) const {
  int n = 3, one = 1;
  return std::sqrt(ddot_(&n, const_cast<double*>(v), &one, const_cast<double*>(v), &one));
}

bool MujocoPeriods::at_rest() const {
  for (int i = 0; i < 6; ++i) {
    if (!(std::fabs(data_->qvel[i]) < world_.rest_speed)) return false;
  }
  return true;
}

bool MujocoPeriods::quiet(const PeriodState& state, double dt, double slack) {
  if (state.ball == kResting) return true;
  if (state.touching) return false;
  const double* centre = data_->geom_xpos + 3 * world_.plate_geom;
  const double* ball = data_->qpos + world_.ball_qpos;
  const double* ball_velocity = data_->qvel + world_.ball_dof;
  const double ball_speed = norm(ball_velocity);
  const double offset[3] = {ball[0] - centre[0], ball[1] - centre[1], ball[2] - centre[2]};
  const double sphere_gap = norm(offset) - world_.plate_corner - world_.ball_radius;
  // NumPy's sum of six: one after the other
  double speeds = std::fabs(data_->qvel[0]);
  for (int i = 1; i < 6; ++i) speeds = speeds + std::fabs(data_->qvel[i]);
  const double fastest = world_.plate_reach * speeds + ball_speed;
  if (sphere_gap > 2.0 * fastest * dt + slack) return true;
  double twist[6];  // (angular, linear) at the plate's centre, world axes
  library_.object_velocity(model_, data_, mjOBJ_GEOM, world_.plate_geom, twist, 0);
  const double relative[3] = {twist[3] - ball_velocity[0], twist[4] - ball_velocity[1],
                              twist[5] - ball_velocity[2]};
  const double reach =
      2.0 * (norm(relative) + norm(twist) * world_.plate_corner) * dt + slack;
  if (sphere_gap > reach) return true;
  // geometry.plate_ball_distance: the ball's centre in the plate's frame (NumPy's einsum
  // over the row-major rotation adds the products in order), the norm of the positive
  // excess (its squares added in order) plus the largest excess where it is negative
  const double* R = data_->geom_xmat + 9 * world_.plate_geom;
  double excess[3], outside[3];
  for (int i = 0; i < 3; ++i) {
    const double local = (R[i] * offset[0] + R[3 + i] * offset[1]) + R[6 + i] * offset[2];
    excess[i] = std::fabs(local) - world_.half_extents[i];
    outside[i] = std::isnan(excess[i]) ? excess[i] : std::max(excess[i], 0.0);
  }
  const double squares = outside[0] * outside[0] + outside[1] * outside[1] + outside[2] * outside[2];
  double largest = excess[0];  // NumPy's max: a NaN wins
  for (int i = 1; i < 3; ++i) {
    largest = std::isnan(largest) || std::isnan(excess[i]) ? NAN : std::max(largest, excess[i]);
  }
  const double inside = std::isnan(largest) ? largest : std::min(largest, 0.0);
  const double gap = (std::sqrt(squares) + inside) - world_.ball_radius;
  return !(gap < reach);
}

bool MujocoPeriods::arm_contact() const {
  for (int k = 0; k < data_->ncon; ++k) {
    const int* pair = data_->contact[k].geom;
    if (pair[0] != world_.ball_geom && pair[1] != world_.ball_geom) continue;
    int other = pair[0] == world_.ball_geom ? pair[1] : pair[0];
    if (other < 0) other += model_->ngeom;  // a flex's -1, indexed as NumPy indexes it
    if (model_->geom_bodyid[other] != 0) return true;  // the ground and the base do not strike
  }
  return false;
}

std::size_t MujocoPeriods::run(PeriodState& state, const Joints& command,
                               const Joints& acceleration, double dt, double max_time,
                               std::size_t count, const double* noise, const ServoGains& gains,
                               bool until_rest, const PeriodRows& rows, PeriodStop& stop) {
  double* qpos = data_->qpos;
  double* qvel = data_->qvel;
  const int bq = world_.ball_qpos, bd = world_.ball_dof;
  stop = PeriodStop::kCount;
  std::size_t n = 0;
  for (; n < count; ++n) {
    if (!(state.t <= max_time)) {
      stop = PeriodStop::kTime;
      break;
    }
    if (state.pending) {  // Python holds the period's instants back until the contact ends
      stop = PeriodStop::kPending;
      break;
    }
    const bool fine = !quiet(state, dt, world_.near);
    rows.t[n] = state.t;
    for (int i = 0; i < 6; ++i) {
      rows.q[6 * n + i] = qpos[i];
      rows.qd[6 * n + i] = qvel[i];
    }
    for (int i = 0; i < 3; ++i) {
      rows.ball_position[3 * n + i] = qpos[bq + i];
      rows.ball_velocity[3 * n + i] = qvel[bd + i];
    }
    Joints q = Eigen::Map<const Joints>(qpos), v = Eigen::Map<const Joints>(qvel);
    if (noise != nullptr) {
      for (int i = 0; i < 6; ++i) q[i] = q[i] + noise[6 * n + i];
    }
    double ratio = 0.0;
    const Joints applied =
        servo_.drive(q, v, servo_.torque(q, v, command, acceleration, dt, gains), ratio);
    if (ratio > state.peak) state.peak = ratio;
    for (int i = 0; i < 6; ++i) data_->ctrl[i] = applied[i];
    if (steps(state, dt, fine, 0)) {
      stop = PeriodStop::kStep;
      return n + 1;
    }
    state.t = static_cast<double>(state.periods + 1) * dt;
    state.periods += 1;
    // a diverged integration: MuJoCo resets the state (and warns) rather than keep a NaN
    bool diverged = false;
    for (const int w : {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC}) {
      diverged = diverged || data_->warning[w].number > 0;
    }
    for (int i = 0; i < 6; ++i) diverged = diverged || !(std::fabs(qvel[i]) <= world_.runaway[i]);
    if (diverged) {  // NaN too
      stop = PeriodStop::kRunaway;
      return n + 1;
    }
    if (until_rest && state.ball != kFlying && at_rest()) {
      stop = PeriodStop::kRest;
      return n + 1;
    }
  }
  return n;
}

bool MujocoPeriods::steps(PeriodState& state, double dt, bool fine, long k) {
  // MujocoPhysics._steps: the period in steps of `unit`; near the ball, the 10 us step only
  // within a medium step's reach of a touch
  const double r = world_.ball_radius, g = world_.gravity;
  const double medium = world_.medium_ticks * world_.fine_step;  // MEDIUM_TICKS * fine_step
  const double unit = fine ? world_.fine_step : world_.coarse_step;
  const long ticks = std::max(1L, std::lround(std::nearbyint(dt / unit)));
  const double* qpos = data_->qpos + world_.ball_qpos;
  const double* qvel = data_->qvel + world_.ball_dof;
  while (k < ticks) {
    long n = 1;
    if (fine && k + world_.medium_ticks <= ticks && quiet(state, medium, world_.near_medium)) {
      n = world_.medium_ticks;
    }
    const double h = static_cast<double>(n) * unit;
    model_->opt.timestep = h;
    const bool flying = state.ball == kFlying;
    Eigen::Vector3d position, velocity;
    if (flying) {
      position = Eigen::Map<const Eigen::Vector3d>(qpos);
      velocity = Eigen::Map<const Eigen::Vector3d>(qvel);
    }
    library_.step(model_, data_);
    k += n;
    library_.kinematics(model_, data_);
    library_.collision(model_, data_);
    // Python's code for the step: a touch beginning or ending, or a landing to look for
    const bool touch = state.ball != kResting && arm_contact() != state.touching;
    const bool landing =
        flying && !(position[2] - r > std::fabs(velocity[2]) * h - 0.5 * g * h * h);
    if (touch || landing) {
      state.ticks = k;
      state.fine = fine;
      state.step = h;
      state.before_position = position;
      state.before_velocity = velocity;
      return true;
    }
  }
  return false;
}

}  // namespace flyswatter
