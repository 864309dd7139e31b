"""The report's test cases and the outcome the report gave for each.

The two tables of the report (the video cases and appendix A's edge cases)
ship as package data, ``flyswatter/data/seed_cases.csv``.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from importlib import resources

from flyswatter.config import WORLD
from flyswatter.model.scenario import in_basket, landing_error


@dataclass(frozen=True)
class ReportCase:
    """One row of the report's tables.

    Attributes:
        table: "main" (the video cases) or "edge" (appendix A).
        fly, basket: the inputs [m].
        report_final: the ball's final position the report got [m], or None.
        note: the report's comment.
    """

    table: str
    fly: tuple[float, float, float]
    basket: tuple[float, float, float]
    report_final: tuple[float, float, float] | None
    note: str

    @property
    def report_error(self) -> float | None:
        """The report's horizontal landing error [m] (None if it gave no position)."""
        if self.report_final is None:
            return None
        return landing_error(self.report_final, self.basket)

    @property
    def report_landed(self) -> bool:
        """Whether the report's ball came down to the ground.

        Down means a final position at z = ball radius; one left at the fly's
        height was never hit.
        """
        return self.report_final is not None and self.report_final[2] <= WORLD.ball_radius + 1e-9

    @property
    def report_in_basket(self) -> bool:
        """Whether the report's ball ended in the basket (SPEC.md's rule)."""
        return self.report_landed and in_basket(self.report_error)


def _triple(row: dict[str, str], prefix: str) -> tuple[float, float, float]:
    """The x, y, z columns of ``prefix`` as floats."""
    return float(row[prefix + "x"]), float(row[prefix + "y"]), float(row[prefix + "z"])


def report_cases() -> list[ReportCase]:
    """The report's test cases, in its order."""
    text = resources.files("flyswatter").joinpath("data/seed_cases.csv").read_text()
    cases = []
    for row in csv.DictReader(text.splitlines()):
        final = _triple(row, "seed_final_") if row["seed_final_x"] else None
        cases.append(
            ReportCase(
                table=row["table"],
                fly=_triple(row, "fly_"),
                basket=_triple(row, "basket_"),
                report_final=final,
                note=row["seed_note"],
            )
        )
    return cases
