"""Derive ``robots/acromonk.urdf`` from the AcroMonk brachiator's published URDF.

AcroMonk (DFKI RIC Underactuated Lab, BSD-3-Clause) is a real two-link brachiator:
a passive hook at the bar, one actuated elbow, 0.314 m arms, bars 0.34 m apart.
Its URDF is a SolidWorks export that Pinocchio cannot read as is (a joint refers to
an undeclared ``world`` link) and whose meshes are not distributed here. This
script rewrites it with yourdfpy, keeping every mass, inertia and joint origin
(it checks that Pinocchio's mass matrix and bias forces are unchanged), and
changes only:

* drops the ``base_weld`` joint to the undeclared ``world`` link (``Base``, the
  frame that carries the bars, becomes the root: the bar gripped by hook 1);
* drops visual and collision geometry (mesh files absent);
* marks the hook joint passive (``effort="0"``; the export gives it 16) and sets the
  elbow torque limit to 3 N m, the limit of AcroMonk's published direct-collocation
  trajectories (``tau_limit`` in their hyperparameter files);
* adds massless frames on the convention of this package (``docs/conventions.md``):
  ``hand1`` on the hook-1 axis, ``shoulder`` on the elbow axis and ``hand2`` at the
  hook-2 grip point, all in the plane of hook 1.

Usage::

    python scripts/derive_acromonk.py path/to/acromonk/acromonk.urdf \
        --trajectory path/to/acromonk/direct_collocation/BF_traj.csv

It writes ``robots/acromonk.urdf`` with the license notice in its header (the BSD-3
text is in ``robots/LICENSE.acromonk``) and, with ``--trajectory``, the rows of
AcroMonk's published back-forward swing at its collocation points to
``tests/data/acromonk_bf_collocation.csv``, which the tests replay on our model.
"""

from __future__ import annotations

import argparse
import io
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import yourdfpy

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "robots" / "acromonk.urdf"
ROWS = REPO / "tests" / "data" / "acromonk_bf_collocation.csv"
GRIP, ELBOW, HOOK2 = "virtul_joint_hook_1", "joint_1", "virtual_joint_hook_2"
ELBOW_LIMIT = 3.0  # [N m], tau_limit of AcroMonk's direct-collocation hyperparameters

HEADER = """<!--
  AcroMonk two-link brachiator, derived for monkeybar_pin by
  scripts/derive_acromonk.py from data/simulation_models/acromonk.urdf of
  github.com/dfki-ric-underactuated-lab/acromonk (snapshot ea0b53d).

  Copyright (c) 2022, DFKI RIC Underactuated Lab. All rights reserved.
  Redistributed under the BSD 3-Clause License; see robots/LICENSE.acromonk for the
  full text, its conditions and disclaimer.

  Changes: the base_weld joint to the undeclared "world" link removed (Base, which
  carries the bars, is the root); visual and collision geometry removed (meshes not
  distributed); hook joint passive (effort 0); elbow torque limit 3 N m; massless
  frames hand1, shoulder, hand2 added. Masses, inertias and joint origins unchanged
  (numbers reformatted; the derivation checks that Pinocchio's mass matrix and bias
  forces are those of the source).
  Plane of motion: world y-z (joint axes along x), gravity -z.
-->
"""


def _frame(urdf: yourdfpy.URDF, name: str, parent: str, xyz: np.ndarray) -> None:
    origin = np.eye(4)
    origin[:3, 3] = xyz
    urdf.robot.links.append(yourdfpy.Link(name=name))
    urdf.robot.joints.append(yourdfpy.Joint(name=f"{name}_fixed", type="fixed", parent=parent,
                                            child=name, origin=origin))


def derive(source_text: str) -> str:
    """The derived URDF text (with its license header) from the source URDF text."""
    # The source joint to "world" refers to a link it never declares; declare it so
    # the file parses, then remove both.
    text = source_text.replace('<robot\n  name="acromonk">',
                               '<robot\n  name="acromonk">\n  <link name="world"/>', 1)
    urdf = yourdfpy.URDF.load(io.BytesIO(text.encode("utf-8")), build_scene_graph=False,
                              build_collision_scene_graph=False, load_meshes=False,
                              load_collision_meshes=False)
    robot = urdf.robot
    robot.joints = [j for j in robot.joints if j.name != "base_weld"]
    robot.links = [link for link in robot.links if link.name != "world"]
    for link in robot.links:
        link.visuals, link.collisions = [], []
    joints = {j.name: j for j in robot.joints}
    joints[GRIP].limit.effort = 0.0
    joints[ELBOW].limit.effort = ELBOW_LIMIT
    # Frames in hook 1's plane (x = 0 of the Base frame): the elbow and hook-2
    # origins sit off that plane along the joint axis (x), which does not move.
    elbow = joints[ELBOW].origin[:3, 3]
    hook2 = joints[HOOK2].origin[:3, 3]
    _frame(urdf, "hand1", joints[GRIP].child, np.zeros(3))
    _frame(urdf, "shoulder", joints[GRIP].child, np.array([0.0, elbow[1], elbow[2]]))
    # Hook 2's frame is its grip point, and lies in that plane (its x offset cancels
    # the elbow's).
    if abs(elbow[0] + hook2[0]) > 1e-9:
        raise RuntimeError("hook 2 is not in the plane of hook 1")
    _frame(urdf, "hand2", joints[HOOK2].child, np.zeros(3))
    tree = ET.fromstring(urdf.write_xml_string())
    ET.indent(tree)
    derived = f'<?xml version="1.0" encoding="utf-8"?>\n{HEADER}{ET.tostring(tree, "unicode")}\n'
    _check_same_dynamics(text, derived)
    return derived


def _check_same_dynamics(source: str, derived: str) -> None:
    """Raise unless both URDFs give Pinocchio the same mass matrix and bias forces."""
    a, b = (pin.buildModelFromXML(t) for t in (source, derived))
    da, db = a.createData(), b.createData()
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, v = rng.uniform(-3, 3, a.nq), rng.uniform(-5, 5, a.nv)
        if not (np.allclose(pin.crba(a, da, q), pin.crba(b, db, q), atol=1e-9)
                and np.allclose(pin.rnea(a, da, q, v, 0 * v), pin.rnea(b, db, q, v, 0 * v),
                                atol=1e-9)):
            raise RuntimeError("the derived URDF changed the dynamics")


def collocation_rows(csv_text: str, knots: int = 20) -> str:
    """The rows of a published 1 kHz trajectory nearest to its collocation points.

    AcroMonk's trajectories are Drake Hermite-Simpson solutions with ``knots``
    equal steps, resampled at 1 kHz: the dynamics hold at the knots and interval
    midpoints, ``t = k h / 2``, and only approximately in between. The rows nearest
    to those times (each within half a sample) are kept, with a comment header.
    """
    lines = csv_text.strip().splitlines()
    header, rows = lines[0], lines[1:]
    times = np.array([float(r.split(",")[0]) for r in rows])
    h = times[-1] / (knots - 1)
    keep = [int(np.argmin(np.abs(times - k * h / 2))) for k in range(2 * knots - 1)]
    note = (f"# AcroMonk BF direct-collocation trajectory (BSD-3-Clause, DFKI RIC Underactuated "
            f"Lab; see robots/LICENSE.acromonk): rows of data/trajectories/direct_collocation/"
            f"BF/BF_traj.csv nearest to t = k h / 2, h = T / {knots - 1}\n")
    return note + header + "\n" + "\n".join(rows[i] for i in keep) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Write ``robots/acromonk.urdf`` (and optionally the test trajectory rows)."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("source", type=Path, help="AcroMonk's acromonk.urdf")
    parser.add_argument("--out", type=Path, default=OUT, help="output URDF")
    parser.add_argument("--trajectory", type=Path, default=None,
                        help="AcroMonk's BF_traj.csv: also write its collocation rows")
    args = parser.parse_args(argv)
    args.out.write_text(derive(args.source.read_text()))
    print(f"wrote {args.out}")
    if args.trajectory is not None:
        ROWS.parent.mkdir(parents=True, exist_ok=True)
        ROWS.write_text(collocation_rows(args.trajectory.read_text()))
        print(f"wrote {ROWS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
