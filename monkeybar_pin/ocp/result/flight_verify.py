"""Re-integration of flight phases on numeric Pinocchio (free planar root).

Kept apart from :mod:`~monkeybar_pin.ocp.transcription.flight` (the transcription) so that
:mod:`~monkeybar_pin.ocp.result.verify` re-integrates saved flights without the NLP side.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin.ocp.result.path_check import phase_arrays
from monkeybar_pin.ocp.result.reintegrate import reintegrate
from monkeybar_pin.ocp.transcription.schemes import get_scheme
from monkeybar_pin.robot.dynamics import free_actuation, free_root_model, next_link
from monkeybar_pin.robot.model import Robot


def reintegrate_flight(robot: Robot, scheme: str, q: ArrayLike, v: ArrayLike, tau: ArrayLike,
                       h: ArrayLike, tau_mid: ArrayLike | None = None, samples: int = 0,
                       rtol: float = 1e-10, atol: float = 1e-10,
                       ) -> tuple[list[float], list[NDArray[np.float64]]]:
    """Integrate each interval of a flight from its knot on numeric Pinocchio.

    ``pinocchio.aba`` on :func:`~monkeybar_pin.robot.dynamics.free_root_model` with the
    planned torques (the scheme's own interpolant), by the adaptive Dormand-Prince
    5(4) pair (:func:`~monkeybar_pin.ocp.result.reintegrate.reintegrate`).

    Args:
        robot: The robot rooted at the released hand.
        scheme: Collocation scheme name.
        q: Free-root knot configurations, N x (nq + 2).
        v: Free-root knot velocities, N x (nv + 2).
        tau: Knot torques, N x nu [N m].
        h: Steps, N - 1 [s].
        tau_mid: Midpoint torques or ``None``.
        samples: States kept per interval besides its start (0: none).
        rtol: Relative tolerance of the integrator.
        atol: Absolute tolerance of the integrator.

    Returns:
        The per-interval max-norm state errors at the interval ends, and (with
        ``samples``) the sampled states ``(t, x)`` of every interval, stacked.
    """
    q, v, tau, h, um = phase_arrays(q, v, tau, h, tau_mid)
    x = np.hstack([q, v])
    run = reintegrate(free_root_model(robot), free_actuation(robot), get_scheme(scheme), x, tau,
                      h, um, rtol, atol, dense=samples > 0)
    kept = []
    if run.state is not None:
        starts = np.concatenate([[0.0], np.cumsum(h)])
        for k in range(len(h)):
            s = np.linspace(0.0, h[k], samples + 1)
            kept.append(np.hstack([(starts[k] + s)[:, None], run.state(k, s)]))
    return run.errors(x), kept


def centre_of_mass(robot: Robot, qf: ArrayLike) -> NDArray[np.float64]:
    """Centre of mass in plane coordinates [m] at free-root configurations ``qf`` (N x nq+2)."""
    model = free_root_model(robot)
    data = model.createData()
    out = []
    for row in np.atleast_2d(np.asarray(qf, dtype=float)):
        c = pin.centerOfMass(model, data, row)
        out.append([c @ robot.plane.horizontal, c @ robot.plane.vertical])
    return np.array(out)


def free_hand_xz(robot: Robot, qf: ArrayLike, frame: str | None = None) -> NDArray[np.float64]:
    """Plane position (x, z) [m] of ``frame`` (default: the free hand) at free-root ``qf``."""
    model = free_root_model(robot)
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.asarray(qf, dtype=float))
    p = data.oMf[model.getFrameId(frame or robot.free_hand_frame)].translation
    return np.array([p @ robot.plane.horizontal, p @ robot.plane.vertical])


def grip_forces(robot: Robot, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
    """Arm tension at the grip [N] of a gripped motion, by numeric Pinocchio (RNEA).

    With the gripping hand held at the free-root origin, the bar's force on the hand
    is the root rows of ``rnea(q_f, v_f, a_f)`` (``q_f = [0, 0, q]``, ``v_f = [0, 0, v]``,
    ``a_f = [0, 0, a]``); the tension is its component along the first link, from the
    next chain joint to the hand. Positive: the hand pulls on the bar.

    Args:
        robot: The gripping robot (fixed root).
        q: Joint angles, N x nq [rad].
        v: Joint velocities, N x nv [rad/s].
        a: Joint accelerations, N x nv [rad/s^2].
    """
    model = free_root_model(robot)
    data = model.createData()
    nxt = model.getFrameId(next_link(robot))
    out = []
    for qk, vk, ak in zip(*(np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, v, a)),
                          strict=True):
        qf, vf, af = (np.concatenate([[0.0, 0.0], x]) for x in (qk, vk, ak))
        force = pin.rnea(model, data, qf, vf, af)[:2]
        pin.framesForwardKinematics(model, data, qf)
        p = data.oMf[nxt].translation
        d = -np.array([p @ robot.plane.horizontal, p @ robot.plane.vertical])
        out.append(float(force @ d / np.linalg.norm(d)))
    return np.array(out)
