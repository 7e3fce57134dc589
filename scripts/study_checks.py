"""The claims a study's report states, checked against its results.

Each study script that writes a report in ``docs/`` takes ``--check``: it builds its
:class:`Claim` list from the results it just computed (or read back), prints every
claim with its verdict and exits 1 when one no longer holds. The report names the
command (:func:`guard_line`), and a quick variant runs in ``tests/test_scripts.py``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Claim:
    """One stated claim and whether the results bear it out.

    Attributes:
        text: The claim as the report states it, with the measured numbers.
        holds: Whether it holds.
    """

    text: str
    holds: bool


def verdict(claims: Sequence[Claim], say: Callable[[str], None] = print) -> int:
    """Print each claim with its verdict; the exit code of ``--check``.

    Args:
        claims: The claims of one report.
        say: Where the lines go.

    Returns:
        0 when every claim holds, 1 when one does not or none was stated (a check
        with nothing to check would pass whatever the results).
    """
    if not claims:
        say("check: no claim to check")
        return 1
    for c in claims:
        say(f"{'holds' if c.holds else 'DOES NOT HOLD'}: {c.text}")
    failed = sum(not c.holds for c in claims)
    say(f"check: {len(claims) - failed} of {len(claims)} claims hold")
    return 1 if failed else 0


def guard_line(command: str, quick: str | None = None) -> str:
    """The line of a generated report that names the check guarding its claims.

    Args:
        command: The check of the report's own results.
        quick: The quick variant (run by the test suite), if another command.
    """
    line = (f"Its stated claims are checked by `{command}`, which exits 1 when one no "
            "longer holds")
    return line + (f"; a quick variant by `{quick}`." if quick else ".")


def count_claim(what: str, good: int, total: int) -> Claim:
    """``good`` of ``total`` ``what``: holds when all of them (and at least one) are."""
    return Claim(f"{what}: {good} of {total}", total > 0 and good == total)
