"""The simulated robot of a tracking run: the plant, possibly not the planning model."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.rerooting import rooted_at


@dataclass(frozen=True, eq=False)
class Plant:
    """The simulated robot: possibly not the planning model.

    Attributes:
        robot: The plant in the source rooting (URDF root = the first grip hand).
        damping: Viscous joint damping [N m s/rad] by joint name (kept by rerooting).
    """

    robot: Robot
    damping: Mapping[str, float] = field(default_factory=dict)

    @classmethod
    def of(cls, traj: Trajectory) -> Plant:
        """The exact planning model of ``traj``."""
        return cls(traj.robot())

    def rooted(self, grip_frame: str) -> Robot:
        """The plant rooted at the hand ``grip_frame``.

        Raises:
            InvalidParameter: Neither hand of the plant is called ``grip_frame``.
        """
        return rooted_at(self.robot, grip_frame)
