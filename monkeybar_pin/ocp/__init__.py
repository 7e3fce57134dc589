"""Optimal-control stage: phase graph -> NLP -> IPOPT -> verified trajectory.

Three rooms, imports pointing one way (``transcription`` < ``result`` < ``planning``):

- :mod:`~monkeybar_pin.ocp.transcription`: problem specs (``problem``), collocation
  schemes (``schemes``), the NLP container (``nlp``), one DIRCOL phase (``dircol``),
  user and built-in terms, catch edges (``edges``), flight phases and their release and
  catch edges (``flight``, ``flight_edges``), and the solver wrapper (``solve``).
- :mod:`~monkeybar_pin.ocp.result`: the assembled
  :class:`~monkeybar_pin.ocp.result.trajectory.Trajectory`, re-integration on numeric
  Pinocchio (``verify``, ``flight_verify``, ``path_check``) and plan statistics.
- :mod:`~monkeybar_pin.ocp.planning`: bar layouts (``layout``), initial guesses
  (``guess``), scales, the phase graph (``graph``), one phase solved and refined
  (``phase``), the retry ladder, the planner that ties them together, and above it
  handhold fields (``field``) and the route search over them (``route``, with its step
  kinds ``route_steps`` and cached ``primitives``).
"""
