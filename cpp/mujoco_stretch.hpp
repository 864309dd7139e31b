// A stretch of a MuJoCo episode's plan periods run natively (flyswatter.physics.mujoco.stretch):
// each period's command and the safety filter's verdict as the kinematic stretch computes them
// (KinematicStretch::due and ::command: the controller's compiled step on the plan's table,
// the filter's certificate or its exact check called back), the plan's acceleration from the
// table, and the MuJoCo period (MujocoPeriods), until a period that needs Python's code: one
// the kinematic stretch would stop at, one whose instants Python holds back, or a step that
// MujocoPeriods hands back.
#pragma once

#include <cstddef>

#include "mujoco_periods.hpp"
#include "stretch.hpp"

namespace flyswatter {

// Why a MuJoCo stretch stopped: a StretchStop's value, or one of these.
constexpr int kStretchPending = 8;  // Python holds the period's instants back
constexpr int kStretchStep = 9;  // the last period is unfinished: a step of it needs Python
constexpr int kStretchRunaway = 10;  // after the last period a joint is out of the servo's hands

class MujocoStretch {
 public:
  // The kinematic stretch of the plan (its table, the filter's rates; its contact numbers
  // unused), the episode's quiet periods, and the table's accelerations (n, 6), or (0, 6)
  // where the mode feeds none forward.
  MujocoStretch(KinematicStretch& stretch, MujocoPeriods& periods, RowMatrixX6 acceleration);

  // Runs periods from `state` (the controller's side; its q the measured joints) and
  // `world` (the backend's), at most `capacity`, one row each, each period's encoder noise
  // a row of `noise` (capacity, 6) or none; `stop` says why it stopped. Returns the
  // periods started (the last unfinished if stop is kStretchStep).
  std::size_t run(StretchState& state, PeriodState& world, std::size_t capacity,
                  const double* noise, const ServoGains& gains, const StretchRows& rows,
                  int& stop, const ExactCheck& exact);

 private:
  KinematicStretch& stretch_;
  MujocoPeriods& periods_;
  RowMatrixX6 acceleration_;
};

}  // namespace flyswatter
