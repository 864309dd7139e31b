"""Precise mode's planner, one file per part.

* :mod:`~flyswatter.planning.precise.launches` -- the throws tried: where the
  launch velocity is chosen;
* :mod:`~flyswatter.planning.precise.hit_states` -- hit states over IK branches
  and pans, with the five hit tasks' velocity;
* :mod:`~flyswatter.planning.precise.candidates` -- a search grid's candidates
  and their time bounds, batch by batch;
* :mod:`~flyswatter.planning.precise.motions` -- approach, follow-through and
  return as Ruckig trajectories;
* :mod:`~flyswatter.planning.precise.motion_check` -- the proven checks of a
  whole motion: clearances, speeds and torques bounded over every interval;
* :mod:`~flyswatter.planning.precise.verdicts` -- what a check says: the clearances it
  proves, why a motion fails, the verdict;
* :mod:`~flyswatter.planning.precise.final_approach` -- the waiting ball's margin
  until the final approach, and the joint limits over a whole motion;
* :mod:`~flyswatter.planning.precise.retiming` -- the torque-limited timing of
  a hit's approach (TOPP-RA), kept if it passes the same checks;
* :mod:`~flyswatter.planning.precise.time_scaling` -- TOPP-RA's time-optimal path
  speeds within the joint speeds and torques, in the compiled core;
* :mod:`~flyswatter.planning.precise.run_up_model` -- the arm's dynamics and a run-up's
  clearances as CasADi expressions, for exact derivatives;
* :mod:`~flyswatter.planning.precise.run_up_optimiser` -- one optimised run-up to a
  hit state, by direct transcription (IPOPT through CasADi);
* :mod:`~flyswatter.planning.precise.run_ups` -- the run-up search where the direct
  approach would dip too low, its whole motions, and the plan or refusal it makes;
* :mod:`~flyswatter.planning.precise.planner` -- the best-first search for the
  soonest candidate whose motion passes the checks;
* :mod:`~flyswatter.planning.precise.incoming` -- a moving fly seen from one point of
  its path: the aimed scenario and the impact law for its incoming ball;
* :mod:`~flyswatter.planning.precise.intercept` -- the perfect-information interception
  of a moving fly: the contact time on its true path, the wait, the proof;
* :mod:`~flyswatter.planning.precise.replanning` -- the interception from the sensor's
  observations: the predicted path, the planning budget, replanning while the arm waits;
* :mod:`~flyswatter.planning.precise.refusals` -- why a scenario is refused.
"""

from flyswatter.planning.precise.planner import PreciseDiagnostics, PrecisePlanner

__all__ = ["PreciseDiagnostics", "PrecisePlanner"]
