"""The planned traverse: knot values of every phase, their interpolant, and file I/O.

A :class:`Trajectory` stacks the knots of all phases in time order. Phases are
contiguous blocks of knots; at a catch the last knot of phase ``p`` and the first
knot of phase ``p + 1`` share one time but carry different coordinates (each phase
uses its own rooted model). :meth:`Trajectory.sample` evaluates the collocation
scheme's own interpolant; :meth:`Trajectory.save` / :meth:`Trajectory.load` round
trip through a self-describing ``.npz`` (see ``docs/file_formats.md``).
"""

from __future__ import annotations

import csv
import io
import json
import os
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin._files import atomic_write, package_versions
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.transcription.schemes import SCHEMES
from monkeybar_pin.robot.model import Robot, load_robot

FORMAT = "monkeybar_pin.trajectory"
FORMAT_VERSION = 3  # 2: Lobatto interior node states (``stages``); 3: ``roles``, ``robot_options``
FLIGHT_VERSION = 4  # files with flight phases (``flight_root``); the others stay at 3
ROLES = ("grip_hand", "free_hand", "shoulder")
FRAME_NAMES = ("hand1", "hand2", "shoulder")  # the roles' frames in files without ``roles``
_ARRAYS = ("time", "q", "v", "a", "tau", "tau_mid", "phase", "bars", "phase_bars",
           "q_world", "torque_limits", "plane_normal", "stages", "flight_root")
_JSON = ("scenario", "stats", "verification", "versions", "roles", "robot_options")
_TIME_TOL = 1e-9  # [s] catch times of consecutive phases must agree to this


def _jsonable(name: str, value: Any) -> dict[str, Any]:
    """``value`` as plain JSON types (numpy scalars/arrays become numbers/lists)."""
    def default(obj: Any) -> Any:
        if isinstance(obj, np.ndarray | np.generic):
            return obj.tolist()
        raise TypeError(f"{type(obj).__name__} is not JSON-serialisable")

    try:
        out = json.loads(json.dumps(dict(value), default=default))
    except (TypeError, ValueError) as err:
        raise InvalidParameter(f"{name} must be a JSON-serialisable dict: {err}") from err
    return out  # type: ignore[no-any-return]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A planned multi-phase traverse (K knots, P phases, B bars).

    Attributes:
        time: Knot times (K,) [s], nondecreasing; strictly increasing within a phase.
        q: Joint angles (K, nq) in each phase's own rooted model [rad].
        v: Joint velocities (K, nv) [rad/s].
        a: Joint accelerations at the knots (K, nv) [rad/s^2].
        tau: Actuated torques at the knots (K, nu) [N m].
        tau_mid: Midpoint torque of the interval starting at each knot (K, nu)
            [N m] (Hermite-Simpson and Lobatto); NaN at the last knot of a phase,
            all NaN for the trapezoidal scheme.
        phase: Phase index of each knot (K,), contiguous blocks 0, 1, ..., P-1.
        scheme: ``"hermite_simpson"``, ``"trapezoidal"`` or ``"lobatto5"``.
        bars: Bar positions (B, 2) in plane coordinates (x, z) [m].
        phase_bars: (P, 2) indices into ``bars``: (grip bar, target bar) per phase.
        grip_hand: Frame name of the gripping hand per phase (P,).
        q_world: (K, nq + 2) source-robot configuration with a free planar root,
            ``[x, z, theta1, theta2, ...]``: the source grip hand's position (x, z)
            [m] in plane coordinates, then the source robot's joint angles [rad].
        frames: World positions (K, 3) [m] of the frames named in :attr:`roles`.
        torque_limits: Torque limits (nu,) [N m].
        urdf: The source robot URDF text (rooted at its first grip hand's bar).
        plane_normal: Normal (3,) of the plane of motion (world).
        scenario: The scenario that was planned (JSON-serialisable).
        stats: Solver statistics (JSON-serialisable).
        verification: Re-integration / constraint checks (JSON-serialisable).
        versions: Package versions that produced the plan.
        stages: ``[q, v, a]`` at the interior nodes of the interval starting at each
            knot, (K, m, nq + 2 nv) [rad, rad/s, rad/s^2], m = 3 for ``"lobatto5"``
            (NaN at the last knot of a phase) and m = 0 for the other schemes
            (the default, an empty array, means m = 0).
        roles: Frame of each role of the source robot: ``grip_hand`` (its first
            grip), ``free_hand`` and ``shoulder`` (or tail), as detected by
            :func:`~monkeybar_pin.robot.model.load_robot` or chosen there; files
            written before roles were recorded read as ``hand1``, ``hand2``,
            ``shoulder``.
        robot_options: The keyword options :func:`~monkeybar_pin.robot.model.load_robot`
            needs to rebuild the source robot from :attr:`urdf` (see :meth:`robot`).
        flight_root: (K, 6) ``[x, z, xdot, zdot, xddot, zddot]`` of the released hand
            from the release bar at flight knots [m, m/s, m/s^2], NaN elsewhere (their
            ``q, v, a``: the flying robot's joints); (0, 6) without flight (default).

    Raises:
        InvalidParameter: Inconsistent shapes, phases, times or non-JSON dicts.
    """

    time: NDArray[np.float64]
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    tau: NDArray[np.float64]
    tau_mid: NDArray[np.float64]
    phase: NDArray[np.int64]
    scheme: str
    bars: NDArray[np.float64]
    phase_bars: NDArray[np.int64]
    grip_hand: tuple[str, ...]
    q_world: NDArray[np.float64]
    frames: dict[str, NDArray[np.float64]]
    torque_limits: NDArray[np.float64]
    urdf: str
    plane_normal: NDArray[np.float64]
    scenario: dict[str, Any] = field(default_factory=dict)
    stats: dict[str, Any] = field(default_factory=dict)
    verification: dict[str, Any] = field(default_factory=dict)
    versions: dict[str, str] = field(default_factory=package_versions)
    stages: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0, 0)))
    roles: dict[str, str] = field(default_factory=lambda: dict(zip(ROLES, FRAME_NAMES,
                                                                  strict=True)))
    robot_options: dict[str, Any] = field(default_factory=dict)
    flight_root: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 6)))

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        if self.stages is None or np.size(self.stages) == 0:  # no interior nodes
            nq, nv = (np.shape(x)[1] if np.ndim(x) == 2 else 0 for x in (self.q, self.v))
            put("stages", np.zeros((len(np.atleast_1d(self.time)), 0, nq + 2 * nv)))

        for name in _ARRAYS:
            dtype = np.int64 if name in ("phase", "phase_bars") else np.float64
            try:
                put(name, np.array(getattr(self, name), dtype=dtype))
            except (TypeError, ValueError) as err:
                raise InvalidParameter(f"{name} must be a numeric array: {err}") from err
        put("frames", {k: np.array(v, dtype=np.float64) for k, v in dict(self.frames).items()})
        put("grip_hand", tuple(str(h) for h in self.grip_hand))
        for name in _JSON:
            put(name, _jsonable(name, getattr(self, name)))
        self._check()

    def _check(self) -> None:
        t, K = self.time, len(self.time)
        if t.ndim != 1 or K < 2 or not np.all(np.isfinite(t)):
            raise InvalidParameter("time must be a finite 1-D array of at least 2 knots [s]")
        if self.scheme not in SCHEMES:
            raise InvalidParameter(f"scheme {self.scheme!r} is not one of {tuple(SCHEMES)}")
        nq, nv, nu = (x.shape[1] if x.ndim == 2 else -1 for x in (self.q, self.v, self.tau))
        shapes = {"q": (K, nq), "v": (K, nv), "a": (K, nv), "tau": (K, nu),
                  "tau_mid": (K, nu), "phase": (K,), "q_world": (K, nq + 2),
                  "torque_limits": (nu,), "plane_normal": (3,),
                  "flight_root": (K if self.flight_root.size else 0, 6),
                  "stages": (K, len(SCHEMES[self.scheme].interior), nq + 2 * nv)}
        got = {name: getattr(self, name).shape for name in shapes}
        shapes |= {f"frames[{n!r}]": (K, 3) for n in self.frames}
        got |= {f"frames[{n!r}]": p.shape for n, p in self.frames.items()}
        for name, shape in shapes.items():
            if got[name] != shape or -1 in shape:
                raise InvalidParameter(f"{name} has shape {got[name]}, expected {shape} "
                                       "(K knots, nq = nv joints, nu actuated)")
        bad = [n for n in ("q", "v", "a", "tau", "q_world") if not np.all(np.isfinite(
            getattr(self, n)))]
        if bad:
            raise InvalidParameter(f"{', '.join(bad)} must be finite at every knot (NaN or inf)")
        if sorted(self.roles) != sorted(ROLES):
            raise InvalidParameter(f"roles must name a frame for each of {ROLES}, got "
                                   f"{sorted(self.roles)}")
        missing = set(self.roles.values()) - set(self.frames)
        if missing:
            raise InvalidParameter(f"frames lacks {sorted(missing)}; give (K, 3) positions [m]")
        ph = self.phase
        if ph[0] != 0 or np.any(np.diff(ph) < 0) or np.any(np.diff(ph) > 1):
            raise InvalidParameter("phase must run 0, 1, ..., P-1 in contiguous blocks")
        P = self.n_phases
        if self.bars.ndim != 2 or self.bars.shape[1] != 2:
            raise InvalidParameter(f"bars has shape {self.bars.shape}, expected (B, 2)")
        if self.phase_bars.shape != (P, 2) or len(self.grip_hand) != P:
            raise InvalidParameter(f"phase_bars must be ({P}, 2) and grip_hand of length {P}")
        if np.any(self.phase_bars < 0) or np.any(self.phase_bars >= len(self.bars)):
            raise InvalidParameter("phase_bars index a bar that is not in bars")
        mid_expected = np.zeros(K, dtype=bool)
        for p in range(P):
            s = self.phase_slice(p)
            if s.stop - s.start < 2 or np.any(np.diff(t[s]) <= 0.0):
                raise InvalidParameter(f"phase {p} needs >= 2 knots at increasing times")
            if p > 0 and abs(t[s.start] - t[s.start - 1]) > _TIME_TOL:
                raise InvalidParameter(f"phase {p} must start at the catch time of phase {p - 1}")
            mid_expected[s.start:s.stop - 1] = SCHEMES[self.scheme].uses_midpoint
        nan = np.isnan(self.tau_mid)
        if nan[mid_expected].any() or not nan[~mid_expected].all():
            raise InvalidParameter("tau_mid must be set on every Hermite-Simpson or Lobatto "
                                   "interval and NaN at the last knot of each phase (all NaN "
                                   "if trapezoidal)")
        if self.stages.shape[1]:
            inner = np.asarray(np.isnan(self.stages).any(axis=(1, 2)))
            if inner[mid_expected].any() or not np.isnan(self.stages[~mid_expected]).all():
                raise InvalidParameter("stages must be finite on every interval and NaN at "
                                       "the last knot of each phase")

    def robot(self) -> Robot:
        """The source robot, rebuilt from :attr:`urdf` with :attr:`robot_options`."""
        return load_robot(self.urdf, **self.robot_options)

    @property
    def free_hands(self) -> tuple[str, ...]:
        """Frame name of the swinging hand per phase (P,): the other hand of each grip."""
        grip, free = self.roles["grip_hand"], self.roles["free_hand"]
        return tuple(free if g == grip else grip for g in self.grip_hand)

    @property
    def duration(self) -> float:
        """Total time from the first to the last knot [s]."""
        return float(self.time[-1] - self.time[0])

    @property
    def n_phases(self) -> int:
        """Number of phases P."""
        return int(self.phase[-1]) + 1

    def phase_slice(self, p: int) -> slice:
        """Knot indices of phase ``p``.

        Raises:
            InvalidParameter: No such phase.
        """
        if not 0 <= p < self.n_phases:
            raise InvalidParameter(f"phase {p} out of range 0..{self.n_phases - 1}")
        return slice(int(np.searchsorted(self.phase, p, "left")),
                     int(np.searchsorted(self.phase, p, "right")))

    def _locate(self, t: float) -> tuple[int, int, float, float]:
        """(phase, first knot of the interval, interval length h [s], t - t_k [s])."""
        t0, t1 = self.time[0], self.time[-1]
        if not t0 <= t <= t1:
            raise InvalidParameter(f"t = {t} s is outside the trajectory [{t0}, {t1}] s")
        bounds = np.searchsorted(self.phase, np.arange(self.n_phases + 1), "left")
        p = int(np.searchsorted(self.time[bounds[:-1]], t, "right")) - 1  # a catch: later phase
        s = slice(int(bounds[p]), int(bounds[p + 1]))
        k = s.start + min(int(np.searchsorted(self.time[s], t, "right")) - 1, s.stop - s.start - 2)
        h = float(self.time[k + 1] - self.time[k])
        return p, k, h, float(t - self.time[k])

    def sample(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                        NDArray[np.float64], int]:
        r"""State and torque at time ``t`` [s] from the scheme's own interpolant.

        Hermite-Simpson: ``q`` is the cubic Hermite with slopes ``v``, ``v`` the
        cubic Hermite with slopes ``a``, the torque the quadratic through
        ``tau_k``, ``tau_mid_k``, ``tau_{k+1}``. Lobatto: the same torque, the state
        the interval's quintic collocation polynomial (from the knots and
        :attr:`stages`). Trapezoidal: ``q = q_k + v_k s + (v_{k+1} - v_k) s^2 /
        (2h)``, ``v`` and the torque linear. At a catch time the later phase is
        used.

        Returns:
            ``(q [rad], v [rad/s], tau [N m], phase)``.

        Raises:
            InvalidParameter: ``t`` is outside ``[time[0], time[-1]]``.
        """
        p, k, h, d = self._locate(float(t))
        nq = self.q.shape[1]
        scheme = SCHEMES[self.scheme]
        x = scheme.interpolate(d, h, np.concatenate([self.q[k], self.v[k]]),
                               np.concatenate([self.q[k + 1], self.v[k + 1]]),
                               np.concatenate([self.v[k], self.a[k]]),
                               np.concatenate([self.v[k + 1], self.a[k + 1]]),
                               self.stages[k] if scheme.interior else None)
        tau = scheme.torque(d, h, self.tau[k], self.tau[k + 1], self.tau_mid[k])
        return x[:nq], x[nq:], tau, p

    def sample_world(self, t: float) -> NDArray[np.float64]:
        """Source-robot configuration ``[x, z, theta1, theta2, ...]`` at ``t`` [s].

        Linear interpolation of :attr:`q_world` between the knots of the phase
        containing ``t`` (the later phase at a catch), so between knots the
        gripping hand may leave its bar by the chord error (millimetres);
        :meth:`monkeybar_pin.viz.viewer.TrajectoryViewer.configuration` re-anchors it.

        Raises:
            InvalidParameter: ``t`` is outside ``[time[0], time[-1]]``.
        """
        _, k, h, d = self._locate(float(t))
        return self.q_world[k] + (self.q_world[k + 1] - self.q_world[k]) * (d / h)

    # --- files -------------------------------------------------------------

    def _payload(self) -> dict[str, NDArray[Any]]:
        out: dict[str, NDArray[Any]] = {n: getattr(self, n) for n in _ARRAYS
                                        if n != "flight_root" or self.flight_root.size}
        out |= {f"frame__{n}": p for n, p in self.frames.items()}
        text = {"format": FORMAT, "scheme": self.scheme, "urdf": self.urdf,
                "grip_hand": json.dumps(list(self.grip_hand))}
        text |= {n: json.dumps(getattr(self, n)) for n in _JSON}
        out |= {n: np.array(s) for n, s in text.items()}
        out["format_version"] = np.array(FLIGHT_VERSION if self.flight_root.size
                                         else FORMAT_VERSION)
        return out

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write every field to a self-describing ``.npz`` at ``path``, atomically.

        Returns:
            The path written.
        """
        payload = self._payload()
        return atomic_write(path, lambda fh: np.savez(fh, **payload))  # type: ignore[arg-type]

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Trajectory:
        """Read a trajectory written by :meth:`save` (exact round trip).

        Raises:
            InvalidParameter: ``"not a valid trajectory file: <path> (<reason>)"``: not
                an ``.npz`` written by :meth:`save` (truncated, empty, CSV...), a missing
                or damaged entry, non-finite knots, or a newer format version.
        """
        try:
            archive = np.load(path, allow_pickle=False)
            if not isinstance(archive, np.lib.npyio.NpzFile):
                raise InvalidParameter("a single .npy array, not a saved trajectory")
            with archive as z:
                if "format" not in z or str(z["format"]) != FORMAT:
                    raise InvalidParameter(f"no {FORMAT!r} marker")
                version = int(z["format_version"])
                if version > FLIGHT_VERSION:
                    raise InvalidParameter(f"format version {version}; this monkeybar_pin "
                                           f"reads <= {FLIGHT_VERSION}: upgrade it")
                optional = ("stages", "roles", "robot_options", "flight_root")  # v1: no stages
                missing = [n for n in (*_ARRAYS, *_JSON) if n not in z.files and n not in optional]
                if missing:
                    raise InvalidParameter(f"missing entry {missing[0]!r}")
                kw: dict[str, Any] = {n: z[n] for n in _ARRAYS if n in z.files}
                kw["frames"] = {k[7:]: z[k] for k in z.files if k.startswith("frame__")}
                kw |= {n: json.loads(str(z[n])) for n in _JSON if n in z.files}
                kw |= {"scheme": str(z["scheme"]), "urdf": str(z["urdf"]),
                       "grip_hand": tuple(json.loads(str(z["grip_hand"])))}
            return cls(**kw)
        except KeyError as err:
            reason = f"missing entry {err.args[0]!r}" if err.args else "missing entry"
        except (InvalidParameter, TypeError) as err:
            reason = str(err)
        except (ValueError, OSError, EOFError, zipfile.BadZipFile) as err:
            if isinstance(err, FileNotFoundError):
                raise
            reason = ("not an .npz archive" if "pickled" in str(err) or isinstance(
                err, (EOFError, zipfile.BadZipFile)) else str(err) or type(err).__name__)
        raise InvalidParameter(f"not a valid trajectory file: {str(path)!r} ({reason})")

    def _source_columns(self) -> tuple[tuple[str, ...], tuple[str, ...], NDArray[np.float64],
                                       NDArray[np.float64], NDArray[np.float64]]:
        """Joint names, actuated names, and ``q, v, tau`` in source coordinates.

        See :func:`~monkeybar_pin.ocp.result.trajectory_columns.source_columns`.
        """
        from monkeybar_pin.ocp.result.trajectory_columns import source_columns

        return source_columns(self)

    def csv_header(self) -> list[str]:
        """CSV column names, with units: the source URDF's joints (see :meth:`to_csv`)."""
        joints, actuated = self._source_columns()[:2]
        return (["time [s]", "phase", "grip_hand"] + [f"q_{j} [rad]" for j in joints]
                + [f"v_{j} [rad/s]" for j in joints] + [f"tau_{j} [N m]" for j in actuated])

    def _csv_rows(self) -> Iterator[list[str]]:
        _, _, q, v, tau = self._source_columns()
        for k in range(len(self.time)):
            nums = np.concatenate([q[k], v[k], tau[k]])
            yield ([repr(float(self.time[k])), str(int(self.phase[k])),
                    self.grip_hand[int(self.phase[k])]] + [repr(float(x)) for x in nums])

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write one row per knot (time, phase, grip hand, q, v, tau), atomically.

        Columns are named after the source URDF's joints and hold the source robot's
        coordinates in every phase (the angles of :attr:`q_world`, their rates, and the
        torques of its actuated joints), as ``monkeybar export`` writes them.

        Returns:
            The path written.
        """
        def write(fh: IO[bytes]) -> None:
            text = io.TextIOWrapper(fh, encoding="utf-8", newline="")
            writer = csv.writer(text)
            writer.writerow(self.csv_header())
            for row in self._csv_rows():
                writer.writerow(row)
            text.flush()
            text.detach()

        return atomic_write(path, write)
