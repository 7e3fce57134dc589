"""Tracking stage: a planned trajectory followed in a hybrid simulation.

``simulate`` integrates the plant with catch events, ``tvlqr`` stabilises each phase,
``perturb`` draws seeded plant perturbations and scores a controller, ``plots``
draws the tracking results (matplotlib, imported only here).
"""
