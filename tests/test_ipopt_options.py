"""IPOPT options are checked against the option list of the IPOPT that CasADi loads."""

from __future__ import annotations

import math

import pytest

from monkeybar_pin import InvalidParameter, SolverOptions
from monkeybar_pin.ocp.transcription.ipopt_options import ipopt_options, parse_documentation

DOXYGEN = r"""
\anchor OPT_tol
<strong>tol</strong>: Desired convergence tolerance (relative).
<blockquote>
 The valid range for this real option is 0 < tol and its default value is 10<sup>-08</sup>.
</blockquote>

\anchor OPT_print_level
<strong>print_level</strong>: Output verbosity level.
<blockquote>
 The valid range for this integer option is 0 &le; print_level &le; 12 and its default
 value is 5.
</blockquote>

\anchor OPT_mu_strategy
<strong>mu_strategy</strong>: Update strategy for barrier parameter.
<blockquote>
 Determines ... The default value for this string option is "monotone".

Possible values:
 - monotone: use the monotone (Fiacco-McCormick) strategy
 - adaptive: use the adaptive update strategy
</blockquote>

\anchor OPT_output_file
<strong>output_file</strong>: File name of desired output file.
<blockquote>
 The default value for this string option is "".

Possible values:
 - *: Any acceptable standard file name
</blockquote>

\anchor OPT_obj_scaling_factor
<strong>obj_scaling_factor</strong>: Scaling factor for the objective function.
<blockquote>
 The valid range for this real option is unrestricted and its default value is 1.
</blockquote>
"""


def test_parse_documentation() -> None:
    """Names, kinds, ranges (strict or not) and string values are read from IPOPT's text."""
    opts = parse_documentation(DOXYGEN)
    assert set(opts) == {"tol", "print_level", "mu_strategy", "output_file",
                         "obj_scaling_factor"}
    assert (opts["tol"].kind, opts["tol"].lower, opts["tol"].lower_strict,
            opts["tol"].upper) == ("real", 0.0, True, math.inf)
    assert (opts["print_level"].kind, opts["print_level"].lower, opts["print_level"].upper,
            opts["print_level"].upper_strict) == ("integer", 0.0, 12.0, False)
    assert opts["mu_strategy"].values == ("monotone", "adaptive")
    assert opts["output_file"].values == ()  # any text
    assert opts["obj_scaling_factor"].lower == -math.inf


def test_installed_ipopt_list() -> None:
    """The installed IPOPT documents a few hundred options, ours among them."""
    opts = ipopt_options()
    assert len(opts) > 200
    for name in ("max_iter", "tol", "print_level", "mu_strategy", "hessian_approximation",
                 "warm_start_init_point", "bound_relax_factor", "sb"):
        assert name in opts
    assert opts["max_iter"].kind == "integer" and opts["tol"].kind == "real"


@pytest.mark.parametrize("ipopt,message", [
    ({"foo": 1}, "SolverOptions.ipopt: unknown IPOPT option 'foo'"),
    ({"max_iterr": 5}, "unknown IPOPT option 'max_iterr'; did you mean 'max_iter'"),
    ({"print_level": 99}, "IPOPT option 'print_level' must be an integer with "
                          "0 <= print_level <= 12, got int 99"),
    ({"tol": 0.0}, "IPOPT option 'tol' must be a number with 0 < tol, got float 0.0"),
    ({"tol": "1e-8"}, "IPOPT option 'tol' must be a number"),
    ({"max_iter": 3.0}, "IPOPT option 'max_iter' must be an integer"),
    ({"mu_strategy": True}, "IPOPT option 'mu_strategy' must be one of 'monotone', 'adaptive'"),
    ({"linear_solver": "ma99"}, "IPOPT option 'linear_solver' must be one of"),
    ({"acceptable_tol": float("nan")}, "got float nan"),
])
def test_bad_options_fail_at_construction(ipopt: dict, message: str) -> None:
    """A bad [solver.ipopt] entry fails when SolverOptions is built, naming the option."""
    with pytest.raises(InvalidParameter) as err:
        SolverOptions(ipopt=ipopt)
    assert message in str(err.value)


def test_good_options_pass_through() -> None:
    """Valid options reach nlpsol; an int for a real option becomes a float (IPOPT is strict)."""
    opts = SolverOptions(ipopt={"tol": 1, "mu_strategy": "monotone", "acceptable_iter": 5,
                                "output_file": "ipopt.log"})
    ipopt = opts.nlpsol_options()["ipopt"]
    assert ipopt["tol"] == 1.0 and isinstance(ipopt["tol"], float)
    assert ipopt["mu_strategy"] == "monotone" and ipopt["acceptable_iter"] == 5
    with pytest.raises(InvalidParameter, match="must be a table"):
        SolverOptions(ipopt=[("tol", 1e-6)])  # type: ignore[arg-type]
