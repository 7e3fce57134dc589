"""Tracking stage: a planned trajectory followed in a hybrid simulation.

``simulate`` integrates the plant with catch events (``noise`` draws its seeded torque
and sensing noise, ``results`` holds what it returns), ``tvlqr`` stabilises each phase,
``perturb`` draws seeded plant perturbations and scores a controller, ``plots``
draws the tracking results (matplotlib, imported only here).
"""
