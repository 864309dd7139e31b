// A stretch of a kinematic episode's control periods run natively (flyswatter.simulation.stretch):
// each period's command (TrackingStep), the safety filter's certificate, the plate-ball gap's
// certificate or, where it lapses, the contact search, the closed-form ball and the period's
// record row, until a period that needs Python's code: a command the filter changes (where its
// certificate lapses, its exact checks are taken: on the compiled FilterCheck, or called
// back), a touch, a landing in the period, the end of the plan or of the episode's time.
//
// A stretch only runs periods whose every step Python would take the same way: the command
// is TrackingStep's (bit for bit Python's), the certificates' bounds are computed with
// NumPy's operations in NumPy's order (the filter's product by the BLAS routine NumPy calls),
// and the ball's state by the closed forms of flyswatter.physics.ball, in its scalar order.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <functional>

#include "tracking.hpp"

namespace flyswatter {

// BLAS's ddot (SciPy's cython_blas exports it): NumPy's matmul of a single row.
using Ddot = double(int*, double*, int*, double*, int*);

using RowMatrixX6 = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;
using Vector6 = Eigen::Matrix<double, 6, 1>;

// A plan's reference on the control grid t_k = k dt (flyswatter.controllers.base.ReferenceTable).
struct ReferenceRows {
  Eigen::VectorXi phase;                                            // (n,) 0..3
  RowMatrixX6 qd;                                                   // (n, 6) [rad/s]
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> position;  // (n, 3) [m]
  Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor> rotation;  // (n, 9) row-major
  RowMatrixX6 twist;                                                // (n, 6) linear; angular
};

// The safety filter's constant rates (flyswatter.safety.safety_filter.SafetyFilter): every
// slack's displacement rates stacked, the least each slack keeps whatever the motion, and
// the base pairs' pan-free bounds.
struct FilterRates {
  RowMatrixX6 stacked;          // (S, 6): ground objects, base, pairs
  Eigen::VectorXd floor;        // (S,) [m]: a slack left is never below it (-inf: no floor)
  Eigen::VectorXi revolved_row;  // (S,): each slack's row in `revolved` (-1: none)
  RowMatrixX6 revolved;         // (R, 6): the base pairs' rates, the pan's column zero
  double revolved_margin = 0.0;  // [m] a pan-free bound must leave
};

// The plate-ball gap certificate (flyswatter.physics.contact.GapCertificate) for the ball's
// present flight (or wait), if any: a contact search that finds no touch measures a new one.
struct GapCertificate {
  bool certified = false;
  double gap = 0.0;    // [m], measured at `time`
  double time = 0.0;   // [s]
  double speed = 0.0;  // [m/s]: the ball's then; NaN while it waits (it does not move)
  double path = 0.0;   // [rad]: the joints' path since, to the end of the last period covered
};

// The state a stretch starts from and leaves: what Python's objects hold between periods.
struct StretchState {
  Vector6 q;              // the measured joints [rad]
  long period = 0;        // k: the period [k dt, (k + 1) dt] next to run
  // the safety filter's last exact check (its certificate), if any
  bool filter_certified = false;
  Vector6 certified_q;
  Eigen::VectorXd slack;     // (S,)
  Eigen::VectorXd revolved;  // (R,)
  long covered = 0;          // commands the certificate covered since its check
  GapCertificate gap;
  double peak = 0.0;       // the largest |qd_i| / limit_i of the stretch's commands
};

// The ball (flyswatter.physics.ball.Ball) between impacts.
struct BallFlight {
  enum State { kWaiting = 0, kFlying = 1, kResting = 2 };
  int state = kWaiting;
  bool launched = false;  // launch_time is not None
  double launch_time = 0.0, landing_time = 0.0, gravity = 0.0;
  Eigen::Vector3d fly, launch_position, launch_velocity, landing_position;

  Eigen::Vector3d position(double t) const;
  Eigen::Vector3d velocity(double t) const;
};

// The safety filter's own check of a command its certificate does not cover (SafetyFilter's,
// compiled or called back): given q, qd, the period and the state, whose `covered` it counts,
// it says whether the command passed unchanged, and then leaves its new certificate in the
// state.
using ExactCheck = std::function<bool(const double* q, const double* qd, long period,
                                      StretchState& state)>;

// Why a stretch stopped before the period `StretchState::period`.
enum class StretchStop {
  kCapacity = 0,      // its rows are full
  kTimeLimit = 1,     // t > max_time: the episode is over
  kPlanEnd = 2,       // t >= the plan's end, or off the reference table
  kDone = 3,          // the reference's phase is done
  kCommand = 4,       // the command is not finite (or the SVD failed): Python's code says how
  kFilter = 5,        // the filter changed or stopped the command (or has no exact check here)
  kContact = 6,       // the contact search finds a touch in it (or cannot tell: a NaN)
  kLanding = 7,       // the ball lands in it
};

// The plate contact's numbers (flyswatter.physics.contact.PlateContact).
struct PlateNumbers {
  Eigen::Vector3d half_extents;  // [m] of the plate's box, centred on the tip
  double ball_radius = 0.0;      // [m]
  double reach = 0.0;            // [m]: no plate point is farther from a joint axis
  double gap_margin = 0.0;       // [m]: a certified gap stays this far above zero
};

// The recorded instants of a stretch: one period start per row (flyswatter.simulation.record).
struct StretchRows {
  double* t;
  double* q;
  double* qd;
  double* ball_position;
  double* ball_velocity;
  long* phase;
};

class KinematicStretch {
 public:
  // The reference of one plan, the filter's rates (filter off: no check), the speed limits
  // whose ratio the episode reports, the control period, the episode's and the plan's ends
  // [s] and the plate contact's numbers.
  KinematicStretch(TrackingStep& tracking, ReferenceRows reference, FilterRates rates,
                   bool filter, const Vector6& speed_limit, double dt, double max_time,
                   double plan_end, PlateNumbers plate, Dgemv* dgemv, Ddot* ddot);

  // Runs periods from `state` while each needs no Python code, at most `capacity`, writing
  // one row each; `state` is left at the first period not run. Where the filter's
  // certificate lapses, `exact` (if any) runs the filter's own check of the command; the
  // stretch goes on if it passed the command unchanged. Returns the periods run.
  std::size_t run(StretchState& state, const BallFlight& ball, std::size_t capacity,
                  const StretchRows& rows, StretchStop& stop, const ExactCheck& exact);

  // The filter certificate's verdict at q_next (SafetyFilter._certified's, None or not),
  // with its slacks left after the motion (S,) in `left`. NaN: not covered here.
  bool certified(const StretchState& state, const double* q_next, double* left) const;

  // PlateContact.distance: the signed plate-ball gap [m] with the arm at q (6,).
  double plate_gap(const double* q, const Eigen::Vector3d& centre);

  // Whether the period [t, t + dt] from q with command qd holds no touch: the gap
  // certificate covers it, or PlateContact's search from the gap at t finds none (a new
  // certificate, measured at t, then replaces the old one).
  bool clear(StretchState& state, const BallFlight& ball, const double* q, const double* qd,
             double t);

  // Whether period `state.period` is one the stretch may run by the clock, the plan and the
  // table, with the table's phase of it in `phase`; else why not in `stop`.
  bool due(const StretchState& state, int& phase, StretchStop& stop) const;

  // That period's command qd (the controller's on its table row) and q_next = q + qd dt,
  // if it is finite and the filter passes it unchanged (`covered`: by its certificate; else
  // by `exact`, `left` (S,) the certificate's scratch); else why not in `stop`.
  bool command(StretchState& state, int phase, const ExactCheck& exact, double* left,
               double* qd, double* q_next, bool& covered, StretchStop& stop);

  // max_i |qd_i| / limit_i: the command's speed ratio the episode reports
  double speed_ratio(const double* qd) const;

  // A ValueError if the state's certificate does not have the filter's slacks.
  void check_certificate(const StretchState& state) const;

  double dt() const { return dt_; }
  long rows() const { return static_cast<long>(reference_.phase.size()); }

  // out (rows,) = A x of the row-major A (rows, 6), as NumPy's matmul computes it
  void product(const double* a, int rows, const double* x, double* out) const;
  // np.linalg.norm of a 3-vector: the square root of BLAS's dot product, as NumPy's
  double norm(const Eigen::Vector3d& v) const;

  std::size_t slacks() const { return static_cast<std::size_t>(rates_.stacked.rows()); }
  std::size_t revolved_pairs() const { return static_cast<std::size_t>(rates_.revolved.rows()); }

 private:
  TrackingStep& tracking_;
  ReferenceRows reference_;
  FilterRates rates_;
  bool filter_;
  Vector6 speed_limit_;
  double dt_, max_time_, plan_end_;
  PlateNumbers plate_;
  Dgemv* dgemv_;
  Ddot* ddot_;
};

}  // namespace flyswatter
