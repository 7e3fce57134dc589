"""Tracking stage: a planned trajectory followed in a hybrid simulation.

``simulate`` integrates the plant with catch events (``noise`` draws its seeded torque
and sensing noise, ``results`` holds what it returns), ``tvlqr`` stabilises each phase,
``perturb`` draws seeded plant perturbations and scores a controller, ``plots``
draws the tracking results (matplotlib, imported only here), ``mpc`` re-plans the
current swing around TVLQR, ``export`` writes a plan at a fixed rate for a real robot.
"""

from monkeybar_pin.tracking.mpc import MPCController, MPCOptions

__all__ = ["MPCController", "MPCOptions"]
