"""The Lagrangian Hessian assembled from reused per-phase pieces."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from monkeybar_pin.ocp.planning.graph import TraverseSpec, build_traverse
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.transcription import hessian as hessian_mod
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import nominal_robot


def _casadi_hessian(nlp: NLP) -> ca.Function:
    prob = nlp.problem()
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", prob["g"].numel())
    hess = ca.triu(ca.hessian(lam_f * prob["f"] + ca.dot(lam_g, prob["g"]), prob["x"])[0])
    return ca.Function("h", [prob["x"], prob["p"], lam_f, lam_g], [hess])


def _at_random_point(nlp: NLP, *fns: ca.Function) -> list[np.ndarray]:
    rng = np.random.default_rng(3)
    b = nlp.bounds()
    x = b["x0"] + 0.05 * rng.standard_normal(b["x0"].size)
    lam = rng.standard_normal(nlp.n_constraints)
    return [np.asarray(ca.DM(fn(x, b["p"], 0.7, lam)).full()) for fn in fns]


@pytest.mark.parametrize("catch", ["rest", "impact"])
def test_assembled_hessian_equals_casadis(catch: str) -> None:
    """On a traverse NLP (phases and catch edges) the assembled Hessian of
    ``lam_f f + lam_g' g`` equals CasADi's Hessian of the whole Lagrangian, entry by
    entry, at a random point; also for a second traverse (another robot variant,
    layout and knot count) whose pieces partly come from the cache."""
    hessian_mod.clear()
    nominal = nominal_robot()
    variant = edit_robot(nominal, masses={"shoulder": 3.1}, arm_lengths={"arm2": 0.9})
    specs = [TraverseSpec(nominal, BarLayout.equal(1.5, 4), catch=catch),
             TraverseSpec(variant, BarLayout.from_spacings([1.3, 1.7], [0.0, 0.2, -0.1]),
                          catch=catch, swing_knots=24, seed=2)]
    for spec in specs:
        nlp = build_traverse(spec)[0]
        assembled = hessian_mod.lagrangian_hessian(nlp)
        assert assembled is not None
        ours, theirs = _at_random_point(nlp, assembled, _casadi_hessian(nlp))
        np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-9 * np.abs(theirs).max())


def test_cached_piece_is_checked_against_the_segment() -> None:
    """A cached piece stored under a segment's key is not used for a segment whose
    expressions differ (the probe check catches the stale key)."""
    hessian_mod.clear()

    def one(scale: float) -> NLP:
        nlp = NLP()
        marks = nlp.marks()
        x = nlp.variable("x", 2)
        nlp.constrain("c", scale * x[0] ** 2 * x[1])
        nlp.minimize(x[0] ** 4)
        nlp.close_segment(("same", "key"), marks)
        return nlp

    for scale in (1.0, 5.0):
        nlp = one(scale)
        hess = hessian_mod.lagrangian_hessian(nlp)
        assert hess is not None
        ours, theirs = _at_random_point(nlp, hess, _casadi_hessian(nlp))
        np.testing.assert_allclose(ours, theirs, rtol=1e-12)


def test_segment_using_outside_symbols_falls_back() -> None:
    """A segment whose expressions use a variable outside it gives no assembled
    Hessian (the caller then uses CasADi's own)."""
    nlp = NLP()
    y = nlp.variable("y", 1)
    marks = nlp.marks()
    x = nlp.variable("x", 1)
    nlp.constrain("c", x * y)
    nlp.close_segment("leaky", marks)
    assert hessian_mod.lagrangian_hessian(nlp) is None


@pytest.mark.parametrize("catch", ["rest", "impact"])
def test_assembled_jacobian_equals_casadis(catch: str) -> None:
    """The constraint Jacobian assembled from per-phase pieces has CasADi's sparsity
    and values on a traverse NLP (phases and catch edges), and ``g`` alongside; on a
    second build of the same structure the pieces come from the cache."""
    hessian_mod.clear()
    spec = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 4), catch=catch)
    for _ in range(2):
        nlp = build_traverse(spec)[0]
        jac = hessian_mod.constraint_jacobian(nlp)
        assert jac is not None
        prob = nlp.problem()
        ref = ca.Function("r", [prob["x"], prob["p"]],
                          [prob["g"], ca.jacobian(prob["g"], prob["x"])])
        b = nlp.bounds()
        x = b["x0"] + 0.05 * np.random.default_rng(5).standard_normal(b["x0"].size)
        ours, theirs = jac(x, b["p"]), ref(x, b["p"])
        assert jac.sparsity_out(1) == ref.sparsity_out(1)
        for a, c in zip(ours, theirs, strict=True):
            np.testing.assert_allclose(ca.DM(a).full(), ca.DM(c).full(), rtol=1e-12, atol=1e-12)
    assert len(hessian_mod._JACOBIANS) == len({s.key for s in nlp.segments})  # reused
