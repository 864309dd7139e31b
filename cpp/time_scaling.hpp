// Time-optimal path parameterisation under joint speed and torque limits: TOPP-RA
// (reachability analysis: controllable sets backwards from the end, then the greedy
// forward pass) with Seidel's two-variable LP at each stage, as the `toppra` package runs
// it for a JointVelocityConstraint and a JointTorqueConstraint in its interpolation
// discretisation. Its tolerances, clipping, bounds and the LP's warm starts and
// tie-breaks are toppra's, operation by operation, so that the speeds are the same.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <pinocchio/multibody/data.hpp>

#include "dynamics.hpp"

namespace flyswatter {

class TimeScaling {
 public:
  // dynamics: the torques that the limits bound (its damping is part of them);
  // velocity, torque: (nv, 2) lower and upper limits per joint.
  TimeScaling(InverseDynamics dynamics, Eigen::MatrixX2d velocity, Eigen::MatrixX2d torque);

  int nv() const { return dynamics_.nv(); }

  // The path speeds s' at the n grid points `grid` (increasing) of the path whose
  // configurations and first and second derivatives there are the row-major (n, nv)
  // p, dp, ddp, from rest to the squared end speed x_end: false (and speeds untouched)
  // where toppra finds none.
  bool speeds(const double* p, const double* dp, const double* ddp, const double* grid,
              std::size_t n, double x_end, double* speeds);

 private:
  struct Solution {
    bool feasible = false;
    double u = 0.0, x = 0.0;
  };

  // The stage LPs' rows (a u + b x + c <= 0) and the bounds on u and x at every grid
  // point: the velocity constraint's bounds on x and the torque constraint's rows.
  void fill_stages(const double* p, const double* dp, const double* ddp, const double* grid,
                   std::size_t n);
  // toppra's seidelWrapper.solve_stagewise_optim: min g . (u, x) at stage i, with
  // x_min <= x <= x_max and x_next_min <= x + 2 delta_i u <= x_next_max (NaN: no bound).
  Solution stage(std::size_t i, double g0, double g1, double x_min, double x_max,
                 double x_next_min, double x_next_max);

  InverseDynamics dynamics_;
  pinocchio::Data data_;  // the joint placements of the grid point at hand
  Eigen::MatrixX2d velocity_, torque_;
  std::size_t stages_ = 0;   // N: the grid has N + 1 points
  std::size_t rows_ = 0;     // the rows of each stage's LP: 2 for the next stage, then torques
  std::vector<double> deltas_;
  std::vector<double> a_, b_, c_;           // (N + 1, rows_) row-major
  std::vector<double> low_, high_;          // (N + 1, 2): bounds on (u, x)
  std::vector<double> bx_c_;                // b x + c of a stage's rows at a fixed x
  std::vector<unsigned> index_map_;         // the LP's order of the rows
  std::vector<double> a_1d_, b_1d_;         // the LP's projected one-variable rows
  long active_up_[2] = {0, 0}, active_down_[2] = {0, 0};  // the LPs' warm starts
};

}  // namespace flyswatter
