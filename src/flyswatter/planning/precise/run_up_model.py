"""The arm's dynamics and a run-up's clearances as CasADi expressions.

The run-up optimiser (:mod:`flyswatter.planning.precise.run_up_optimiser`) hands
IPOPT exact first and second derivatives, which CasADi's algorithmic
differentiation takes of expressions, so the functions it constrains are
written here as CasADi ``SX`` expressions from the constant Pinocchio model,
the swatter's bodies included: the recursive Newton-Euler torques (Pinocchio's
own convention: spatial motions and forces in each joint's frame) plus the
drives' rotor inertia and viscous friction, every joint's placement, the
heights of points fixed to the links, and the plate's distance to the waiting
ball. The tests hold them to ``pin.rnea`` and to the clearance monitor's
placements to 1e-12. (The ``pin`` wheel has no ``pinocchio.casadi``, and a
callback into Pinocchio's derivatives would give IPOPT no Hessian.)
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from flyswatter.config import UR10, WORLD
from flyswatter.model.robot import SwatterRobot
from flyswatter.safety.clearance import ClearanceMonitor

_AXES = {"RX": 0, "RY": 1, "RZ": 2}
WRISTS = 3  # the meshes nearest the swatter, whose bounding spheres keep off the ball


def _rotation(axis: int, angle: ca.SX) -> ca.SX:
    """The rotation by ``angle`` [rad] about the frame's x, y or z axis."""
    c, s = ca.cos(angle), ca.sin(angle)
    i, j = (axis + 1) % 3, (axis + 2) % 3  # cyclic: x -> (y, z), y -> (z, x), z -> (x, y)
    R = ca.SX.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


class RunUpModel:
    """CasADi functions of the swatter robot's model (constant once built).

    Attributes:
        torques: (q, qd, qdd) -> the motors' torques [N m] under Earth gravity.
        heights: (q, P) -> the world heights [m] of the points P (3, M), each given
            in the frame of the joint ``point_joints`` names; the last two, the
            handle's end centres, less the drop to the lowest point of their rims.
        ball_gap: (q, c) -> the plate's distance to a ball of centre c [m] (less
            its radius).
        arm_gaps: (q, c) -> the distances to that ball of the handle and of the
            bounding spheres of the ``WRISTS`` last meshes (the wrists) [m].
    """

    def __init__(self, robot: SwatterRobot, monitor: ClearanceMonitor) -> None:
        model = robot.model
        self.nq = model.nq
        self.axes = [_AXES[model.joints[i].shortname()[-2:]] for i in range(1, model.njoints)]
        self.parents = [int(model.parents[i]) for i in range(1, model.njoints)]
        self.placements = [model.jointPlacements[i] for i in range(1, model.njoints)]
        self.inertias = [model.inertias[i] for i in range(1, model.njoints)]
        self.armature = np.asarray(model.armature, float)
        self.damping = np.asarray(UR10.joint_damping, float)
        self.gravity = np.asarray(model.gravity.linear, float)
        q, qd, qdd = (ca.SX.sym(n, self.nq) for n in ("q", "qd", "qdd"))
        self.torques = ca.Function("torques", [q, qd, qdd], [self._rnea(q, qd, qdd)])
        self._ground_points(robot, monitor)
        points = ca.SX.sym("P", 3, len(self.point_joints))
        self.heights = ca.Function("heights", [q, points], [self._heights(q, points)])
        centre = ca.SX.sym("c", 3)
        self.ball_gap = ca.Function("ball_gap", [q, centre], [self._ball_gap(q, centre)])
        self.arm_gaps = ca.Function("arm_gaps", [q, centre], [self._arm_gaps(q, centre)])

    def joint_placements(self, q: ca.SX) -> list[tuple[ca.SX, ca.SX | ca.DM]]:
        """(R_world_joint, p_world_joint) of every joint at q."""
        placed: list[tuple[ca.SX, ca.SX | ca.DM]] = []
        for k, (parent, M) in enumerate(zip(self.parents, self.placements, strict=True)):
            R_local = ca.mtimes(ca.DM(M.rotation), _rotation(self.axes[k], q[k]))
            if parent == 0:
                placed.append((R_local, ca.DM(M.translation)))
            else:
                R, p = placed[parent - 1]
                placed.append((ca.mtimes(R, R_local), p + ca.mtimes(R, ca.DM(M.translation))))
        return placed

    def _rnea(self, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> ca.SX:
        """Pinocchio's RNEA, then the rotor inertia and the friction."""
        n = self.nq
        # per joint: (R, p) its placement in its parent's frame; v, w and a, dw its
        # spatial velocity and acceleration (linear, angular) in its own frame
        frames: list[tuple[ca.SX, ca.DM]] = []
        vel: list[tuple[ca.SX, ca.SX]] = []
        acc: list[tuple[ca.SX, ca.SX]] = []
        forces: list[list[ca.SX]] = []
        for k in range(n):
            M = self.placements[k]
            R = ca.mtimes(ca.DM(M.rotation), _rotation(self.axes[k], q[k]))
            p = ca.DM(M.translation)
            S = ca.DM.zeros(3)
            S[self.axes[k]] = 1.0
            parent = self.parents[k] - 1
            if parent < 0:
                v_p, w_p = ca.SX.zeros(3), ca.SX.zeros(3)
                a_p, dw_p = ca.SX(-self.gravity), ca.SX.zeros(3)
            else:
                (v_p, w_p), (a_p, dw_p) = vel[parent], acc[parent]
            # the parent's motion in this frame (SE3 actInv), then the joint's own
            w = ca.mtimes(R.T, w_p) + S * qd[k]
            v = ca.mtimes(R.T, v_p - ca.cross(p, w_p))
            dw = ca.mtimes(R.T, dw_p) + S * qdd[k] + ca.cross(w, S * qd[k])
            a = ca.mtimes(R.T, a_p - ca.cross(p, dw_p)) + ca.cross(v, S * qd[k])
            frames.append((R, p))
            vel.append((v, w))
            acc.append((a, dw))
            inertia = self.inertias[k]
            m, c, I_c = inertia.mass, ca.DM(inertia.lever), ca.DM(inertia.inertia)

            def spatial(lin, ang, m=m, c=c, I_c=I_c):
                f = m * (lin - ca.cross(c, ang))
                return f, ca.mtimes(I_c, ang) + ca.cross(c, f)

            f_a, n_a = spatial(a, dw)
            f_v, n_v = spatial(v, w)
            forces.append([f_a + ca.cross(w, f_v), n_a + ca.cross(w, n_v) + ca.cross(v, f_v)])
        tau = [ca.SX(0)] * n
        for k in reversed(range(n)):
            f, torque = forces[k]
            tau[k] = torque[self.axes[k]]
            parent = self.parents[k] - 1
            if parent >= 0:
                R, p = frames[k]
                f_up = ca.mtimes(R, f)
                forces[parent][0] += f_up
                forces[parent][1] += ca.mtimes(R, torque) + ca.cross(p, f_up)
        return ca.vertcat(*tau) + self.armature * qdd + self.damping * qd

    def _ground_points(self, robot: SwatterRobot, monitor: ClearanceMonitor) -> None:
        """The points whose heights bound the ground clearance, in their joints' frames.

        ``meshes``: per mesh, (its joint, its hull vertices in the joint's frame) for the
        optimiser to choose from; ``fixed``: the plate's corners and the handle's end
        centres (the points (3, 10), in the plate's joint's frame).
        """
        objects = robot.collision_model.geometryObjects
        self.meshes: list[tuple[int, np.ndarray]] = []
        for index, _, vertices in monitor.meshes:
            obj = objects[index]
            M = obj.placement
            self.meshes.append((obj.parentJoint, vertices @ M.rotation.T + M.translation))
        plate, handle = objects[monitor.plate_index], objects[monitor.handle_index]
        corners = monitor.plate_corners @ plate.placement.rotation.T + plate.placement.translation
        axis = handle.placement.rotation[:, 2] * monitor.handle_half_length
        ends = handle.placement.translation + np.outer([1.0, -1.0], axis)
        self.plate_joint = plate.parentJoint
        self.plate_placement = plate.placement
        self.fixed = np.vstack([corners, ends]).T
        self.slots = 0  # mesh vertices per mesh, set by :meth:`with_slots`
        self.point_joints: list[int] = [plate.parentJoint] * 10
        self.handle_axis = handle.placement.rotation[:, 2]
        self.handle_radius = monitor.handle_radius
        self.plate_half_extents = np.asarray(monitor.plate_half_extents, float)

    def with_slots(self, slots: int) -> RunUpModel:
        """This model with ``slots`` vertices of every mesh among the height points."""
        self.slots = slots
        self.point_joints = [j for j, _ in self.meshes for _ in range(slots)] + [
            self.plate_joint
        ] * 10
        q = ca.SX.sym("q", self.nq)
        points = ca.SX.sym("P", 3, len(self.point_joints))
        self.heights = ca.Function("heights", [q, points], [self._heights(q, points)])
        return self

    def _heights(self, q: ca.SX, points: ca.SX) -> ca.SX:
        placed = self.joint_placements(q)
        rows = []
        for m, joint in enumerate(self.point_joints):
            R, p = placed[joint - 1]
            rows.append(ca.dot(R[2, :].T, points[:, m]) + p[2])
        # the handle's end centres less the rim's drop below them: r sin(the axis' tilt)
        R = placed[self.plate_joint - 1][0]
        tilt = ca.dot(R[2, :].T, ca.DM(self.handle_axis)) ** 2
        drop = self.handle_radius * ca.sqrt(ca.fmax(1.0 - tilt, 0.0) + 1e-18)
        return ca.vertcat(*rows[:-2], rows[-2] - drop, rows[-1] - drop)

    def _arm_gaps(self, q: ca.SX, centre: ca.SX) -> ca.SX:
        placed = self.joint_placements(q)
        R, p = placed[self.plate_joint - 1]
        a, b = (p + ca.mtimes(R, ca.DM(self.fixed[:, k])) for k in (8, 9))
        along = ca.fmin(ca.fmax(ca.dot(centre - a, b - a) / ca.sumsqr(b - a), 0.0), 1.0)
        gaps = [_norm(centre - a - along * (b - a)) - self.handle_radius]
        for joint, local in self.meshes[-WRISTS:]:
            middle = 0.5 * (local.min(axis=0) + local.max(axis=0))
            radius = float(np.linalg.norm(local - middle, axis=1).max())
            R, p = placed[joint - 1]
            gaps.append(_norm(centre - p - ca.mtimes(R, ca.DM(middle))) - radius)
        return ca.vertcat(*gaps) - WORLD.ball_radius

    def _ball_gap(self, q: ca.SX, centre: ca.SX) -> ca.SX:
        R_joint, p_joint = self.joint_placements(q)[self.plate_joint - 1]
        M = self.plate_placement
        R = ca.mtimes(R_joint, ca.DM(M.rotation))
        p = p_joint + ca.mtimes(R_joint, ca.DM(M.translation))
        half = ca.DM(self.plate_half_extents)
        local = ca.fmin(ca.fmax(ca.mtimes(R.T, centre - p), -half), half)
        return _norm(centre - (ca.mtimes(R, local) + p)) - WORLD.ball_radius


def _norm(offset: ca.SX) -> ca.SX:
    """|offset|, smooth at 0 too (1e-9 m off there)."""
    return ca.sqrt(ca.sumsqr(offset) + 1e-18)


def mesh_heights(model: RunUpModel, robot: SwatterRobot, q: np.ndarray) -> list[np.ndarray]:
    """Each mesh's hull vertices' heights at q [m], on Pinocchio's placements."""
    pin.forwardKinematics(robot.model, robot.data, q)
    return [
        local @ robot.data.oMi[joint].rotation[2] + robot.data.oMi[joint].translation[2]
        for joint, local in model.meshes
    ]
