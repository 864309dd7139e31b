"""The human-readable summary of one episode (``flyswatter swat`` without ``--json``)."""

from __future__ import annotations


def summary(result) -> str:
    """A few human-readable lines about one episode."""
    from flyswatter.simulation.result import Status

    lines = [
        f"mode {result.mode}, {result.physics} physics: fly {vector_text(result.fly)} -> basket "
        f"{vector_text(result.basket)}, gravity {result.gravity:g} m/s^2",
        f"  planned in {result.plan_time_ms:.1f} ms",
    ]
    if result.status is Status.UNREACHABLE:
        lines.append(f"  unreachable: {result.reason}")
        return "\n".join(lines)
    for phase, start, end in result.phase_times:
        lines.append(f"  {phase:<7} {start:6.3f} s .. {end:6.3f} s")
    if result.hit:
        planned = result.planned_contact_time
        lines.append(f"  contact at {result.contact_time:.3f} s (planned {planned:.3f} s)")
        if result.impacts > 1:
            lines.append(
                f"  struck {result.impacts} times; released at {result.release_time:.3f} s"
            )
        lines.append(
            f"  launch {vector_text(result.launch_velocity)} m/s"
            f" (planned {vector_text(result.planned_launch_velocity)})"
        )
        lines.append(
            f"  at the touch the swatter was {result.tracking_position_error * 1e3:.2f} mm, "
            f"{result.tracking_velocity_error * 1e3:.1f} mm/s and "
            f"{result.tracking_normal_error:.2f} deg off its plan"
        )
    else:
        lines.append("  the swatter never touched the ball")
    if result.landing is not None:
        verdict = "IN the basket" if result.in_basket else "missed the basket"
        lines.append(
            f"  landed at {vector_text(result.landing)}, {result.error * 100:.1f} cm from the "
            f"basket centre: {verdict}"
        )
    lines.append(
        f"  peak joint speed {100 * result.peak_speed_ratio:.0f}% and torque "
        f"{100 * result.peak_torque_ratio:.0f}% of the UR10 limits, "
        f"lowest point {result.min_ground_clearance * 100:.1f} cm above the ground"
    )
    if result.min_self_clearance is not None:
        touching = " (the arm touches itself)" if result.min_self_clearance < 0.0 else ""
        lines.append(
            f"  closest approach of the arm to itself {result.min_self_clearance * 100:.1f} cm"
            f"{touching}"
        )
    if result.departures:
        broken = result.departure_sizes or result.departures
        lines.append(f"  departed from its plan: {'; '.join(map(str, broken))}")
    elif result.departures is not None:
        lines.append("  kept its plan's promise")
    if result.reason:
        lines.append(f"  {result.reason}")
    return "\n".join(lines)


def vector_text(values) -> str:
    """A vector as ``(x, y, z)``, three decimals each."""
    return "(" + ", ".join(f"{v:.3f}" for v in values) + ")"
