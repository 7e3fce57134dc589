"""Planning: layouts, guesses, scales, the phase graph, retries, routes and the planner.

May import :mod:`~monkeybar_pin.ocp.transcription` and :mod:`~monkeybar_pin.ocp.result`.
"""
