"""The model of the world: the UR10 and its swatter, the scenario, ballistics, control.

* :mod:`~flyswatter.model.ballistics` -- the launch velocity that lands the ball in the basket;
* :mod:`~flyswatter.model.control` -- task-priority differential IK (the report's controller);
* :mod:`~flyswatter.model.dynamics` -- the motors' inverse dynamics of batches, compiled;
* :mod:`~flyswatter.model.geometry` -- the swatter's geometry, distances between simple shapes;
* :mod:`~flyswatter.model.robot` -- example-robot-data's UR10 with the swatter of SPEC.md;
* :mod:`~flyswatter.model.scenario` -- the fly, the basket, gravity and the impact model;
* :mod:`~flyswatter.model.ur_dh` -- the UR10's DH table and its URDF link frames;
* :mod:`~flyswatter.model.ur_inverse` -- the eight closed-form inverse kinematics branches;
* :mod:`~flyswatter.model.ur_kinematics` -- closed-form UR10 kinematics over batches, compiled.
"""
