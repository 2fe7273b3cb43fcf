"""The paving's progress: the shares of the box's volume reported as boxes are decided
grow to the whole box, and equal the volumes of the boxes the certificate lists (an
independent sum over its free, singular, undecided and unassembled boxes)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

pytest.importorskip("flint")

import spherikin
from spherikin.certify import certify
from spherikin.cli import main
from spherikin.families import agile_eye


def _volume(boxes: list[list[tuple[float, float]]] | list[tuple[tuple[float, float], ...]]) -> float:
    return float(sum(np.prod([hi - lo for lo, hi in b]) for b in boxes))


def _run(mech: object, box: dict[str, tuple[float, float]], **kw: object) -> tuple[object, list[tuple[str, float]]]:
    said: list[tuple[str, float]] = []
    cert = certify(mech, box, progress=lambda stage, share: said.append((stage, share)), **kw)  # type: ignore[arg-type]
    return cert, said


@pytest.mark.parametrize("case", ["four-bar", "5r, two processes", "agile eye"])
def test_the_shares_grow_to_the_whole_box(case: str) -> None:
    if case == "four-bar":
        mech, box, kw = spherikin.load_mechanism("four-bar"), {"A": (-180.0, 180.0)}, {"types": ("I",)}
    elif case == "5r, two processes":
        mech, box, kw = spherikin.load_mechanism("5r"), {"A1": (-40.0, 40.0), "A2": (-40.0, 40.0)}, {"jobs": 2}
    else:
        mech = spherikin.mechanism_from_dict(agile_eye())
        box, kw = {"A1": (-12.0, 12.0), "A2": (-4.0, 4.0), "A3": (-4.0, 4.0)}, {}
    cert, said = _run(mech, box, **kw)
    paving = [s for stage, s in said if stage == "paving"]
    assert paving and all(b >= a for a, b in itertools.pairwise(paving))
    assert paving[-1] == pytest.approx(1.0, abs=1e-12)
    listed = (_volume(cert.free) + _volume([b for b, _ in cert.singular]) + _volume(cert.undecided)
              + _volume(cert.unassembled))
    assert listed == pytest.approx(math.prod(hi - lo for lo, hi in box.values()), rel=1e-12)
    witnesses = [s for stage, s in said if stage == "witnesses"]
    # one report per lot of 64 open boxes searched (the undecided include, without a closed
    # form, proved boxes never joined to the branch, which are not searched)
    assert len(witnesses) >= math.ceil(len(cert.singular) / 64)
    assert len(witnesses) <= math.ceil((len(cert.singular) + len(cert.undecided)) / 64)
    assert all(0.0 <= s < 1.0 for s in witnesses)


def test_the_command_line_runs_with_and_without_bars(capsys: pytest.CaptureFixture[str]) -> None:
    outs = []
    for extra in ([], ["--no-progress"]):
        assert main(["certify", "four-bar", "--input", "A=-90:90", *extra, "--json"]) == 0
        data = __import__("json").loads(capsys.readouterr().out)
        data.pop("seconds")
        outs.append(data)
    assert outs[0] == outs[1]


def test_the_api_passes_the_progress_on() -> None:
    said: list[tuple[str, float]] = []
    cert = spherikin.certify(spherikin.load_mechanism("four-bar"), {"A": (-90.0, 90.0)}, degrees=True,
                             progress=lambda stage, share: said.append((stage, share)))
    assert cert.verdict == "free" and said[-1] == ("paving", pytest.approx(1.0))
