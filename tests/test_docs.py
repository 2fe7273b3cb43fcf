"""The reference documents stay true to the code.

Every field that ``spherikin analyze --json`` prints for a built-in mechanism is named in
``docs/json.md``, and every field of the mechanism file's schema in ``docs/file-format.md``,
each as a code span (`` `name` ``).
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pytest

from spherikin.cli import main
from spherikin.spec import (
    DimensionsSpec,
    InputSpec,
    JointSpec,
    MechanismSpec,
    OutputSpec,
    builtin_names,
)

DOCS = Path(__file__).resolve().parent.parent / "docs"


def code_spans(text: str) -> set[str]:
    """The contents of the inline code spans of a Markdown text."""
    return set(re.findall(r"`([^`\n]+)`", text))


def undocumented(names: Iterable[str], text: str) -> list[str]:
    """The names that appear in no code span of `text`, sorted."""
    spans = code_spans(text)
    return sorted(set(names) - spans)


def json_field_names(data: dict[str, Any]) -> set[str]:
    """Every key of the top level, of ``singularity`` and its ``measures``, of each pole,
    of ``relation`` and its ``poles``, and of each sub-mechanism (with the same inner keys)."""
    names = set(data)
    names |= set(data["singularity"])
    names |= set(data["singularity"]["measures"])
    for pole in data["poles"]:
        names |= set(pole)
    relation = data.get("relation")
    if relation is not None:
        names |= set(relation) | set(relation["poles"])
    for sub in data.get("submechanisms", []):
        names |= set(sub) | set(sub["measures"]) | set(sub["relation"]) | set(sub["relation"]["poles"])
        for pole in sub["poles"]:
            names |= set(pole)
    return names


def analyze_json(name: str, capsys: pytest.CaptureFixture[str]) -> dict[str, Any]:
    capsys.readouterr()
    status = main(["analyze", name, "--json"])
    out = capsys.readouterr().out
    assert status == 0, out
    data = json.loads(out)
    assert isinstance(data, dict)
    return data


def test_the_checker_finds_an_undocumented_name() -> None:
    text = "| `name` | string |\n| `dof` | integer |"
    assert undocumented(["name", "dof", "gruebler_dof"], text) == ["gruebler_dof"]
    assert undocumented(["name", "dof"], text) == []
    # a name in plain text, not in a code span, is not documented
    assert undocumented(["pose"], "the pose of the mechanism") == ["pose"]


@pytest.mark.parametrize("name", builtin_names())
def test_every_json_field_is_documented(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    data = analyze_json(name, capsys)
    text = (DOCS / "json.md").read_text(encoding="utf-8")
    missing = undocumented(json_field_names(data), text)
    assert not missing, f"fields of `analyze {name} --json` not in docs/json.md: {missing}"


def test_the_json_fields_checked_include_every_level(capsys: pytest.CaptureFixture[str]) -> None:
    names = set().union(*(json_field_names(analyze_json(n, capsys)) for n in builtin_names()))
    for expected in ("dof", "instantaneous_dof", "poles", "links", "source", "conditions", "paper_type",
                     "P_oi", "ratio_poles", "8a", "1b", "rank_II", "submechanisms", "locked", "H"):
        assert expected in names


@pytest.mark.parametrize("model", [MechanismSpec, JointSpec, InputSpec, OutputSpec, DimensionsSpec],
                         ids=lambda m: m.__name__)
def test_every_file_field_is_documented(model: Any) -> None:
    text = (DOCS / "file-format.md").read_text(encoding="utf-8")
    missing = undocumented(model.model_fields, text)
    assert not missing, f"fields of {model.__name__} not in docs/file-format.md: {missing}"


def test_the_docs_name_no_file_outside_the_repository() -> None:
    for doc in ("json.md", "file-format.md"):
        text = (DOCS / doc).read_text(encoding="utf-8")
        for name in ("DESIGN.md", "NOTES.md", "../shared"):
            assert name not in text, (doc, name)
