"""Re-rooting by editing the XML gives the robot the former yourdfpy version gave."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from reroot_oracle import reroot_text_yourdfpy
from urdf_builders import serial_chain

from monkeybar_pin.robot.model import (
    Robot,
    acromonk_robot,
    load_robot,
    nominal_robot,
    ricmonk_robot,
)
from monkeybar_pin.robot.rerooting import RootSwap, _reroot_text, _rpy, reroot
from monkeybar_pin.robot.urdf import rpy_matrix

DOUBLE_PENDULUM = ("share/example-robot-data/robots/double_pendulum_description/urdf/"
                   "double_pendulum.urdf")


def _robots() -> dict[str, Robot]:
    from pathlib import Path

    dp = Path(pin.__file__).parents[4] / DOUBLE_PENDULUM
    with pytest.warns(UserWarning):
        pendulum = load_robot(dp, actuated=("joint2",))
    return {"nominal": nominal_robot(), "acromonk": acromonk_robot(),
            "ricmonk": ricmonk_robot(), "chain3": load_robot(serial_chain(3, 0.4)),
            "chain4": load_robot(serial_chain(4, 0.3)), "double_pendulum": pendulum}


@pytest.fixture(scope="module")
def robots() -> dict[str, Robot]:
    return _robots()


def _load(robot: Robot, text: str, new_free: str) -> Robot:
    limits = dict(zip(robot.actuated_joints, map(float, robot.torque_limits), strict=True))
    return load_robot(text, grip_joint=robot.grip_joint, grip_frame=robot.free_hand_frame,
                      free_hand_frame=new_free, actuated=robot.actuated_joints,
                      torque_limits=limits)


def _same_model(a: pin.Model, b: pin.Model) -> None:
    assert list(a.names) == list(b.names)
    for i in range(1, a.njoints):
        np.testing.assert_allclose(a.jointPlacements[i].homogeneous,
                                   b.jointPlacements[i].homogeneous, atol=1e-12)
        ia, ib = a.inertias[i], b.inertias[i]
        assert ia.mass == pytest.approx(ib.mass, abs=1e-12)
        np.testing.assert_allclose(ia.lever, ib.lever, atol=1e-12)
        np.testing.assert_allclose(ia.inertia, ib.inertia, atol=1e-12)
    np.testing.assert_allclose(a.lowerPositionLimit, b.lowerPositionLimit)
    np.testing.assert_allclose(a.upperPositionLimit, b.upperPositionLimit)
    fa = {f.name: f for f in a.frames}
    fb = {f.name: f for f in b.frames}
    assert set(fa) == set(fb)
    for name, f in fa.items():
        assert f.parentJoint == fb[name].parentJoint
        np.testing.assert_allclose(f.placement.homogeneous, fb[name].placement.homogeneous,
                                   atol=1e-12)


def _visual_origins(text: str) -> dict[str, list[np.ndarray]]:
    out = {}
    for link in ET.fromstring(text).findall("link"):
        poses = []
        for part in link.findall("visual") + link.findall("collision"):
            o = part.find("origin")
            pose = np.eye(4)
            if o is not None:
                pose[:3, :3] = rpy_matrix(np.array([float(v) for v in
                                                    (o.get("rpy") or "0 0 0").split()]))
                pose[:3, 3] = [float(v) for v in (o.get("xyz") or "0 0 0").split()]
            poses.append(pose)
        out[link.get("name")] = poses
    return out


@pytest.mark.parametrize("name", ["nominal", "acromonk", "ricmonk", "chain3", "chain4",
                                  "double_pendulum"])
def test_same_robot_as_yourdfpy(robots, name: str) -> None:
    robot = robots[name]
    args = (robot.urdf, robot.grip_joint, robot.grip_frame, robot.free_hand_frame)
    text, free = _reroot_text(*args)
    old_text, old_free = reroot_text_yourdfpy(*args)
    assert free == old_free
    new, old = _load(robot, text, free), _load(robot, old_text, old_free)
    _same_model(new.model, old.model)
    new_vis, old_vis = _visual_origins(text), _visual_origins(old_text)
    assert new_vis.keys() == old_vis.keys()
    for link, poses in new_vis.items():
        for p, q in zip(poses, old_vis[link], strict=True):
            np.testing.assert_allclose(p, q, atol=1e-12)
    # the swap identified between the two rootings is exact (chain points checked)
    RootSwap.between(robot, new)
    assert reroot(robot).urdf == text


def test_rpy_round_trip() -> None:
    rng = np.random.default_rng(0)
    angles = [*rng.uniform(-np.pi, np.pi, (20, 3)), [0.3, np.pi / 2, -0.2],
              [0.1, -np.pi / 2, 0.4]]
    for rpy in angles:
        R = rpy_matrix(np.asarray(rpy))
        np.testing.assert_allclose(rpy_matrix(_rpy(R)), R, atol=1e-12)


def test_rerooting_imports_no_urdf_library() -> None:
    code = ("import sys; from monkeybar_pin.robot.model import nominal_robot; "
            "from monkeybar_pin.robot.rerooting import reroot; reroot(nominal_robot()); "
            "print(sorted(m for m in ('yourdfpy', 'trimesh') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"
