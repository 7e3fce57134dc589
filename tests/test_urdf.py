"""URDF values: every number is read, finite and physical, or the file is refused."""

from __future__ import annotations

from pathlib import Path

import pytest

from monkeybar_pin import InvalidParameter, load_robot
from monkeybar_pin.errors import MalformedURDF
from monkeybar_pin.robot.urdf import parse_urdf

URDF = (Path(__file__).resolve().parents[1] / "robots" / "brachiator.urdf").read_text()


@pytest.mark.parametrize("old,new,message", [
    ('<mass value="1"/>', '<mass value="nan"/>', "link 'hand1' <mass>: value='nan' is not a "
                                                 "finite number"),
    ('<mass value="1"/>', '<mass value="-inf"/>', "value='-inf' is not a finite number"),
    ('ixx="0.2"', 'ixx="abc"', "link 'arm1' <inertia>: ixx='abc' is not a number"),
    ('<limit effort="25"', '<limit effort="abc"', "joint 'shoulder_joint' <limit>: "
                                                  "effort='abc' is not a number"),
    ('<limit effort="25"', '<limit effort="-3"', "effort=-3 N m is negative"),
    ('velocity="30" lower="-31.4"', 'velocity="fast" lower="-31.4"', "velocity='fast'"),
    ('<origin xyz="0 0 -0.5" rpy="0 0 0"/>\n      <mass', '<origin xyz="0 0 x" rpy="0 0 0"/>'
     '\n      <mass', "link 'arm1' <inertial> origin xyz: cannot read numbers"),
])
def test_bad_numbers_are_malformed(old: str, new: str, message: str) -> None:
    """Non-numeric and non-finite attributes raise MalformedURDF naming the element."""
    assert old in URDF
    with pytest.raises(MalformedURDF) as err:
        parse_urdf(URDF.replace(old, new, 1))
    assert message in str(err.value)


def test_nan_mass_is_not_planned_as_another_robot() -> None:
    """A NaN mass is refused before Pinocchio could drop it and model a different robot."""
    with pytest.raises(MalformedURDF, match="not a finite number"):
        load_robot(URDF.replace('<mass value="1"/>', '<mass value="nan"/>', 1))


def test_binary_file_and_wrong_source_type(tmp_path: Path) -> None:
    """A binary file is MalformedURDF, a non-path source is InvalidParameter."""
    binary = tmp_path / "robot.urdf"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)))
    with pytest.raises(MalformedURDF, match="is not a URDF text file"):
        load_robot(binary)
    with pytest.raises(InvalidParameter, match="a URDF source must be a path or URDF text "
                                               r"\(str\), got int 42"):
        load_robot(42)  # type: ignore[arg-type]
