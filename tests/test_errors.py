"""Library errors carry structured fields and speak the library's words.

Each call below is a bad argument through the public modules; the error must be an
:class:`InputError` whose ``argument`` names the Python argument, whose message names no
command-line flag, and which the command line turns into the flag's words.
"""

from __future__ import annotations

import math
import pickle

import pytest

import spherikin
from spherikin import families
from spherikin.analysis import check_tol
from spherikin.backends import use_compiled
from spherikin.cli._app import flag_message
from spherikin.designs import parse_parameter
from spherikin.errors import InputError
from spherikin.plot import check_view
from spherikin.sweeps import Poser

FOUR_BAR = spherikin.load_mechanism("four-bar")
ARCS = {"ground": math.radians(60), "crank": math.radians(20), "coupler": math.radians(70),
        "rocker": math.radians(50), "input_angle": math.radians(90)}

CASES = [
    ("branch", lambda: Poser(FOUR_BAR, branch=7), "--branch"),
    ("parameters", lambda: parse_parameter("B.bogus=1:2:3", FOUR_BAR), "--param 'B.bogus=1:2:3'"),
    ("crank", lambda: families.four_bar(**{**ARCS, "crank": math.radians(200)}), "--crank"),
    ("view", lambda: check_view("top"), "--view 'top'"),
    ("tol", lambda: check_tol(-1.0), "--tol"),
    ("engine", lambda: use_compiled(FOUR_BAR, 1, "gpu"), "--engine"),
    ("ranges", lambda: spherikin.map(FOUR_BAR, {"A": (0, 1, 1)}), "--input"),
]


@pytest.mark.parametrize("argument, call, flag", CASES, ids=[c[0] for c in CASES])
def test_errors_name_the_argument_not_the_flag(argument, call, flag) -> None:
    with pytest.raises(InputError) as info:
        call()
    err = info.value
    assert err.argument == argument
    assert "--" not in str(err), str(err)
    assert flag_message(err).startswith(flag + ":"), flag_message(err)
    again = pickle.loads(pickle.dumps(err))  # from a worker process, the same error
    assert (type(again), again.argument, again.key, again.value, str(again)) == \
        (type(err), err.argument, err.key, err.value, str(err))
