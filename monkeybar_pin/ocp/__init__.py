"""Optimal-control stage: phase graph -> NLP -> IPOPT -> verified trajectory.

Problem specs (``problem``, ``layout``), collocation schemes (``schemes``), the NLP
container (``nlp``), one DIRCOL phase (``dircol``, ``phase``), initial guesses
(``guess``), catch edges (``edges``), the phase graph (``graph``), the solver
wrapper (``solve``), re-integration (``verify``), and the planner that ties them
together and assembles the :class:`~monkeybar_pin.ocp.trajectory.Trajectory`.
Above the chain planner, handhold fields (``field``) and the route search over
them (``route``, with its step kinds ``route_steps`` and cached ``primitives``).
"""
