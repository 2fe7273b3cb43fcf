"""What the command line prints: help without forced line breaks, tables with every number
in full (at 80 columns, on a narrow terminal, piped), ``--out -``, the sweep summary's
labels, and progress that counts samples, designs and poses.

The numbers a table prints are checked against the command's own ``--json`` values; the
located singular poses against the closed-form four-bar (``test_sweep``).
"""

from __future__ import annotations

import csv
import inspect
import io
import json
import math
import re
import subprocess
import sys
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rich.console import Console
from rich.table import Table

from spherikin import designs as dz
from spherikin import families
from spherikin import sweeps as sw
from spherikin.cli import _app, _output, _progress, analyze, main, plot, position, sweep
from spherikin.spec import load_mechanism
from test_sweep import four_bar_dead_centres

deg = math.radians


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    status = main(list(args))
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture
def terminal(monkeypatch: pytest.MonkeyPatch):  # type: ignore[no-untyped-def]
    """Make the command line print to a terminal of a given width; returns its text."""
    def make(width: int) -> io.StringIO:
        buf = io.StringIO()
        con = Console(file=buf, force_terminal=True, width=width, color_system=None, emoji=False)
        for module in (_app, analyze, position, sweep, plot):
            monkeypatch.setattr(module, "console", con)
        return buf
    return make


# ---------------------------------------------------------------------- help
def _joined(text: str) -> str:
    return " ".join(text.split())


def _listing(typer_app: Any) -> dict[str, str]:
    """Name to first paragraph (whitespace joined) of each command and group listed in the
    help of `typer_app`."""
    out = {}
    for info in typer_app.registered_commands:
        if not info.hidden:
            out[info.name] = _joined((inspect.getdoc(info.callback) or "").split("\n\n")[0])
    for group in typer_app.registered_groups:
        out[group.name] = _joined((group.help or group.typer_instance.info.help).split("\n\n")[0])
    return out


def _new_app() -> Any:
    return next(g.typer_instance for g in _app.app.registered_groups if g.name == "new")


LISTINGS = {"spherikin": ([], lambda: _app.app), "spherikin new": (["new"], _new_app)}


def _panel(text: str, title: str) -> list[str]:
    lines = text.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("╭─ " + title))
    end = next(i for i in range(start, len(lines)) if lines[i].startswith("╰"))
    return lines[start + 1:end]


def _cells(rows: list[str]) -> tuple[dict[str, list[str]], int]:
    """The lines of each command's help in a Commands panel, and where the help starts."""
    start = re.match(r"│ \S+\s+", rows[0]).end()  # type: ignore[union-attr]
    cells: dict[str, list[str]] = {}
    name = ""
    for row in rows:
        if row[2] != " ":
            name = row[2:start].strip()
            cells[name] = []
        cells[name].append(row[start:-1].rstrip())
    return cells, start


@pytest.mark.parametrize("which", list(LISTINGS))
def test_the_list_of_commands_has_no_forced_line_break(capsys: pytest.CaptureFixture[str],
                                                       monkeypatch: pytest.MonkeyPatch, which: str) -> None:
    argv, typer_app = LISTINGS[which]
    monkeypatch.setenv("COLUMNS", "1000")
    status, out, _ = _run(capsys, *argv, "--help")
    assert status == 0
    cells, _ = _cells(_panel(out, "Commands"))
    expected = _listing(typer_app())
    assert set(cells) == set(expected)
    for name, lines in cells.items():
        assert len(lines) == 1, f"{name}'s help continues on a second line at 1000 columns"
        assert _joined(lines[0]) == expected[name]


@pytest.mark.parametrize("columns", [80, 200])
@pytest.mark.parametrize("which", list(LISTINGS))
def test_the_list_of_commands_wraps_only_where_the_width_ends(capsys: pytest.CaptureFixture[str],
                                                              monkeypatch: pytest.MonkeyPatch, columns: int,
                                                              which: str) -> None:
    """Each wrapped line is full: the next line's first word would not have fitted on it."""
    argv, typer_app = LISTINGS[which]
    monkeypatch.setenv("COLUMNS", str(columns))
    status, out, _ = _run(capsys, *argv, "--help")
    assert status == 0
    rows = _panel(out, "Commands")
    cells, start = _cells(rows)
    room = len(rows[0]) - start - 2  # the text's width: the right padding and border
    expected = _listing(typer_app())
    assert set(cells) == set(expected)
    for name, lines in cells.items():
        assert _joined(" ".join(lines)) == expected[name], name
        for line, nxt in pairwise(lines):
            assert len(line) + 1 + len(nxt.split()[0]) > room, f"{name}: {line!r} breaks before it is full"


def _every_command() -> list[list[str]]:
    out = [[n] for n, _ in _listing(_app.app).items()]
    return out + [["new", n] for n in _listing(_new_app())]


@pytest.mark.parametrize("argv", _every_command(), ids=" ".join)
def test_each_command_help_has_no_forced_line_break(capsys: pytest.CaptureFixture[str],
                                                    monkeypatch: pytest.MonkeyPatch, argv: list[str]) -> None:
    monkeypatch.setenv("COLUMNS", "1000")
    status, out, _ = _run(capsys, *argv, "--help")
    assert status == 0
    lines = out.splitlines()
    usage = next(i for i, ln in enumerate(lines) if "Usage:" in ln)
    panel = next(i for i, ln in enumerate(lines) if ln.startswith("╭"))
    description = [ln.strip() for ln in lines[usage + 1:panel] if ln.strip()]
    assert description, argv
    assert all(not ln.startswith("│") for ln in description)
    first = (_listing(_new_app()) if argv[0] == "new" and len(argv) == 2 else _listing(_app.app))[argv[-1]]
    assert description[0] == first, "the first paragraph is one line at 1000 columns"
    for title in ("Arguments", "Options"):
        if f"╭─ {title}" in out:
            for row in _panel(out, title):
                assert not re.match(r"^│\s{12,}\S", row), f"{argv} {title}: a continued line {row.strip()!r}"


# ---------------------------------------------------------------------- tables
def test_print_table_keeps_every_cell(monkeypatch: pytest.MonkeyPatch) -> None:
    numbers = ["0.123456789012345", "-98765.4321098765", "1.5e-300"]
    table = Table(title="numbers", caption="[italic]a caption[/italic]")
    table.add_column("name")
    table.add_column("value", justify="right")
    for k, v in enumerate(numbers):
        table.add_row(f"[bold]n{k}[/bold]", v)
    # a narrow terminal: plain, tab-separated, unstyled, whole
    buf = io.StringIO()
    _output.print_table(table, Console(file=buf, force_terminal=True, width=20, color_system=None))
    assert buf.getvalue().splitlines()[:6] == ["numbers", "name\tvalue", *(f"n{k}\t{v}" for k, v in enumerate(numbers)),
                                               "a caption"]
    # a terminal wide enough: the rich table
    buf = io.StringIO()
    _output.print_table(table, Console(file=buf, force_terminal=True, width=100, color_system=None))
    assert "┃ name ┃" in buf.getvalue() and all(v in buf.getvalue() for v in numbers)
    assert max(map(len, buf.getvalue().splitlines())) <= 100
    # not a terminal (a pipe), 20 columns: the rich table at its own width
    buf = io.StringIO()
    _output.print_table(table, Console(file=buf, width=20))
    assert "┃ name ┃" in buf.getvalue() and all(v in buf.getvalue() for v in numbers)
    assert "…" not in buf.getvalue()


def _vec(v: list[float]) -> str:
    return "(" + ", ".join(f"{c:+.4f}" for c in v) + ")"


@pytest.mark.parametrize("name", ["four-bar", "5r", "3-rrr"])
@pytest.mark.parametrize("where", ["terminal-80", "terminal-60", "piped-80"])
def test_analyze_prints_every_number(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
                                     terminal: Any, name: str, where: str) -> None:
    monkeypatch.setenv("COLUMNS", "80")
    status, out, _ = _run(capsys, "analyze", name, "--json")
    assert status == 0
    data = json.loads(out)
    if where.startswith("terminal"):
        buf = terminal(int(where.split("-")[1]))
        assert main(["analyze", name]) == 0
        text = buf.getvalue()
    else:
        status, text, _ = _run(capsys, "analyze", name)
        assert status == 0
    assert "…" not in text
    for joint, axis in data["pose"].items():
        assert re.search(rf"{re.escape(joint)}\b.*{re.escape(_vec(axis))}", text), (joint, _vec(axis))
    points = [p["point"] for p in data["poles"] if p["point"] is not None]
    assert points and all(_vec(p) in text for p in points)
    sings = [data["singularity"]] if data.get("singularity") else []
    sings += data.get("submechanisms", [])
    for s in sings:
        for value in s["measures"].values():
            assert f"{value:.3e}" in text


@pytest.mark.parametrize("width", [80, 50])
def test_trace_table_prints_every_number(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
                                         terminal: Any, width: int) -> None:
    monkeypatch.setenv("COLUMNS", str(width))
    args = ["trace", "four-bar", "--input", "A=-40:40:10"]
    status, out, _ = _run(capsys, *args, "--json")
    assert status == 0
    steps = json.loads(out)["steps"]
    status, piped, _ = _run(capsys, *args)
    assert status == 0
    buf = terminal(width)
    assert main(args) == 0
    for text in (piped, buf.getvalue()):
        assert "…" not in text
        rows = {int(m.group(1)): m.group(0) for m in re.finditer(r"^[│ ]*(\d+)\s*[│\t].*$", text, re.MULTILINE)}
        assert sorted(rows) == list(range(len(steps)))
        for step in steps:
            row = rows[step["step"]]
            assert f"{step['ratio']:.9g}" in row
            assert f"{step['inputs_deg']['A']:.6g}" in row


@pytest.mark.parametrize("where", ["piped-80", "terminal-80", "terminal-40"])
def test_sweep_summary_prints_every_number(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                           monkeypatch: pytest.MonkeyPatch, terminal: Any, where: str) -> None:
    monkeypatch.setenv("COLUMNS", "80")
    args = ["sweep", "four-bar", "--input", "A=0:360:1", "--out", str(tmp_path / "s.nc"), "--no-progress"]
    status, out, _ = _run(capsys, *args, "--json")
    assert status == 0
    summary = json.loads(out)
    if where.startswith("terminal"):
        buf = terminal(int(where.split("-")[1]))
        assert main(args) == 0
        text = buf.getvalue()
    else:
        status, text, _ = _run(capsys, *args)
        assert status == 0
    assert "…" not in text
    for key in ("ratio_min", "ratio_max"):
        assert f"{summary[key]:.6g}" in text
    assert summary["singular"]
    for s in summary["singular"]:
        assert f"{s['A']:.10f}" in text


# ---------------------------------------------------------------------- sweep summary labels
def test_sample_counts_and_located_poses_are_labelled_apart(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "200")
    mech = load_mechanism("four-bar")
    truth = four_bar_dead_centres(mech)
    args = ["sweep", "four-bar", "--input", "A=0:360:1", "--out", str(tmp_path / "s.nc"), "--no-progress"]
    status, out, _ = _run(capsys, *args, "--json")
    summary = json.loads(out)
    status, text, _ = _run(capsys, *args)
    assert status == 0
    text = " ".join(text.split())
    n = summary["samples"]
    assert n == 361
    for kind in ("I", "II", "III"):
        assert f"│ samples of type {kind} │ {summary[f'type_{kind}']} (of {n}) │" in text
        located = len(truth.get(kind, []))
        assert sum(s["type"] == kind for s in summary["singular"]) == located
        assert f"│ located type {kind} poses (between samples) │ {located} │" in text
    assert f"│ samples with no singularity │ {summary['type_none']} (of {n}) │" in text
    assert len(truth["I"]) == 2 and summary["type_I"] == 0  # the case the labels are for
    assert "│ type I │" not in text
    assert "located singular poses (between samples)" in text


def test_a_map_summary_has_no_located_poses(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "200")
    status, text, _ = _run(capsys, "map", "5r", "--input", "A1=-20:20:5", "--input", "A2=-20:20:5", "--out",
                           str(tmp_path / "m.nc"), "--no-progress")
    assert status == 0
    assert "samples of type II" in text and "located type" not in text


# ---------------------------------------------------------------------- --out -
def _rocker_driven(tmp_path: Path) -> str:
    data = families.four_bar(ground=deg(60), crank=deg(20), coupler=deg(50), rocker=deg(45), input_angle=deg(30))
    data["inputs"] = [{"joint": "D"}]
    path = tmp_path / "rocker-driven.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return str(path)


def test_trace_out_dash_writes_the_csv_alone_on_stdout(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mech = _rocker_driven(tmp_path)
    args = ["trace", mech, "--input", "D=0:360:10"]
    status, _, _ = _run(capsys, *args, "--out", str(tmp_path / "path.csv"))
    assert status == 0
    status, out, err = _run(capsys, *args, "--out", "-")
    assert status == 0
    assert out == (tmp_path / "path.csv").read_bytes().decode("utf-8")
    rows = list(csv.reader(io.StringIO(out)))
    assert rows[0][0] == "step" and len(rows) == 38 and len({len(r) for r in rows}) == 1
    assert "(first met by step" in err and "(first met by step" not in out  # the notes go to stderr


def test_trace_out_dash_with_json_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = _run(capsys, "trace", "four-bar", "--input", "A=0:10:5", "--out", "-", "--json")
    assert status == 2 and out == ""
    assert "--out -" in err and "standard output" in err


@pytest.mark.parametrize("argv", [
    ["sweep", "four-bar", "--input", "A=0:10:5"],
    ["map", "5r", "--input", "A1=0:10:5", "--input", "A2=0:10:5"],
    ["design", "four-bar", "--param", "D.polar=50:60:10", "--scheduler", "inline"],
    ["report", "four-bar"],
])
def test_out_dash_is_refused_where_the_format_needs_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                           monkeypatch: pytest.MonkeyPatch, argv: list[str]) -> None:
    monkeypatch.chdir(tmp_path)
    status, out, err = _run(capsys, *argv, "--out", "-")
    assert status == 2 and out == ""
    assert "Traceback" not in err
    message = " ".join(err.split())
    assert "--out '-'" in message and "standard output" in message and "give a file name" in message
    assert not (tmp_path / "-").exists()


def test_plot_out_dash_writes_the_png_on_stdout(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from matplotlib.image import imread

    exe = str(Path(sys.executable).with_name("spherikin"))
    to_file = subprocess.run([exe, "plot", "four-bar", "--out", str(tmp_path / "f.png")], capture_output=True,
                             timeout=300, check=False)
    to_stdout = subprocess.run([exe, "plot", "four-bar", "--out", "-"], capture_output=True, timeout=300, check=False)
    assert to_file.returncode == 0 and to_stdout.returncode == 0, to_stdout.stderr
    assert to_stdout.stdout[:8] == b"\x89PNG\r\n\x1a\n"
    (tmp_path / "g.png").write_bytes(to_stdout.stdout)
    np.testing.assert_array_equal(imread(tmp_path / "g.png"), imread(tmp_path / "f.png"))
    assert not list(tmp_path.glob("spherikin-*"))


# ---------------------------------------------------------------------- progress counts
def _recorder(calls: list[tuple[str, int, int]]) -> Any:
    def progress(*args: Any) -> None:
        calls.append(args if len(args) == 3 else ("designs", *args))
    return progress


def test_sweep_progress_counts_samples() -> None:
    calls: list[tuple[str, int, int]] = []
    mech = load_mechanism("four-bar")
    sw.run(mech, sw.spec_from_ranges({"A": (0, 360, 1)}), chunk_points=50, progress=_recorder(calls))
    poses = [(d, t) for s, d, t in calls if s == "poses"]
    assert poses == [(d, 361) for d in [*range(0, 361, 50), 361]]
    located = [(d, t) for s, d, t in calls if s == "locate"]  # the sample intervals searched
    assert located[0][0] == 0 and located[-1][0] == located[-1][1] >= 2


def test_map_progress_counts_samples() -> None:
    calls: list[tuple[str, int, int]] = []
    spec = sw.spec_from_ranges({"A1": (-30, 30, 5), "A2": (-30, 30, 5)})  # 13 x 13
    sw.run(load_mechanism("5r"), spec, chunk_points=26, curves=False, progress=_recorder(calls))
    poses = [(d, t) for s, d, t in calls if s == "poses"]
    assert poses == [(d, 169) for d in [*range(0, 169, 26), 169]]


def test_design_progress_counts_designs() -> None:
    calls: list[tuple[str, int, int]] = []
    mech = load_mechanism("four-bar")
    spec = dz.DesignSpec((dz.parse_parameter("D.polar=50:60:2", mech),), dz.default_inputs(mech, step=30.0))
    dz.run_design(mech, spec, scheduler="inline", chunk=4, progress=_recorder(calls))
    assert [(d, t) for _, d, t in calls] == [(0, 6), (4, 6), (6, 6)]


def test_the_bars_show_samples_and_poses(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    buf = io.StringIO()
    con = Console(file=buf, force_terminal=True, width=120, color_system=None)
    monkeypatch.setattr(_progress, "err_console", con)  # the bars of sweep, map, design
    monkeypatch.setattr(position, "err_console", con)
    assert main(["sweep", "four-bar", "--input", "A=0:360:1", "--out", str(tmp_path / "s.nc"), "--chunk", "100"]) == 0
    assert main(["trace", "four-bar", "--input", "A=0:90:1"]) == 0
    shown = set(re.findall(r"(\d+)/(\d+) (samples|poses)", buf.getvalue()))
    assert ("361", "361", "samples") in shown
    assert ("91", "91", "poses") in shown
    assert all(total in ("361", "91") for _, total, _ in shown), shown
