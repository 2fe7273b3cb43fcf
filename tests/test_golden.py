"""The outputs of ``analyze --json`` stay what they were before the engine's reshaping.

``tests/data/golden/analyze.json`` holds, for every built-in and every mechanism file in
``tests/data``, the JSON of ``analyze --json`` at the file's pose and at one solved pose
(every input turned), as written before the internals were reorganised. Every number must
agree to 1e-12 and everything else exactly, except the dof fields, whose meaning changed
on purpose: ``dof`` is now the mobility (the former ``gruebler_dof``, dropped), and
``instantaneous_dof`` is the rank figure (the former ``dof``). Keys added to the top level
since (``ADDED``) are allowed; every key of before must still be there and agree.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from compare import same_json
from spherikin.cli import main
from spherikin.spec import builtin_names

DATA = Path(__file__).parent / "data"
GOLDEN = json.loads((DATA / "golden" / "analyze.json").read_text())
TOL = 1e-12
#: Top-level keys added to ``analyze --json`` since the golden data was written.
ADDED = frozenset({"grashof", "angles", "output_angle", "transmission"})


def _compare(new: Any, old: Any, where: str) -> None:
    same_json(new, old, where, TOL)


def test_golden_covers_every_builtin_and_data_file() -> None:
    names = {case.split("@")[0] for case in GOLDEN}
    assert set(builtin_names()) <= names
    assert {p.stem for p in DATA.glob("*.yaml")} <= names


@pytest.mark.parametrize("case", sorted(GOLDEN))
def test_analyze_json_unchanged(case: str, capsys: pytest.CaptureFixture[str]) -> None:
    entry = GOLDEN[case]
    argv = [a.replace("{data}", str(DATA)) for a in entry["argv"]]
    assert main(argv) == 0
    new = json.loads(capsys.readouterr().out)
    old = dict(entry["json"])
    assert new.pop("dof") == old.pop("gruebler_dof")
    assert new.pop("instantaneous_dof") == old.pop("dof")
    added = set(new) - set(old)
    assert added <= ADDED, f"{case}: keys {sorted(added - ADDED)} are new"
    for key in added:
        del new[key]
    _compare(new, old, case)
