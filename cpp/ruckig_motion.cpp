#include "ruckig_motion.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include <ruckig/ruckig.hpp>

namespace flyswatter {

namespace {

constexpr std::size_t kColumns = 8;  // a phase table's row: seven phases' starts and the end

using Calculator = ruckig::Ruckig<ruckig::DynamicDOFs, ruckig::StandardVector, true>;
using Input = ruckig::InputParameter<ruckig::DynamicDOFs>;
using Path = ruckig::Trajectory<ruckig::DynamicDOFs>;

void check_size(const std::vector<double>& values, std::size_t dofs, const char* name) {
  if (values.size() != dofs) {
    throw std::invalid_argument(std::string(name) + " must have one value per joint");
  }
}

Input input_of(const JointState& start, const JerkLimits& limits) {
  const std::size_t d = start.q.size();
  if (d == 0) throw std::invalid_argument("a Ruckig motion needs at least one joint");
  check_size(start.qd, d, "the start velocity");
  check_size(start.qdd, d, "the start acceleration");
  check_size(limits.velocity, d, "the velocity limit");
  check_size(limits.acceleration, d, "the acceleration limit");
  check_size(limits.jerk, d, "the jerk limit");
  Input input(d);
  input.current_position = start.q;
  input.current_velocity = start.qd;
  input.current_acceleration = start.qdd;
  input.max_velocity = limits.velocity;
  input.max_acceleration = limits.acceleration;
  input.max_jerk = limits.jerk;
  return input;
}

// The phases of a one-section trajectory, as RuckigPhases holds them (the table the
// Python side read from Ruckig's profiles before: tests/reference/ruckig_motion.py).
PhaseTable table_of(const Path& path) {
  const auto profiles = path.get_profiles();
  if (profiles.size() != 1) {
    throw std::invalid_argument("only one-section trajectories (no waypoints) are tabulated");
  }
  const auto& section = profiles[0];
  const std::size_t d = section.size();
  PhaseTable table;
  for (auto* rows : {&table.starts, &table.p, &table.v, &table.a, &table.j}) {
    rows->resize(d * kColumns);
  }
  table.brake.resize(d);
  for (auto* rows : {&table.brake_starts, &table.brake_p, &table.brake_v, &table.brake_a,
                     &table.brake_j}) {
    rows->resize(d * 2);
  }
  for (std::size_t dof = 0; dof < d; ++dof) {
    const ruckig::Profile& profile = section[dof];
    const std::size_t row = dof * kColumns;
    double start = 0.0;  // the phases' starts, summed as Ruckig's t_sum
    for (std::size_t i = 0; i < kColumns; ++i) {
      table.starts[row + i] = start;
      if (i < 7) start = start + profile.t[i];
      table.p[row + i] = profile.p[i];
      table.v[row + i] = profile.v[i];
      table.a[row + i] = profile.a[i];
      table.j[row + i] = i < 7 ? profile.j[i] : 0.0;
    }
    const ruckig::BrakeProfile& brake = profile.brake;
    table.brake[dof] = brake.duration;
    table.brake_starts[2 * dof] = 0.0;
    table.brake_starts[2 * dof + 1] = brake.t[0];
    for (std::size_t k = 0; k < 2; ++k) {
      table.brake_p[2 * dof + k] = brake.p[k];
      table.brake_v[2 * dof + k] = brake.v[k];
      table.brake_a[2 * dof + k] = brake.a[k];
      table.brake_j[2 * dof + k] = brake.j[k];
    }
  }
  return table;
}

}  // namespace

struct RuckigMotion::Impl {
  explicit Impl(std::size_t dofs) : path(dofs) {}
  Path path;
};

RuckigMotion::RuckigMotion(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)),
      phases_(std::make_shared<const RuckigPhases>(table_of(impl_->path),
                                                   impl_->path.get_duration())) {}

RuckigMotion::~RuckigMotion() = default;

int RuckigMotion::dofs() const { return phases_->dofs(); }

double RuckigMotion::duration() const { return impl_->path.get_duration(); }

void RuckigMotion::at_time(double t, double* q, double* qd, double* qdd) const {
  const std::size_t d = impl_->path.degrees_of_freedom;
  t = std::min(std::max(t, 0.0), duration());
  std::vector<double> position(d), velocity(d), acceleration(d);
  impl_->path.at_time(t, position, velocity, acceleration);
  std::copy(position.begin(), position.end(), q);
  std::copy(velocity.begin(), velocity.end(), qd);
  std::copy(acceleration.begin(), acceleration.end(), qdd);
}

std::pair<std::vector<double>, std::vector<double>> RuckigMotion::peak_rates() const {
  const PhaseTable& table = phases_->table();
  const std::size_t d = table.brake.size();
  std::vector<double> speed(d, 0.0), acceleration(d, 0.0);
  struct Phase {
    double v, a, j, length;
  };
  for (std::size_t dof = 0; dof < d; ++dof) {
    const std::size_t row = dof * kColumns, pair = 2 * dof;
    std::vector<Phase> phases;
    if (table.brake[dof] > 0.0) {
      const double ends[3] = {table.brake_starts[pair], table.brake_starts[pair + 1],
                              table.brake[dof]};
      for (std::size_t k = 0; k < 2; ++k) {
        phases.push_back({table.brake_v[pair + k], table.brake_a[pair + k],
                          table.brake_j[pair + k], ends[k + 1] - ends[k]});
      }
    }
    for (std::size_t k = 0; k < 7; ++k) {
      phases.push_back({table.v[row + k], table.a[row + k], table.j[row + k],
                        table.starts[row + k + 1] - table.starts[row + k]});
    }
    double top_speed = std::abs(table.v[row + 7]), top_acceleration = std::abs(table.a[row + 7]);
    // the maxima of absolute values, in the reference's order
    for (const Phase& phase : phases) {
      top_speed = std::max(top_speed, std::abs(phase.v));
      top_acceleration = std::max(top_acceleration, std::abs(phase.a));
    }
    for (const Phase& phase : phases) {
      const double v = phase.v, a = phase.a, j = phase.j, length = phase.length;
      top_acceleration = std::max(top_acceleration, std::abs(a + j * length));
      top_speed = std::max(top_speed, std::abs(v + a * length + 0.5 * j * length * length));
      if (j != 0.0 && 0.0 < -a / j && -a / j < length) {
        top_speed = std::max(top_speed, std::abs(v - 0.5 * a * a / j));
      }
    }
    speed[dof] = top_speed;
    acceleration[dof] = top_acceleration;
  }
  return {speed, acceleration};
}

std::shared_ptr<RuckigMotion> make_motion(std::unique_ptr<RuckigMotion::Impl> impl) {
  return std::shared_ptr<RuckigMotion>(new RuckigMotion(std::move(impl)));
}

namespace {

std::shared_ptr<RuckigMotion> calculate(const Input& input) {
  const std::size_t d = input.degrees_of_freedom;
  auto impl = std::make_unique<RuckigMotion::Impl>(d);
  Calculator otg(d);
  ruckig::Result result;
  try {
    result = otg.calculate(input, impl->path);
  } catch (const ruckig::RuckigError& error) {
    std::string message = error.what();
    std::replace(message.begin(), message.end(), '\n', ' ');
    const auto first = message.find_first_not_of(" \t\r");
    const auto last = message.find_last_not_of(" \t\r");
    throw RuckigFailure(first == std::string::npos ? std::string()
                                                   : message.substr(first, last - first + 1));
  }
  if (result != ruckig::Result::Working && result != ruckig::Result::Finished) {
    throw RuckigFailure("ruckig: result " + std::to_string(static_cast<int>(result)));
  }
  return make_motion(std::move(impl));
}

}  // namespace

std::shared_ptr<RuckigMotion> ruckig_reach(const JointState& start, const JointState& target,
                                           const JerkLimits& limits,
                                           std::optional<double> minimum_duration) {
  Input input = input_of(start, limits);
  const std::size_t d = start.q.size();
  check_size(target.q, d, "the target position");
  check_size(target.qd, d, "the target velocity");
  check_size(target.qdd, d, "the target acceleration");
  input.target_position = target.q;
  input.target_velocity = target.qd;
  input.target_acceleration = target.qdd;
  if (minimum_duration) input.minimum_duration = *minimum_duration;
  return calculate(input);
}

std::shared_ptr<RuckigMotion> ruckig_stop(const JointState& start, const JerkLimits& limits) {
  Input input = input_of(start, limits);
  const std::size_t d = start.q.size();
  input.control_interface = ruckig::ControlInterface::Velocity;
  input.target_velocity = std::vector<double>(d, 0.0);
  input.target_acceleration = std::vector<double>(d, 0.0);
  return calculate(input);
}

std::shared_ptr<RuckigMotion> aligned_reach(const JointState& start, const JointState& target,
                                            const JerkLimits& limits, const Alignment& alignment) {
  // the duration asked of Ruckig: at least `least` (Python's max(duration, least))
  const auto make = [&](std::optional<double> duration) {
    std::optional<double> asked = duration;
    if (alignment.least) asked = duration ? (*duration < *alignment.least ? *alignment.least
                                                                          : *duration)
                                          : alignment.least;
    return ruckig_reach(start, target, limits, asked);
  };
  const double dt = alignment.period, tolerance = alignment.tolerance;
  const std::shared_ptr<RuckigMotion> natural = make(std::nullopt);
  const double end = alignment.offset + natural->duration();
  const double first = std::ceil(end / dt - 0.5 - tolerance / dt);
  for (int k = 0; k < alignment.tries; ++k) {
    const double middle = (first + static_cast<double>(k) + 0.5) * dt;
    const std::shared_ptr<RuckigMotion> motion =
        std::abs(middle - end) <= tolerance ? natural : make(middle - alignment.offset);
    if (std::abs(alignment.offset + motion->duration() - middle) <= tolerance) return motion;
  }
  throw RuckigFailure("no approach ends in the middle of a control period");
}

std::pair<std::shared_ptr<RuckigMotion>, std::vector<double>> hit_approach(
    const std::vector<double>& q_start, const std::vector<double>& q,
    const std::vector<double>& qd, const std::vector<double>& braking,
    const std::vector<double>& scales, const JerkLimits& limits, const Alignment& alignment) {
  const std::size_t d = q_start.size();
  check_size(braking, d, "the braking acceleration");
  const std::vector<double> zero(d, 0.0);
  const JointState rest{q_start, zero, zero};
  // Ruckig refuses a target whose acceleration would push a joint past its speed limit;
  // then a weaker one (the follow-through check says whether it suffices)
  for (const double scale : scales) {
    std::vector<double> qdd(d);
    for (std::size_t i = 0; i < d; ++i) qdd[i] = scale * braking[i];
    try {
      return {aligned_reach(rest, JointState{q, qd, qdd}, limits, alignment), qdd};
    } catch (const RuckigFailure&) {
    }
  }
  return {aligned_reach(rest, JointState{q, qd, zero}, limits, alignment), zero};
}

std::pair<std::shared_ptr<RuckigMotion>, std::shared_ptr<RuckigMotion>> brake_and_return(
    const JointState& hit, const std::vector<double>& q_start, const JerkLimits& limits) {
  const std::size_t d = hit.q.size();
  check_size(q_start, d, "the start pose");
  std::shared_ptr<RuckigMotion> brake = ruckig_stop(hit, limits);
  std::vector<double> q_stop(d), qd_stop(d), qdd_stop(d);
  brake->at_time(brake->duration(), q_stop.data(), qd_stop.data(), qdd_stop.data());
  const std::vector<double> zero(d, 0.0);
  std::shared_ptr<RuckigMotion> back =
      ruckig_reach(JointState{q_stop, zero, zero}, JointState{q_start, zero, zero}, limits,
                   std::nullopt);
  return {std::move(brake), std::move(back)};
}

}  // namespace flyswatter
