"""An episode's joint motion as a URScript program for a UR10, and as a CSV for ur-rtde.

The joints of the episode record (what the simulated arm did, period by
period) are taken on the robot controller's own clock: every period of the
500 Hz e-Series controller, or every fourth for the 125 Hz CB3. The program:

1. ``set_payload`` and ``set_tcp``: the swatter's mass and centre of mass in
   the flange (tool0) frame (:func:`swatter_payload`, the model's), so that
   the controller's dynamics and its protective stops count the swatter in,
   and the tip as the tool centre point (:func:`tip_tcp`, the model's
   ``T_TOOL0_TIP``), so that the pendant shows where the plate is;
2. ``movej`` to the first pose, slowly (0.5 rad/s, 0.5 rad/s^2): the arm
   starts the swing at rest where the plan starts it;
3. one ``servoj`` per controller period, ``t`` one period, so that the
   controller's own clock paces the motion exactly as the simulator's did;
4. ``stopj``, once the record's last pose (the arm back at rest) is sent.

``servoj``'s two tuning numbers, stated here because they shape the hit:

* ``lookahead_time = 0.03 s`` -- the smallest the controller accepts. The
  controller smooths the target over this horizon and lags it by about as
  much; a swing that must meet the ball at the planned instant wants the least
  lag, and the record is already smooth (Ruckig's jerk-limited plan).
* ``gain = 1000`` -- mid-range of 100..2000: stiff enough to follow 3 rad/s
  hits within a few periods. UR warns that a high gain or a short lookahead
  may make the servo unstable, and the lookahead here is the shortest: this
  is the pair to try first, at a low speed, not a proven one.

The program is one ``def ... end`` block, as the controller runs a script
sent to its port 30002 (or a Polyscope Script node loads from a file).
``flyswatter swat --urscript`` writes none for a motion beyond a joint's
position or speed limit between targets (:func:`within_limits`). The
program's summary comment, and the command's line, give the peak joint
accelerations the targets imply (:func:`peak_accelerations`): Universal
Robots publish no limit on them (the torques bound them), and nothing else
tells the user what the servo will be asked. None of this has run on a
robot here: the program is checked against the record (every pose, the joint
limits, the speeds between poses), not against a controller. Run it first
with the swatter off and the speed slider low.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from flyswatter.config import UR10, WORLD, WorldConfig
from flyswatter.errors import InvalidScenarioError
from flyswatter.model.geometry import T_TOOL0_TIP
from flyswatter.model.robot import swatter_masses
from flyswatter.simulation.record import EpisodeRecord

UR_RATES = (500, 125)  # [Hz]: e-Series, CB3
LOOKAHEAD_TIME = 0.03  # [s], servoj's smallest
SERVO_GAIN = 1000  # servoj's proportional gain, 100..2000
MOVEJ_SPEED = 0.5  # [rad/s] to the start pose
MOVEJ_ACCELERATION = 0.5  # [rad/s^2]
STOPJ_DECELERATION = 2.0  # [rad/s^2]


@dataclass(frozen=True)
class ServoStream:
    """The joint targets of one episode on a UR controller's clock.

    Attributes:
        rate: controller frequency [Hz].
        t: (N,) times [s] from the swing's start, k / rate.
        q: (N, 6) joint targets [rad].
        qd: (N, 6) the record's joint velocities there [rad/s].
    """

    rate: int
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray


def servo_stream(record: EpisodeRecord, rate: int = 500) -> ServoStream:
    """The record's joint samples at the UR controller's periods.

    The record holds one sample at every simulator period (2 ms) plus events
    (the touch, the landing) between them; the stream keeps the periods' own
    samples at t = k / rate, the last of several at one instant, until the
    arm comes to its final rest (the record goes on while the ball flies).

    Raises:
        InvalidScenarioError: a rate that is not a UR controller's, or a
            simulator period that does not divide the controller's.
    """
    if rate not in UR_RATES:
        raise InvalidScenarioError(f"--ur-rate {rate}: a UR controller runs at 500 or 125 Hz")
    period = 1.0 / rate
    step = period / record.dt
    if abs(step - round(step)) > 1e-9 or round(step) < 1:
        raise InvalidScenarioError(
            f"the record's period {record.dt * 1e3:g} ms does not divide the controller's "
            f"{period * 1e3:g} ms"
        )
    last = record.period_starts(period)
    moving = np.flatnonzero(np.any(record.q[last] != record.q[last][-1], axis=1))
    if len(moving) == 0:
        raise InvalidScenarioError("the arm did not move: there is no motion to send")
    last = last[: moving[-1] + 2]  # up to the first pose of the final rest
    ticks_kept = np.round(record.t[last] / period).astype(np.int64)
    return ServoStream(rate, ticks_kept * period, record.q[last], record.qd[last])


def urscript(stream: ServoStream, name: str = "flyswatter_swing") -> str:
    """The URScript program of ``stream`` (see the module's description)."""
    period = 1.0 / stream.rate
    mass, centre = swatter_payload()
    lines = [
        f"def {name}():",
        f"  # {describe(stream)}",
        f"  # lookahead_time {LOOKAHEAD_TIME} s (the least lag), gain {SERVO_GAIN} (mid-range)",
        f"  set_payload({mass!r}, {_vector(centre)})",
        f"  set_tcp(p{_vector(tip_tcp())})",
        f"  movej({_pose(stream.q[0])}, a={MOVEJ_ACCELERATION}, v={MOVEJ_SPEED})",
    ]
    lines += [
        f"  servoj({_pose(q)}, 0, 0, {period:g}, {LOOKAHEAD_TIME}, {SERVO_GAIN})" for q in stream.q
    ]
    lines += [f"  stopj({STOPJ_DECELERATION})", "end", ""]
    return "\n".join(lines)


def describe(stream: ServoStream) -> str:
    """One line: the targets, the motion's length and the peak joint accelerations."""
    peaks = ", ".join(f"{a:.1f}" for a in peak_accelerations(stream))
    return (
        f"{len(stream.t)} servoj targets at {stream.rate} Hz, {stream.t[-1]:.3f} s of motion, "
        f"peak joint accelerations {peaks} rad/s^2"
    )


def swatter_payload(world: WorldConfig = WORLD) -> tuple[float, np.ndarray]:
    """The swatter's mass [kg] and centre of mass in the flange (tool0) frame [m].

    Its parts are :func:`flyswatter.model.robot.swatter_masses`', the model's.
    """
    parts = swatter_masses(pin.SE3.Identity(), world)  # placed in tool0's frame
    mass = sum(inertia.mass for _, inertia, _ in parts)
    moment = sum(inertia.mass * (placement * inertia).lever for _, inertia, placement in parts)
    return float(mass), np.asarray(moment) / mass


def tip_tcp() -> np.ndarray:
    """The swatter tip in tool0 as a UR pose: x, y, z [m], then a rotation vector [rad]."""
    return np.concatenate([T_TOOL0_TIP[:3, 3], pin.log3(T_TOOL0_TIP[:3, :3])])


def peak_accelerations(stream: ServoStream) -> np.ndarray:
    """(6,) each joint's largest acceleration the targets imply [rad/s^2].

    Second differences of the targets at the program's period, the arm at rest
    at the first target before the stream and at the last after it.
    """
    q = np.concatenate([stream.q[:1], stream.q, stream.q[-1:]])
    return np.abs(np.diff(q, n=2, axis=0)).max(axis=0) * stream.rate**2


def _pose(q: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:.9f}" for v in q) + "]"


def _vector(values: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:.6f}" for v in values) + "]"


def stream_csv(stream: ServoStream) -> str:
    """The stream as CSV: t, q1..q6 [rad], qd1..qd6 [rad/s] (``examples/rtde_replay.py``)."""
    header = ["t", *(f"q{i}" for i in range(1, 7)), *(f"qd{i}" for i in range(1, 7))]
    rows = [",".join(header)]
    for t, q, qd in zip(stream.t, stream.q, stream.qd, strict=True):
        rows.append(",".join([f"{t:.6f}", *(f"{v:.9f}" for v in q), *(f"{v:.9f}" for v in qd)]))
    return "\n".join(rows) + "\n"


def within_limits(stream: ServoStream) -> tuple[float, float]:
    """(largest |q_i| over its position limit, largest joint speed between targets over its limit).

    Both at most 1 for a stream the UR10 can follow.
    """
    lower, upper = np.asarray(UR10.position_lower), np.asarray(UR10.position_upper)
    position = float(np.max(np.maximum(stream.q / upper, stream.q / lower)))
    speed = np.abs(np.diff(stream.q, axis=0)) / np.diff(stream.t)[:, None] / UR10.speed
    return position, float(speed.max()) if len(speed) else 0.0
