// The Python bindings of the kinematic episode's stretches (stretch.hpp).
#include "stretch_bindings.hpp"

#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>

#include <cstddef>
#include <functional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "array_rows.hpp"
#include "capsules.hpp"
#include "filter_check.hpp"
#include "stretch.hpp"

namespace nb = nanobind;

namespace flyswatter {
namespace {

using Vector = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Matrix = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Indices = nb::ndarray<const long, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Array = nb::ndarray<nb::numpy, double>;

void check_length(const Vector& array, std::size_t length, const char* name) {
  if (array.shape(0) != length) {
    throw std::invalid_argument(std::string(name) + " must have " + std::to_string(length) +
                                " values");
  }
}

Eigen::VectorXd vector_of(const Vector& array) {
  return Eigen::Map<const Eigen::VectorXd>(array.data(), static_cast<Eigen::Index>(array.size()));
}

Eigen::VectorXi ints_of(const Indices& array, const char* name) {
  Eigen::VectorXi out(static_cast<Eigen::Index>(array.shape(0)));
  for (std::size_t i = 0; i < array.shape(0); ++i) {
    const long value = array.data()[i];
    if (value < -1 || value > 1 << 30) {
      throw std::invalid_argument(std::string(name) + " holds an index out of range");
    }
    out[static_cast<Eigen::Index>(i)] = static_cast<int>(value);
  }
  return out;
}

// The first `rows` rows of a (capacity, columns) scratch buffer, as a new NumPy array.
template <typename T>
nb::ndarray<nb::numpy, T> rows_copy(const std::vector<T>& buffer, std::size_t rows,
                                    std::size_t columns) {
  auto* data = new T[rows * columns];
  std::copy(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(rows * columns), data);
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<T*>(p); });
  if (columns == 1) return nb::ndarray<nb::numpy, T>(data, {rows}, owner);
  return nb::ndarray<nb::numpy, T>(data, {rows, columns}, owner);
}

// A new NumPy array of n values.
nb::ndarray<nb::numpy, double> copy_of(const double* values, std::size_t n) {
  auto* data = new double[n];
  std::copy(values, values + n, data);
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return nb::ndarray<nb::numpy, double>(data, {n}, owner);
}

// A stretch and the rows of its periods, kept between calls.
class Stretch {
 public:
  explicit Stretch(KinematicStretch stretch) : stretch_(std::move(stretch)) {}

  // The arguments' state runs; returns what Python's objects take back, and the rows.
  nb::tuple run(const Vector& q, long period, const Vector& certified_q, const Vector& slack,
                const Vector& revolved, long covered, const Vector& gap, const Vector& ball,
                std::size_t capacity, const nb::object& exact, FilterCheck* check_exactly,
                long ahead) {
    check_length(gap, 5, "gap");
    check_length(ball, 17, "ball");
    StretchState state = state_of(q, period, certified_q, slack, revolved, covered);
    const double* g = gap.data();
    state.gap.certified = g[0] != 0.0;
    state.gap.gap = g[1];
    state.gap.time = g[2];
    state.gap.speed = g[3];
    state.gap.path = g[4];
    const double* b = ball.data();
    BallFlight flight;
    flight.state = static_cast<int>(b[0]);
    if (flight.state < BallFlight::kWaiting || flight.state > BallFlight::kResting ||
        static_cast<double>(flight.state) != b[0]) {
      throw std::invalid_argument("the ball's state must be 0, 1 or 2");
    }
    flight.launched = b[1] != 0.0;
    flight.launch_time = b[2];
    flight.landing_time = b[3];
    flight.gravity = b[4];
    flight.fly = Eigen::Map<const Eigen::Vector3d>(b + 5);
    flight.launch_position = Eigen::Map<const Eigen::Vector3d>(b + 8);
    flight.launch_velocity = Eigen::Map<const Eigen::Vector3d>(b + 11);
    flight.landing_position = Eigen::Map<const Eigen::Vector3d>(b + 14);
    t_.resize(capacity);
    q_.resize(6 * capacity);
    qd_.resize(6 * capacity);
    ball_position_.resize(3 * capacity);
    ball_velocity_.resize(3 * capacity);
    phase_.resize(capacity);
    const StretchRows rows{t_.data(), q_.data(), qd_.data(), ball_position_.data(),
                           ball_velocity_.data(), phase_.data()};
    ExactCheck check;
    long checks = 0;  // the exact checks of the commands the compiled filter passed
    // the last period whose command the compiled filter checked, its state and count before
    struct Lapse {
      long period = -1;
      StretchState before;
      long checks = 0;
    } lapse;
    if (check_exactly != nullptr) {
      if (!exact.is_none()) throw std::invalid_argument("give exact or check, not both");
      if (ahead < 0) throw std::invalid_argument("ahead must not be negative");
      if (check_exactly->ground_objects() + 2 + check_exactly->pairs() != stretch_.slacks() ||
          check_exactly->revolved_pairs() != stretch_.revolved_pairs()) {
        throw std::invalid_argument("the check's slacks do not match the filter's rates");
      }
      check = [this, check_exactly, ahead, &checks, &lapse](const double* q, const double* qd,
                                                            long k, StretchState& s) {
        lapse = {k, s, checks};
        return pass_exactly(*check_exactly, ahead, q, qd, s, checks);
      };
    } else {
      check = check_of(exact);
    }
    StretchStop stop = StretchStop::kCapacity;
    const std::size_t done = stretch_.run(state, flight, capacity, rows, stop, check);
    if ((stop == StretchStop::kContact || stop == StretchStop::kLanding) &&
        lapse.period == state.period) {
      // the stopped period runs again in the episode's loop, its filter call included: the
      // filter as it was before this period's exact checks, which Python's filter repeats
      state.filter_certified = lapse.before.filter_certified;
      state.certified_q = lapse.before.certified_q;
      state.slack = lapse.before.slack;
      state.revolved = lapse.before.revolved;
      state.covered = lapse.before.covered;
      checks = lapse.checks;
    }
    const GapCertificate& c = state.gap;
    const double gap_end[5] = {c.certified ? 1.0 : 0.0, c.gap, c.time, c.speed, c.path};
    nb::object certificate = nb::none();
    if (state.filter_certified) {
      certificate = nb::make_tuple(copy_of(state.certified_q.data(), 6),
                                   copy_of(state.slack.data(), stretch_.slacks()),
                                   copy_of(state.revolved.data(), stretch_.revolved_pairs()));
    }
    return nb::make_tuple(
        done, static_cast<int>(stop), copy_of(state.q.data(), 6), state.covered,
        copy_of(gap_end, 5), state.peak, rows_copy(t_, done, 1), rows_copy(q_, done, 6),
        rows_copy(qd_, done, 6), rows_copy(ball_position_, done, 3),
        rows_copy(ball_velocity_, done, 3), rows_copy(phase_, done, 1), certificate, checks);
  }

  // SafetyFilter.__call__ where its certificate lapsed, on the compiled exact check: the
  // check taken `lookahead` periods ahead along the command (its certificate kept if it
  // covers the period), else at the period's end. True if one passed (the state then holds
  // its certificate and the filter's count of covered commands); false, the state as it
  // was, where Python's filter must decide (it changes or stops the command, or cannot
  // tell: a NaN).
  bool pass_exactly(FilterCheck& check, long ahead, const double* q, const double* qd,
                    StretchState& s, long& checks) {
    const double dt = stretch_.dt();
    double q_next[6];
    for (int i = 0; i < 6; ++i) q_next[i] = q[i] + qd[i] * dt;
    const long lookahead = std::min(s.covered / 2, ahead);
    if (lookahead > 0) {
      const double span = dt * static_cast<double>(lookahead);
      double q_ahead[6];
      for (int i = 0; i < 6; ++i) q_ahead[i] = q_next[i] + qd[i] * span;
      StretchState tentative;
      if (measured(check, q_ahead, tentative)) {
        std::vector<double> left(stretch_.slacks() > 0 ? stretch_.slacks() : 1);
        if (stretch_.certified(tentative, q_next, left.data())) {
          take(tentative, s);
          s.covered += 1;
          checks += 1;
          return true;
        }
      }
    }
    StretchState at_end;
    if (!measured(check, q_next, at_end)) return false;
    take(at_end, s);
    s.covered = 0;
    checks += lookahead > 0 ? 2 : 1;
    return true;
  }

  // SafetyFilter._after at q: whether the filter would keep it as its certificate (every
  // clearance and pair distance at least zero, none NaN), which it then is in `out`.
  bool measured(FilterCheck& check, const double* q, StretchState& out) {
    const std::size_t G = check.ground_objects(), P = check.pairs();
    out.slack.resize(static_cast<Eigen::Index>(G + 2 + P));
    out.revolved.resize(static_cast<Eigen::Index>(check.revolved_pairs()));
    placements_.resize(16 * check.bodies());
    double* slack = out.slack.data();
    check.measure(q, slack, slack + G, slack + G + 2, out.revolved.data(), placements_.data());
    for (std::size_t i = 0; i < G + 2 + P; ++i) {
      if (!(slack[i] >= 0.0)) return false;  // below, or a NaN: the summary's own verdict
    }
    out.filter_certified = true;
    out.certified_q = Eigen::Map<const Vector6>(q);
    return true;
  }

  // The certificate of `from` into `to`.
  static void take(const StretchState& from, StretchState& to) {
    to.filter_certified = true;
    to.certified_q = from.certified_q;
    to.slack = from.slack;
    to.revolved = from.revolved;
  }

  // The state of Python's arguments: the measured q (6,), the period, the filter's
  // certificate ((0,): none) and the commands it covered since.
  StretchState state_of(const Vector& q, long period, const Vector& certified_q,
                        const Vector& slack, const Vector& revolved, long covered) const {
    check_length(q, 6, "q");
    if (period < 0) throw std::invalid_argument("the period must not be negative");
    StretchState state;
    state.q = Eigen::Map<const Vector6>(q.data());
    state.period = period;
    if (certified_q.shape(0) != 0) load_certificate(certified_q, slack, revolved, state);
    state.covered = covered;
    return state;
  }

  // The filter's exact check: Python's callable (None: none), which gives back its new
  // certificate or None. The callable must outlive the check.
  ExactCheck check_of(const nb::object& exact) const {
    if (exact.is_none()) return {};
    return [this, &exact](const double* q, const double* qd, long k, StretchState& s) {
      const nb::object out = exact(copy_of(q, 6), copy_of(qd, 6), s.covered, k);
      s.covered = 0;  // counted by the filter now
      if (out.is_none()) return false;
      const auto certificate = nb::cast<std::tuple<Vector, Vector, Vector>>(out);
      load_certificate(std::get<0>(certificate), std::get<1>(certificate),
                       std::get<2>(certificate), s);
      return true;
    };
  }

  KinematicStretch& core() { return stretch_; }

  // The filter's certificate (q_c (6,), slack (S,), revolved (R,)) into the state.
  void load_certificate(const Vector& certified_q, const Vector& slack, const Vector& revolved,
                        StretchState& state) const {
    check_length(certified_q, 6, "certified_q");
    check_length(slack, stretch_.slacks(), "slack");
    check_length(revolved, stretch_.revolved_pairs(), "revolved");
    state.filter_certified = true;
    state.certified_q = Eigen::Map<const Vector6>(certified_q.data());
    state.slack = vector_of(slack);
    state.revolved = vector_of(revolved);
  }

  // PlateContact.distance with the arm at q and the ball's centre there (for the tests).
  double gap(const Vector& q, const Vector& centre) {
    check_length(q, 6, "q");
    check_length(centre, 3, "centre");
    return stretch_.plate_gap(q.data(), Eigen::Map<const Eigen::Vector3d>(centre.data()));
  }

  // The filter certificate's verdict and slacks at q_next (for the tests).
  std::tuple<bool, Array> certified(const Vector& certified_q, const Vector& slack,
                                    const Vector& revolved, const Vector& q_next) {
    check_length(certified_q, 6, "certified_q");
    check_length(slack, stretch_.slacks(), "slack");
    check_length(revolved, stretch_.revolved_pairs(), "revolved");
    check_length(q_next, 6, "q_next");
    StretchState state;
    state.filter_certified = true;
    state.certified_q = Eigen::Map<const Vector6>(certified_q.data());
    state.slack = vector_of(slack);
    state.revolved = vector_of(revolved);
    const std::size_t n = stretch_.slacks();
    auto* left = new double[n > 0 ? n : 1];
    nb::capsule owner(left, [](void* p) noexcept { delete[] static_cast<double*>(p); });
    const bool covered = stretch_.certified(state, q_next.data(), left);
    return {covered, Array(left, {n}, owner)};
  }

 private:
  KinematicStretch stretch_;
  std::vector<double> t_, q_, qd_, ball_position_, ball_velocity_;
  std::vector<long> phase_;
  std::vector<double> placements_;  // the bodies' placements of a compiled exact check
};

}  // namespace

KinematicStretch& kinematic_stretch(nb::handle stretch) {
  return nb::cast<Stretch&>(stretch).core();
}

StretchState stretch_state(nb::handle stretch, const Vector& q, long period,
                           const Vector& certified_q, const Vector& slack,
                           const Vector& revolved, long covered) {
  return nb::cast<Stretch&>(stretch).state_of(q, period, certified_q, slack, revolved, covered);
}

ExactCheck exact_check(nb::handle stretch, const nb::object& exact) {
  return nb::cast<Stretch&>(stretch).check_of(exact);
}

void bind_stretch(nb::module_& m) {
  nb::class_<Stretch>(m, "KinematicStretch",
                      "A kinematic episode's control periods run natively while no period "
                      "needs Python's code.")
      .def(
          "__init__",
          [](Stretch* self, TrackingStep& tracking, const Indices& phase, const Matrix& qd,
             const Matrix& position, const Matrix& rotation, const Matrix& twist,
             const Matrix& stacked_rates, const Vector& slack_floors,
             const Indices& revolved_rows, const Matrix& revolved_rates, double revolved_margin,
             bool filter, const Vector& speed_limit, double dt, double max_time, double plan_end,
             const Vector& half_extents, double ball_radius, double reach, double gap_margin,
             const nb::object& dgemv, const nb::object& ddot) {
            ReferenceRows reference;
            reference.phase = ints_of(phase, "phase");
            reference.qd = rows_of<RowMatrixX6>(qd, "qd", 6);
            reference.position = rows_of<decltype(reference.position)>(position, "position", 3);
            reference.rotation = rows_of<decltype(reference.rotation)>(rotation, "rotation", 9);
            reference.twist = rows_of<RowMatrixX6>(twist, "twist", 6);
            FilterRates rates;
            rates.stacked = rows_of<RowMatrixX6>(stacked_rates, "stacked_rates", 6);
            rates.floor = vector_of(slack_floors);
            rates.revolved_row = ints_of(revolved_rows, "revolved_rows");
            rates.revolved = rows_of<RowMatrixX6>(revolved_rates, "revolved_rates", 6);
            rates.revolved_margin = revolved_margin;
            check_length(speed_limit, 6, "speed_limit");
            check_length(half_extents, 3, "half_extents");
            PlateNumbers plate;
            plate.half_extents = Eigen::Map<const Eigen::Vector3d>(half_extents.data());
            plate.ball_radius = ball_radius;
            plate.reach = reach;
            plate.gap_margin = gap_margin;
            new (self) Stretch(KinematicStretch(
                tracking, std::move(reference), std::move(rates), filter,
                Eigen::Map<const Vector6>(speed_limit.data()), dt, max_time, plan_end,
                std::move(plate), routine<Dgemv>(dgemv, "dgemv"), routine<Ddot>(ddot, "ddot")));
          },
          nb::keep_alive<1, 2>(), nb::arg("tracking"), nb::arg("phase"), nb::arg("qd"),
          nb::arg("position"), nb::arg("rotation"), nb::arg("twist"), nb::arg("stacked_rates"),
          nb::arg("slack_floors"), nb::arg("revolved_rows"), nb::arg("revolved_rates"), nb::arg("revolved_margin"),
          nb::arg("filter"), nb::arg("speed_limit"), nb::arg("dt"), nb::arg("max_time"),
          nb::arg("plan_end"), nb::arg("half_extents"), nb::arg("ball_radius"), nb::arg("reach"),
          nb::arg("gap_margin"), nb::arg("dgemv"), nb::arg("ddot"),
          "The controller's compiled step; the plan's reference table (phase (n,) int64, qd "
          "(n, 6), position (n, 3), rotation (n, 9) row-major, twist (n, 6)); the safety "
          "filter's stacked rates (S, 6), each slack's floor (S,) [m] (-inf: none), its revolved row (S,) int64 (-1: none), "
          "the revolved rates (R, 6) and their margin [m], and whether it checks at all; the "
          "speed limits (6,); the control period, the episode's and the plan's ends [s]; the "
          "plate contact's half extents (3,), ball radius, reach and certificate margin [m]; "
          "SciPy's dgemv and ddot.")
      .def("run", &Stretch::run, nb::arg("q"), nb::arg("period"), nb::arg("certified_q"),
           nb::arg("slack"), nb::arg("revolved"), nb::arg("covered"), nb::arg("gap"),
           nb::arg("ball"), nb::arg("capacity"), nb::arg("exact") = nb::none(),
           nb::arg("check").none() = nb::none(), nb::arg("ahead") = 0,
           "Runs periods from period k at q while none needs Python's code, at most capacity. "
           "certified_q (6,) with its slack (S,) and revolved bounds (R,) is the filter's "
           "certificate ((0,): none); gap (5,) is the gap certificate's (certified 0/1, gap, "
           "time, ball speed (NaN: waiting), path); ball (17,) the ball's (state 0 waiting, "
           "1 flying, 2 resting; launched 0/1; launch time, landing time, gravity; fly, launch "
           "position, launch velocity, landing position). exact(q, qd, covered, k), if given, is "
           "the filter's own check where its certificate lapses: None if it changed or "
           "stopped the command, else its new certificate (q_c, slack, revolved); covered "
           "counts the commands the certificate covered since the last call. check, if "
           "given instead, is the filter's compiled FilterCheck: the stretch takes the "
           "filter's exact checks itself where its certificate lapses (one `ahead` periods "
           "at most along the command, as SafetyFilter.__call__), covered then being the "
           "filter's own count, and stops where none passes. Returns (periods run, why it "
           "stopped, q, covered, the gap certificate (5,) as given, peak speed ratio, the "
           "rows t, q, qd, ball position, ball velocity, phase, the filter's certificate "
           "(q_c, slack, revolved) or None, and the exact checks the compiled filter made).")
      .def("gap", &Stretch::gap, nb::arg("q"), nb::arg("centre"),
           "The signed plate-ball gap [m] with the arm at q (6,) and the ball's centre (3,).")
      .def("certified", &Stretch::certified, nb::arg("certified_q"), nb::arg("slack"),
           nb::arg("revolved"), nb::arg("q_next"),
           "(covered, left (S,)): the filter certificate's verdict at q_next and the slacks "
           "left after the motion there.");
}

}  // namespace flyswatter
