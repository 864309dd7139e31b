"""The episode record of SPEC.md: one sample per control period, saved as npz.

Written with ``numpy.savez`` (no pickled objects); read back with
:func:`load_record`.
"""

from __future__ import annotations

import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flyswatter.atomic import atomic_write
from flyswatter.config import JOINT_NAMES
from flyswatter.errors import RecordError
from flyswatter.flight.sightings import Sightings

SAMPLE_KEYS = (
    "t",
    "q",
    "qd",
    "tip_pos",
    "tip_vel",
    "tip_rot",
    "ball_pos",
    "ball_vel",
    "phase",
)
# what a simulator records of each sample; the tip's come from the joints at the end
STATE_KEYS = ("t", "q", "qd", "ball_pos", "ball_vel", "phase")
_ARRAY_KEYS = ("q", "qd", "ball_pos", "ball_vel")  # the STATE_KEYS that are vectors
# each sample key's shape after its first axis, the N samples (SPEC.md, "Episode record")
_SAMPLE_SHAPES = {
    "t": (),
    "q": (len(JOINT_NAMES),),
    "qd": (len(JOINT_NAMES),),
    "tip_pos": (3,),
    "tip_vel": (3,),
    "tip_rot": (3, 3),
    "ball_pos": (3,),
    "ball_vel": (3,),
    "phase": (),
}


@dataclass(frozen=True)
class EpisodeRecord:
    """Arrays of one episode, all in the world frame (SPEC.md, "Episode record").

    Attributes:
        t: (N,) time [s]; not evenly spaced where the impact or the landing
            falls between two control periods.
        q, qd: (N, 6) joint positions [rad] and velocities [rad/s]; qd is the
            velocity held over the period that starts at the sample.
        tip_pos, tip_vel: (N, 3) swatter_tip position [m] and velocity [m/s].
        tip_rot: (N, 3, 3) swatter_tip orientation R_world_tip.
        ball_pos, ball_vel: (N, 3) ball centre [m] and velocity [m/s].
        phase: (N,) 0 setup, 1 hit, 2 return, 3 done.
        contact_index: sample of the first impact, -1 if none.
        release_index: sample of the last impact, -1 if none; from there the
            ball follows one projectile to the ground. It equals
            ``contact_index`` unless the ball was struck again (in seed mode
            the report's box re-strikes it every period it holds).
        fly, basket: (3,) the inputs [m].
        gravity: [m/s^2]; ball_radius: [m]; dt: control period [s].
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tip_pos: np.ndarray
    tip_vel: np.ndarray
    tip_rot: np.ndarray
    ball_pos: np.ndarray
    ball_vel: np.ndarray
    phase: np.ndarray
    contact_index: int
    release_index: int
    fly: np.ndarray
    basket: np.ndarray
    gravity: float
    ball_radius: float
    dt: float
    joint_names: tuple[str, ...] = JOINT_NAMES

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def period_starts(self, period: float | None = None) -> np.ndarray:
        """Indices of the samples at the period starts t = k period (default: ``dt``).

        Events between them (a touch, the landing) are left out, and of several
        samples at one period start the last, which carries the period's
        command. A controller's clock (``period`` a multiple of ``dt``) picks
        every so many periods.
        """
        ticks = self.t / (self.dt if period is None else period)
        on_grid = np.flatnonzero(np.abs(ticks - np.round(ticks)) < 1e-6)
        tick = np.round(ticks[on_grid])
        return on_grid[np.append(tick[1:] != tick[:-1], True)] if on_grid.size else on_grid

    def save(self, path: str | Path, sightings: Sightings | None = None) -> None:
        """Write the record as npz (numpy's zip of arrays, no pickles) at exactly ``path``.

        It is written through an open file, so numpy appends no ``.npz`` suffix.
        ``sightings``: a fly planned from the sensor's, written beside the samples as
        :meth:`Sightings.arrays <flyswatter.flight.sightings.Sightings.arrays>` names them
        (:func:`load_sightings` reads them back).
        """
        arrays = {key: getattr(self, key) for key in SAMPLE_KEYS}
        if sightings is not None:
            arrays.update(sightings.arrays())
        try:
            with atomic_write(path, "wb") as stream:
                np.savez(
                    stream,
                    **arrays,
                    contact_index=np.int64(self.contact_index),
                    release_index=np.int64(self.release_index),
                    fly=self.fly,
                    basket=self.basket,
                    gravity=np.float64(self.gravity),
                    ball_radius=np.float64(self.ball_radius),
                    dt=np.float64(self.dt),
                    joint_names=np.array(self.joint_names, dtype=str),
                )
        except OSError as exc:
            raise RecordError(f"cannot write the record to {path}: {exc.strerror}") from exc


def load_record(path: str | Path) -> EpisodeRecord:
    """Read a record written by :meth:`EpisodeRecord.save`.

    Raises:
        RecordError: the file cannot be read, or is not such a record.
    """
    if Path(path).is_file() and not zipfile.is_zipfile(path):
        raise RecordError(f"{path} is not a flyswatter record: not an npz file")
    try:
        with np.load(Path(path), allow_pickle=False) as npz:
            _check_arrays(npz)
            return EpisodeRecord(
                **{key: npz[key] for key in SAMPLE_KEYS},
                contact_index=int(npz["contact_index"]),
                release_index=int(npz["release_index"])
                if "release_index" in npz
                else int(npz["contact_index"]),
                fly=npz["fly"],
                basket=npz["basket"],
                gravity=float(npz["gravity"]),
                ball_radius=float(npz["ball_radius"]),
                dt=float(npz["dt"]),
                joint_names=tuple(str(n) for n in npz["joint_names"]),
            )
    except OSError as exc:
        raise RecordError(f"{path} is not a flyswatter record: {exc.strerror or exc}") from exc
    except (KeyError, ValueError) as exc:
        raise RecordError(f"{path} is not a flyswatter record: {exc}") from exc


def _check_arrays(npz) -> None:
    """Refuse arrays whose shapes or indices are not those of SPEC.md's record.

    Raises:
        KeyError: a key of the record is missing.
        ValueError: there is no sample; an array has another shape or holds no numbers;
            an index is neither a sample's nor -1; ``dt`` is not a positive period.
    """
    if npz["t"].ndim != 1:
        raise ValueError(f"t has the shape {npz['t'].shape}, not (N,)")
    samples = len(npz["t"])
    if samples == 0:
        raise ValueError("it has no sample")
    shapes = {key: (samples, *shape) for key, shape in _SAMPLE_SHAPES.items()}
    shapes.update(fly=(3,), basket=(3,), gravity=(), ball_radius=(), dt=())
    indices = ["contact_index"] + (["release_index"] if "release_index" in npz else [])
    shapes.update(dict.fromkeys(indices, ()))
    for key, shape in shapes.items():
        array = npz[key]
        if array.shape != shape:
            raise ValueError(f"{key} has the shape {array.shape}, not {shape}")
        if not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)):
            raise ValueError(f"{key} holds {array.dtype} values, not real numbers")
    if npz["joint_names"].shape != (len(JOINT_NAMES),):
        raise ValueError(f"joint_names has the shape {npz['joint_names'].shape}, not (6,)")
    for key in indices:
        index = npz[key]
        if not np.issubdtype(index.dtype, np.integer) or not -1 <= index < samples:
            raise ValueError(f"{key} {index} is neither a sample (0..{samples - 1}) nor -1")
    dt = npz["dt"]
    if not np.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt {dt} is not a positive control period [s]")


def load_sightings(path: str | Path) -> Sightings | None:
    """The sightings saved with a record (:meth:`EpisodeRecord.save`), or None if it has none.

    Raises:
        RecordError: the file cannot be read, or its sightings are incomplete.
    """
    try:
        with np.load(Path(path), allow_pickle=False) as npz:
            return Sightings.from_arrays(npz)
    except OSError as exc:
        raise RecordError(f"{path} is not a flyswatter record: {exc.strerror or exc}") from exc
    except (KeyError, ValueError) as exc:
        raise RecordError(f"{path} has incomplete sightings: {exc}") from exc


class Recorder:
    """Collects samples during a simulation and builds the record.

    The vector samples are kept as blocks of rows (one row per :meth:`append`, many per
    :meth:`extend`), the scalars as lists of numbers.
    """

    def __init__(self) -> None:
        self.rows: dict[str, list] = {key: [] for key in STATE_KEYS}
        self.samples = 0
        self.contact_index = -1
        self.release_index = -1

    def append(self, **sample) -> int:
        """Add one sample (the STATE_KEYS); returns its index.

        The arrays are copied now (a backend may reuse its own); the scalars, time
        and phase, are kept as numbers and become arrays in :meth:`build`.
        """
        rows = self.rows
        for key in _ARRAY_KEYS:
            rows[key].append(np.array(sample[key], dtype=float)[None])
        rows["t"].append(float(sample["t"]))
        rows["phase"].append(int(sample["phase"]))
        self.samples += 1
        return self.samples - 1

    def extend(self, **samples: np.ndarray) -> None:
        """Add many samples at once: each STATE_KEY's (n, ...) array of rows, kept as it is."""
        rows = self.rows
        for key in _ARRAY_KEYS:
            rows[key].append(samples[key])
        rows["t"].extend(samples["t"].tolist())
        rows["phase"].extend(samples["phase"].tolist())
        self.samples += len(samples["t"])

    def build(
        self,
        fly,
        basket,
        gravity: float,
        ball_radius: float,
        dt: float,
        tips: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]],
    ) -> EpisodeRecord:
        """The finished record; ``tips(q, qd)`` gives every sample's (tip_pos, tip_vel, tip_rot)."""
        a = {key: np.concatenate(self.rows[key]) for key in _ARRAY_KEYS}
        a["t"] = np.array(self.rows["t"], dtype=float)
        a["phase"] = np.array(self.rows["phase"], dtype=int)
        a["tip_pos"], a["tip_vel"], a["tip_rot"] = tips(a["q"], a["qd"])
        return EpisodeRecord(
            t=a["t"],
            q=a["q"],
            qd=a["qd"],
            tip_pos=a["tip_pos"],
            tip_vel=a["tip_vel"],
            tip_rot=a["tip_rot"],
            ball_pos=a["ball_pos"],
            ball_vel=a["ball_vel"],
            phase=a["phase"].astype(np.int64),
            contact_index=self.contact_index,
            release_index=self.release_index,
            fly=np.asarray(fly, float),
            basket=np.asarray(basket, float),
            gravity=float(gravity),
            ball_radius=float(ball_radius),
            dt=float(dt),
        )
