// The Python bindings of the MuJoCo arm's joint servo (servo.hpp) and quiet periods
// (mujoco_periods.hpp).
#include "mujoco_bindings.hpp"

#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "array_rows.hpp"
#include "capsules.hpp"
#include "mujoco_periods.hpp"
#include "mujoco_stretch.hpp"
#include "servo.hpp"
#include "stretch_bindings.hpp"

namespace nb = nanobind;

namespace flyswatter {
namespace {

using Vector = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Matrix = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

Joints joints_of(const Vector& array, const char* name) {
  if (array.shape(0) != 6) throw std::invalid_argument(std::string(name) + " must have 6 values");
  return Eigen::Map<const Joints>(array.data());
}

// A new NumPy array of the values, shaped (n,) or (rows, columns).
nb::ndarray<nb::numpy, double> array_of(const double* values, std::size_t rows,
                                        std::size_t columns = 0) {
  const std::size_t n = columns == 0 ? rows : rows * columns;
  auto* data = new double[n > 0 ? n : 1];
  std::copy(values, values + n, data);
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  if (columns == 0) return nb::ndarray<nb::numpy, double>(data, {rows}, owner);
  return nb::ndarray<nb::numpy, double>(data, {rows, columns}, owner);
}

ServoGains gains_of(double kp, double kd, double observer_time, double authority) {
  return ServoGains{kp, kd, observer_time, authority};
}

// An object of the mujoco module's type `name` (MjModel, MjData)?
bool is_mujoco(const nb::object& object, const char* name) {
  const nb::handle type = object.type();
  return nb::cast<std::string>(type.attr("__module__")) == "mujoco._structs" &&
         nb::cast<std::string>(type.attr("__name__")) == name;
}

std::uintptr_t address_of(const nb::object& object) {
  return nb::cast<std::uintptr_t>(object.attr("_address"));
}

// A ValueError unless the ball's state is 0 (waiting), 1 (flying) or 2 (resting).
void check_ball(int ball) {
  if (ball < kWaiting || ball > kResting) {
    throw std::invalid_argument("the ball's state must be 0, 1 or 2");
  }
}

// A ValueError unless the drawn noise is none (0, 6) or a row for each of `rows` periods.
void check_noise(const Matrix& noise, std::size_t rows, const char* name) {
  if (noise.shape(0) != 0 && (noise.shape(0) < rows || noise.shape(1) != 6)) {
    throw std::invalid_argument(std::string("noise must be (0, 6) or (") + name + ", 6)");
  }
}

// The world's state between periods, as Python's backend keeps it.
PeriodState world_state(double t, long periods, int ball, bool touching, bool pending,
                        double peak) {
  PeriodState state;
  state.t = t;
  state.periods = periods;
  state.ball = ball;
  state.touching = touching;
  state.pending = pending;
  state.peak = peak;
  return state;
}

// The periods of one episode's model and data (kept alive here), with the rows of its last
// run.
class QuietPeriods {
 public:
  QuietPeriods(nb::object model, nb::object data, MujocoPeriods periods)
      : model_(std::move(model)), data_(std::move(data)), periods_(periods) {}

  nb::tuple run(double t, long periods, int ball, bool touching, bool pending, double peak,
                const Vector& command, const Vector& acceleration, double dt, double max_time,
                std::size_t count, const Matrix& noise, double kp, double kd,
                double observer_time, double authority, bool until_rest) {
    check_ball(ball);
    if (periods < 0 || !(dt > 0.0)) throw std::invalid_argument("periods >= 0 and dt > 0");
    check_noise(noise, count, "count");
    PeriodState state = world_state(t, periods, ball, touching, pending, peak);
    t_.resize(count);
    q_.resize(6 * count);
    qd_.resize(6 * count);
    ball_position_.resize(3 * count);
    ball_velocity_.resize(3 * count);
    const PeriodRows rows{t_.data(), q_.data(), qd_.data(), ball_position_.data(),
                          ball_velocity_.data()};
    PeriodStop stop = PeriodStop::kCount;
    const std::size_t n =
        periods_.run(state, joints_of(command, "command"), joints_of(acceleration, "acceleration"),
                     dt, max_time, count, noise.shape(0) != 0 ? noise.data() : nullptr,
                     gains_of(kp, kd, observer_time, authority), until_rest, rows, stop);
    return nb::make_tuple(
        n, static_cast<int>(stop), state.t, state.periods, state.peak, state.ticks, state.fine,
        state.step, array_of(state.before_position.data(), 3),
        array_of(state.before_velocity.data(), 3),
        array_of(t_.data(), n), array_of(q_.data(), n, 6), array_of(qd_.data(), n, 6),
        array_of(ball_position_.data(), n, 3), array_of(ball_velocity_.data(), n, 3));
  }

  nb::tuple steps(int ball, bool touching, double dt, bool fine, long ticks) {
    check_ball(ball);
    if (!(dt > 0.0) || ticks < 0) throw std::invalid_argument("dt > 0 and ticks >= 0");
    PeriodState state;
    state.ball = ball;
    state.touching = touching;
    const bool handed = periods_.steps(state, dt, fine, ticks);
    return nb::make_tuple(handed, state.ticks, state.step,
                          array_of(state.before_position.data(), 3),
                          array_of(state.before_velocity.data(), 3));
  }

  bool quiet(int ball, bool touching, double dt, double slack) {
    check_ball(ball);
    PeriodState state;
    state.ball = ball;
    state.touching = touching;
    return periods_.quiet(state, dt, slack);
  }

 MujocoPeriods& core() { return periods_; }

 private:
  nb::object model_, data_;  // the mujoco objects whose structs the periods step
  MujocoPeriods periods_;
  std::vector<double> t_, q_, qd_, ball_position_, ball_velocity_;
};

// A MuJoCo episode's stretches, with the rows of the last.
class QuietStretch {
 public:
  QuietStretch(nb::handle stretch, QuietPeriods& periods, const Matrix& acceleration)
      : stretch_(nb::borrow(stretch)),
        core_(kinematic_stretch(stretch), periods.core(),
              acceleration.shape(0) == 0 ? RowMatrixX6(0, 6)
                                         : rows_of<RowMatrixX6>(acceleration, "acceleration", 6)) {}

  nb::tuple run(const Vector& q, long period, const Vector& certified_q, const Vector& slack,
                const Vector& revolved, long covered, double t, long periods, int ball,
                bool touching, bool pending, double torque_peak, std::size_t capacity,
                const Matrix& noise,
                double kp, double kd, double observer_time, double authority,
                const nb::object& exact) {
    StretchState state =
        stretch_state(stretch_, q, period, certified_q, slack, revolved, covered);
    check_ball(ball);
    check_noise(noise, capacity, "capacity");
    PeriodState world = world_state(t, periods, ball, touching, pending, torque_peak);
    t_.resize(capacity);
    q_.resize(6 * capacity);
    qd_.resize(6 * capacity);
    ball_position_.resize(3 * capacity);
    ball_velocity_.resize(3 * capacity);
    phase_.resize(capacity);
    const StretchRows rows{t_.data(), q_.data(), qd_.data(), ball_position_.data(),
                           ball_velocity_.data(), phase_.data()};
    int stop = 0;
    const std::size_t n = core_.run(state, world, capacity,
                                    noise.shape(0) != 0 ? noise.data() : nullptr,
                                    gains_of(kp, kd, observer_time, authority), rows, stop,
                                    exact_check(stretch_, exact));
    auto* phases = new long[n > 0 ? n : 1];
    std::copy(phase_.begin(), phase_.begin() + static_cast<std::ptrdiff_t>(n), phases);
    nb::capsule owner(phases, [](void* p) noexcept { delete[] static_cast<long*>(p); });
    return nb::make_tuple(
        n, stop, state.covered, state.peak, world.t, world.periods, world.peak, world.ticks,
        world.fine, world.step, array_of(world.before_position.data(), 3),
        array_of(world.before_velocity.data(), 3),
        array_of(t_.data(), n), array_of(q_.data(), n, 6), array_of(qd_.data(), n, 6),
        array_of(ball_position_.data(), n, 3), array_of(ball_velocity_.data(), n, 3),
        nb::ndarray<nb::numpy, long>(phases, {n}, owner));
  }

 private:
  nb::object stretch_;  // the Python KinematicStretch whose core runs the commands
  MujocoStretch core_;
  std::vector<double> t_, q_, qd_, ball_position_, ball_velocity_;
  std::vector<long> phase_;
};

}  // namespace

void bind_mujoco(nb::module_& m) {
  nb::class_<JointServo>(m, "JointServo",
                         "The MuJoCo arm's joint controller: computed torque, PD, a "
                         "disturbance observer, and the drive's clipping and delay.")
      .def(
          "__init__",
          [](JointServo* self, InverseDynamics& dynamics, const Vector& q, const Vector& limits,
             int delay_periods) {
            new (self) JointServo(dynamics, joints_of(q, "q"), joints_of(limits, "limits"),
                                  delay_periods);
          },
          nb::keep_alive<1, 2>(), nb::arg("dynamics"), nb::arg("q"), nb::arg("limits"),
          nb::arg("delay_periods"),
          "The arm's inverse dynamics (6 joints), the arm at rest at q (6,), the torque "
          "limits (6,) [N m] and the whole periods a torque takes to reach the motors.")
      .def(
          "torque",
          [](JointServo& self, const Vector& q, const Vector& qd, const Vector& command,
             const Vector& acceleration, double dt, double kp, double kd, double observer_time,
             double authority) {
            const Joints tau = self.torque(joints_of(q, "q"), joints_of(qd, "qd"),
                                           joints_of(command, "command"),
                                           joints_of(acceleration, "acceleration"), dt,
                                           gains_of(kp, kd, observer_time, authority));
            return array_of(tau.data(), 6);
          },
          nb::arg("q"), nb::arg("qd"), nb::arg("command"), nb::arg("acceleration"), nb::arg("dt"),
          nb::arg("kp"), nb::arg("kd"), nb::arg("observer_time"), nb::arg("authority"),
          "The unclipped motor torques (6,) for the period from the measured (q, qd).")
      .def(
          "sent",
          [](JointServo& self, const Vector& q, const Vector& qd, const Vector& tau) {
            self.sent(joints_of(q, "q"), joints_of(qd, "qd"), joints_of(tau, "tau"));
          },
          nb::arg("q"), nb::arg("qd"), nb::arg("tau"),
          "The torque sent to the motors for the period that starts at (q, qd).")
      .def(
          "drive",
          [](JointServo& self, const Vector& q, const Vector& qd, const Vector& tau) {
            double ratio = 0.0;
            const Joints now =
                self.drive(joints_of(q, "q"), joints_of(qd, "qd"), joints_of(tau, "tau"), ratio);
            return nb::make_tuple(array_of(now.data(), 6), ratio);
          },
          nb::arg("q"), nb::arg("qd"), nb::arg("tau"),
          "(the torque reaching the motors now, max |tau_i| / limit_i): tau clipped to the "
          "limits and sent, delayed by the whole periods asked.")
      .def_prop_ro(
          "reference", [](const JointServo& self) { return array_of(self.reference.data(), 6); },
          nb::rv_policy::move, "The reference [rad] at the next period's start.")
      .def_prop_ro(
          "disturbance",
          [](const JointServo& self) { return array_of(self.disturbance.data(), 6); },
          nb::rv_policy::move, "The observer's disturbance estimate [N m].");

  nb::class_<QuietPeriods>(m, "MujocoPeriods",
                          "An episode's MuJoCo control periods, run natively.")
      .def(
          "__init__",
          [](QuietPeriods* self, const nb::object& model, const nb::object& data,
             const std::string& library,
             JointServo& servo, int plate_geom, int ball_geom, int ball_qpos, int ball_dof,
             double coarse_step, double plate_reach, double plate_corner,
             const Vector& half_extents, double ball_radius, double near, double fine_step,
             long medium_ticks, double near_medium, double gravity, double rest_speed,
             const Vector& runaway, const nb::object& ddot) {
            if (half_extents.shape(0) != 3) {
              throw std::invalid_argument("half_extents must have 3 values");
            }
            if (runaway.shape(0) != 6) throw std::invalid_argument("runaway must have 6 values");
            if (!is_mujoco(model, "MjModel") || !is_mujoco(data, "MjData") ||
                address_of(data.attr("model")) != address_of(model)) {
              throw std::invalid_argument("model and data must be an MjModel and its MjData");
            }
            MujocoWorld world;
            world.plate_geom = plate_geom;
            world.ball_geom = ball_geom;
            world.ball_qpos = ball_qpos;
            world.ball_dof = ball_dof;
            world.coarse_step = coarse_step;
            world.plate_reach = plate_reach;
            world.plate_corner = plate_corner;
            world.half_extents = Eigen::Map<const Eigen::Vector3d>(half_extents.data());
            world.ball_radius = ball_radius;
            world.near = near;
            world.fine_step = fine_step;
            world.medium_ticks = medium_ticks;
            world.near_medium = near_medium;
            world.gravity = gravity;
            world.rest_speed = rest_speed;
            world.runaway = Eigen::Map<const Joints>(runaway.data());
            if (!(coarse_step > 0.0)) throw std::invalid_argument("coarse_step must be > 0");
            new (self) QuietPeriods(
                model, data,
                MujocoPeriods(reinterpret_cast<mjModel*>(address_of(model)),
                              reinterpret_cast<mjData*>(address_of(data)), MujocoLibrary(library),
                              servo, world, routine<DotProduct>(ddot, "ddot")));
          },
          nb::keep_alive<1, 5>(), nb::arg("model"), nb::arg("data"), nb::arg("library"),
          nb::arg("servo"), nb::arg("plate_geom"), nb::arg("ball_geom"), nb::arg("ball_qpos"),
          nb::arg("ball_dof"), nb::arg("coarse_step"), nb::arg("plate_reach"),
          nb::arg("plate_corner"), nb::arg("half_extents"), nb::arg("ball_radius"),
          nb::arg("near"), nb::arg("fine_step"), nb::arg("medium_ticks"), nb::arg("near_medium"),
          nb::arg("gravity"),
          nb::arg("rest_speed"), nb::arg("runaway"), nb::arg("ddot"),
          "An MjModel and its MjData (the mujoco module's), the "
          "path of the MuJoCo library the mujoco module loaded, the episode's servo, the "
          "plate's and the ball's geoms, the ball's qpos and dof addresses, the coarse step "
          "[s], the plate's reach, its centre-to-corner distance, its box's half extents (3,), "
          "the ball's radius, the "
          "near slack [m], the fine step [s], the fine steps in a medium one and its near "
          "slack [m], the scenario's gravity [m/s^2], the rest speed [rad/s], the runaway "
          "speeds (6,) [rad/s] (a run stops after a period that leaves a joint faster) and "
          "SciPy's ddot.")
      .def("run", &QuietPeriods::run, nb::arg("t"), nb::arg("periods"), nb::arg("ball"),
           nb::arg("touching"), nb::arg("pending"), nb::arg("peak"), nb::arg("command"),
           nb::arg("acceleration"), nb::arg("dt"), nb::arg("max_time"), nb::arg("count"),
           nb::arg("noise"), nb::arg("kp"), nb::arg("kd"), nb::arg("observer_time"),
           nb::arg("authority"), nb::arg("until_rest"),
           "Runs at most count periods of the command (6,) and acceleration (6,) from the "
           "backend's state (t, periods, ball state 0/1/2, touching, an impact's instants "
           "held back, peak torque ratio), each with its row of noise (count, 6) ((0, 6): "
           "none). Returns (periods started, why it stopped: 0 count, 1 Python holds the "
           "next one's instants back, 2 a step of the last needs Python, 3 at rest, 4 past "
           "max_time; t, periods, peak; the last period's steps taken, whether they were "
           "fine, the last step [s] and the ball's position and velocity before it (stop 2); "
           "the rows t, q, qd, ball position, ball velocity).")
      .def("steps", &QuietPeriods::steps, nb::arg("ball"), nb::arg("touching"), nb::arg("dt"),
           nb::arg("fine"), nb::arg("ticks"),
           "The rest of a period of dt from its step `ticks` on (fine: of the fine step), "
           "the motors' command as it is: (whether a step of it needs Python, the steps "
           "taken, the last step [s], the ball's position and velocity before it).")
      .def("quiet", &QuietPeriods::quiet, nb::arg("ball"), nb::arg("touching"), nb::arg("dt"),
           nb::arg("slack"),
           "Whether the backend's near test of dt with slack [m] says no from the data's "
           "state, the ball in state 0/1/2, touching or not.");

  nb::class_<QuietStretch>(m, "MujocoStretch",
                           "A MuJoCo episode's plan periods run natively, commands and "
                           "filter included.")
      .def(nb::init<nb::handle, QuietPeriods&, const Matrix&>(), nb::keep_alive<1, 3>(),
           nb::arg("stretch"), nb::arg("periods"), nb::arg("acceleration"),
           "The plan's KinematicStretch (its table and the filter's rates), the episode's "
           "MujocoPeriods and the table's accelerations (n, 6) ((0, 6): none).")
      .def("run", &QuietStretch::run, nb::arg("q"), nb::arg("period"), nb::arg("certified_q"),
           nb::arg("slack"), nb::arg("revolved"), nb::arg("covered"), nb::arg("t"),
           nb::arg("periods"), nb::arg("ball"), nb::arg("touching"), nb::arg("pending"),
           nb::arg("torque_peak"), nb::arg("capacity"), nb::arg("noise"), nb::arg("kp"),
           nb::arg("kd"), nb::arg("observer_time"), nb::arg("authority"),
           nb::arg("exact") = nb::none(),
           "Runs periods from period k at the measured q while none needs Python's code, at "
           "most capacity: the filter's certificate and exact check as KinematicStretch.run's; "
           "the backend's state (t, periods, ball state, touching, held back, peak torque "
           "ratio) as MujocoPeriods.run's, each period's noise a row of noise (capacity, 6) "
           "((0, 6): none). Returns (periods started, why it stopped (KinematicStretch's "
           "reasons, 8 Python holds the period's instants back, 9 a step of the last period "
           "needs Python), covered, peak speed ratio, t, periods, peak torque ratio, the last "
           "period's steps taken, whether fine, its last step [s] and the ball's position and "
           "velocity before it (stop 9), and the rows t, q, qd, ball position, ball velocity, "
           "phase).");
}

}  // namespace flyswatter
