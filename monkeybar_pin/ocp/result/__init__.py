"""Results: trajectories, their re-integration on numeric Pinocchio, and plan statistics.

May import :mod:`~monkeybar_pin.ocp.transcription`; never the planning room.
"""
