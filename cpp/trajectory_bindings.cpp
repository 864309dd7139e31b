// The Python classes of the planner's trajectories: built once from the numbers of the
// Python trajectory, then sampled a batch of times per call. Every array is checked here,
// so that a wrong shape is a ValueError and never a read out of bounds.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <initializer_list>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "trajectories.hpp"

namespace nb = nanobind;

namespace flyswatter {
namespace {

// Any C-contiguous float64 array: its dimensions are checked here, to raise ValueError.
using Array = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Owned = nb::ndarray<nb::numpy, double>;

std::string shape_text(std::initializer_list<long> shape) {
  std::string text = "(";
  for (const long size : shape) {
    if (text.size() > 1) text += ", ";
    text += size < 0 ? std::string("n") : std::to_string(size);
  }
  return text + (shape.size() == 1 ? ",)" : ")");
}

// The values of `array` if its shape is `shape` (-1: any size there).
std::vector<double> values(const Array& array, const char* name, std::initializer_list<long> shape) {
  bool fits = array.ndim() == shape.size();
  std::size_t axis = 0;
  for (const long size : shape) {
    if (fits && size >= 0 && array.shape(axis) != static_cast<std::size_t>(size)) fits = false;
    ++axis;
  }
  if (!fits) {
    throw std::invalid_argument(std::string(name) + " must be a " + shape_text(shape) +
                                " array of floats");
  }
  return std::vector<double>(array.data(), array.data() + array.size());
}

// The times of a batch: a 1-D array.
std::size_t times_of(const Array& times) {
  if (times.ndim() != 1) throw std::invalid_argument("times must be a 1-D array of floats");
  return times.shape(0);
}

constexpr std::size_t kMaxDofs = 64;  // joints of a trajectory: far more than any arm's

// A new (rows, columns) NumPy array that owns its values.
Owned owned(std::size_t rows, std::size_t columns, double** data) {
  if (columns != 0 && rows > std::numeric_limits<std::size_t>::max() / sizeof(double) / columns) {
    throw std::invalid_argument("the result would be too large");
  }
  *data = new double[rows * columns];
  nb::capsule owner(*data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return Owned(*data, {rows, columns}, owner);
}

// A new (n,) NumPy array holding `values`.
Owned owned_vector(const std::vector<double>& values) {
  double* data = new double[values.size()];
  std::copy(values.begin(), values.end(), data);
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return Owned(data, {values.size()}, owner);
}

}  // namespace

void bind_trajectories(nb::module_& m) {
  nb::class_<Trajectory>(m, "Trajectory",
                         "A joint trajectory over [0, duration], held at its end state after it.")
      .def_prop_ro("dofs", &Trajectory::dofs, "The number of joints.")
      .def_prop_ro("duration", &Trajectory::duration, "Length [s].")
      .def(
          "sample",
          [](const Trajectory& self, const Array& times) {
            const std::size_t n = times_of(times);
            const auto d = static_cast<std::size_t>(self.dofs());
            double *q, *qd, *qdd;
            auto out = std::make_tuple(owned(n, d, &q), owned(n, d, &qd), owned(n, d, &qdd));
            self.sample(times.data(), n, q, qd, qdd);
            return out;
          },
          nb::arg("times"), "(q, qd, qdd), each (n, dofs), at the (n,) times [s].");

  nb::class_<RuckigPhases, Trajectory>(m, "RuckigPhases",
                                       "A one-section Ruckig trajectory, from its phases.")
      .def(
          "__init__",
          [](RuckigPhases* self, const Array& starts, const Array& p, const Array& v,
             const Array& a, const Array& j, const Array& brake, const Array& brake_starts,
             const Array& brake_p, const Array& brake_v, const Array& brake_a,
             const Array& brake_j, double duration) {
            if (brake.ndim() != 1) throw std::invalid_argument("brake must be a (dofs,) array");
            const long d = static_cast<long>(brake.shape(0));
            PhaseTable table;
            table.starts = values(starts, "starts", {d, 8});
            table.p = values(p, "p", {d, 8});
            table.v = values(v, "v", {d, 8});
            table.a = values(a, "a", {d, 8});
            table.j = values(j, "j", {d, 8});
            table.brake = values(brake, "brake", {d});
            table.brake_starts = values(brake_starts, "brake_starts", {d, 2});
            table.brake_p = values(brake_p, "brake_p", {d, 2});
            table.brake_v = values(brake_v, "brake_v", {d, 2});
            table.brake_a = values(brake_a, "brake_a", {d, 2});
            table.brake_j = values(brake_j, "brake_j", {d, 2});
            new (self) RuckigPhases(std::move(table), duration);
          },
          nb::arg("starts"), nb::arg("p"), nb::arg("v"), nb::arg("a"), nb::arg("j"),
          nb::arg("brake"), nb::arg("brake_starts"), nb::arg("brake_p"), nb::arg("brake_v"),
          nb::arg("brake_a"), nb::arg("brake_j"), nb::arg("duration"),
          "Per joint (dofs rows): the phases' start times from the brake's end and the "
          "state (p, v, a) at each phase's start, the end state last, and the phases' jerks "
          "(0 last), (dofs, 8) each; the brake's durations (dofs,), its two phases' start "
          "times and (p, v, a, j), (dofs, 2) each; Ruckig's duration [s].")
      .def_prop_ro(
          "table",
          [](const RuckigPhases& self) {
            const PhaseTable& t = self.table();
            const auto d = static_cast<std::size_t>(self.dofs());
            nb::dict rows;
            const std::pair<const char*, const std::vector<double>*> named[] = {
                {"starts", &t.starts},       {"p", &t.p},
                {"v", &t.v},                 {"a", &t.a},
                {"j", &t.j},                 {"brake", &t.brake},
                {"brake_starts", &t.brake_starts}, {"brake_p", &t.brake_p},
                {"brake_v", &t.brake_v},     {"brake_a", &t.brake_a},
                {"brake_j", &t.brake_j}};
            for (const auto& [name, values] : named) {
              if (values == &t.brake) {  // (dofs,)
                rows[name] = owned_vector(*values);
                continue;
              }
              double* out;
              Owned array = owned(d, values->size() / d, &out);
              std::copy(values->begin(), values->end(), out);
              rows[name] = array;
            }
            return rows;
          },
          "The phase table, by the constructor's argument names (a new array each).")
      .def("position_extrema", &RuckigPhases::position_extrema, nb::arg("start"),
           nb::arg("end"),
           "Per joint, the exact (min, max) position over [max(0, start), min(end, "
           "duration)] [rad].");

  nb::class_<TrajectoryTail, Trajectory>(m, "TrajectoryTail",
                                         "The end of a Ruckig trajectory, from a time on.")
      .def(nb::init<std::shared_ptr<const RuckigPhases>, double>(), nb::arg("trajectory"),
           nb::arg("start"), "The trajectory from ``start`` [s] on.");

  nb::class_<TrajectoryHead, Trajectory>(m, "TrajectoryHead",
                                         "The start of a trajectory, until a time.")
      .def(nb::init<std::shared_ptr<const Trajectory>, double>(), nb::arg("trajectory"),
           nb::arg("end"), "The trajectory until ``end`` [s] (inside it), held there after.");

  nb::class_<PathTiming, Trajectory>(m, "PathTiming",
                                     "A cubic spline path run along a time scaling.")
      .def(
          "__init__",
          [](PathTiming* self, const Array& breakpoints, const Array& coefficients,
             const Array& grid, const Array& speeds, const Array& accelerations,
             const Array& starts, double hold) {
            if (breakpoints.ndim() != 1 || coefficients.ndim() != 3 || grid.ndim() != 1) {
              throw std::invalid_argument(
                  "breakpoints (K + 1,), coefficients (4, K, dofs) and grid (G + 1,) arrays "
                  "are needed");
            }
            const long pieces = static_cast<long>(breakpoints.shape(0)) - 1;
            const long points = static_cast<long>(grid.shape(0));
            const long d = static_cast<long>(coefficients.shape(2));
            PathTimingNumbers numbers;
            numbers.breakpoints = values(breakpoints, "breakpoints", {pieces + 1});
            numbers.coefficients = values(coefficients, "coefficients", {4, pieces, d});
            numbers.grid = values(grid, "grid", {points});
            numbers.speeds = values(speeds, "speeds", {points});
            numbers.accelerations = values(accelerations, "accelerations", {points - 1});
            numbers.starts = values(starts, "starts", {points});
            numbers.hold = hold;
            new (self) PathTiming(std::move(numbers), static_cast<int>(d));
          },
          nb::arg("breakpoints"), nb::arg("coefficients"), nb::arg("grid"), nb::arg("speeds"),
          nb::arg("accelerations"), nb::arg("starts"), nb::arg("hold"),
          "The path's breakpoints (K + 1,) and coefficients (4, K, dofs), highest power "
          "first (scipy's PPoly); the grid (G + 1,), its path speeds and start times (the "
          "hold included, the duration last), the intervals' path accelerations (G,); the "
          "hold [s].")
      .def(
          "bounds",
          [](const PathTiming& self, int subdivision, double rounding) {
            const auto [speed, acceleration] = self.bounds(subdivision, rounding);
            return std::make_tuple(owned_vector(speed), owned_vector(acceleration));
          },
          nb::arg("subdivision"), nb::arg("rounding"),
          "(dofs,) bounds on |qd| and on |qdd| over the whole motion: every grid or knot "
          "interval cut into ``subdivision`` pieces, both raised by ``rounding`` "
          "(relative).");

  nb::class_<AccelerationSpline, Trajectory>(
      m, "AccelerationSpline", "A motion whose accelerations are piecewise linear in time.")
      .def(
          "__init__",
          [](AccelerationSpline* self, const Array& knots, const Array& v, const Array& p,
             double h, double hold, double length) {
            if (knots.ndim() != 2) throw std::invalid_argument("knots must be a (P + 1, dofs) array");
            const long rows = static_cast<long>(knots.shape(0));
            const long d = static_cast<long>(knots.shape(1));
            AccelerationSplineNumbers numbers;
            numbers.knots = values(knots, "knots", {rows, d});
            numbers.v = values(v, "v", {rows, d});
            numbers.p = values(p, "p", {rows, d});
            numbers.h = h, numbers.hold = hold, numbers.length = length;
            new (self) AccelerationSpline(std::move(numbers), static_cast<int>(d));
          },
          nb::arg("knots"), nb::arg("v"), nb::arg("p"), nb::arg("h"), nb::arg("hold"),
          nb::arg("length"),
          "The knots' accelerations, velocities and positions, (P + 1, dofs) each, h [s] "
          "apart; the rest before the motion and the motion's length [s].");

  nb::class_<Chain, Trajectory>(m, "Chain", "Trajectories run one after the other.")
      .def(nb::init<std::vector<std::shared_ptr<const Trajectory>>>(), nb::arg("pieces"),
           "The pieces, in turn.");

  nb::class_<Timeline>(m, "Timeline",
                       "A planned hit in time: approach, brake, return, then at rest.")
      .def(
          "__init__",
          [](Timeline* self, std::shared_ptr<const Trajectory> approach,
             std::shared_ptr<const Trajectory> brake, std::shared_ptr<const Trajectory> back,
             const Array& q_end) {
            if (q_end.ndim() != 1) throw std::invalid_argument("q_end must be a (dofs,) array");
            new (self) Timeline(std::move(approach), std::move(brake), std::move(back),
                                values(q_end, "q_end", {-1}));
          },
          nb::arg("approach"), nb::arg("brake"), nb::arg("back"), nb::arg("q_end"),
          "The three trajectories and the return's end pose (dofs,).")
      .def(
          "state",
          [](const Timeline& self, const Array& times) {
            const std::size_t n = times_of(times);
            const auto d = static_cast<std::size_t>(self.dofs());
            double *q, *qd;
            auto out = std::make_tuple(owned(n, d, &q), owned(n, d, &qd));
            self.state(times.data(), n, q, qd);
            return out;
          },
          nb::arg("times"),
          "(q, qd), each (n, dofs), at the (n,) times [s] from the start; the contact "
          "instant belongs to the approach.");

  m.def(
      "interval_bounds",
      [](const Array& t0, const Array& t1, const Array& starts, const Array& ends,
         const Array& bounds) {
        const std::size_t n = times_of(t0);
        if (times_of(t1) != n) throw std::invalid_argument("t0 and t1 must have one length");
        if (bounds.ndim() != 2) throw std::invalid_argument("bounds must be a (pieces, dofs) array");
        const std::size_t pieces = bounds.shape(0), dofs = bounds.shape(1);
        if (dofs == 0 || dofs > kMaxDofs) {
          throw std::invalid_argument("bounds must have 1 to " + std::to_string(kMaxDofs) +
                                      " columns (one per joint)");
        }
        const auto rows = static_cast<long>(pieces);
        values(starts, "starts", {rows});
        values(ends, "ends", {rows});
        double* out;
        auto array = owned(n, dofs, &out);
        interval_bounds(t0.data(), t1.data(), n, starts.data(), ends.data(), bounds.data(), pieces,
                        dofs, out);
        return array;
      },
      nb::arg("t0"), nb::arg("t1"), nb::arg("starts"), nb::arg("ends"), nb::arg("bounds"),
      "(n, dofs): per interval [t0, t1] (n,) the largest, and at least 0, of the bounds "
      "(pieces, dofs) of the pieces [starts, ends] (pieces,) it overlaps.");
}

}  // namespace flyswatter
