"""Runs every command of docs/tutorial.md, in order, and checks the output it shows.

In the tutorial's ``console`` blocks a line starting with ``$ `` is a command; the lines
after it are its expected output, where ``...`` skips any number of lines. A ``yaml`` block
whose first line is ``# file: NAME`` is a file the reader writes: it is written, as shown,
before the commands run. Each shown
line must appear in what the command prints (whitespace normalised, so that line
wrapping does not matter). A command whose shown output starts with ``error:`` must exit
with status 2, every other with 0.

With ``SPHERIKIN_TUTORIAL_FIGURES=1`` the figures the commands write are copied to
``docs/figures/tutorial/`` (and a screenshot of the report is taken with Debian's
chromium), which is how the tutorial's pictures are made.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("plotly")
pytest.importorskip("xarray")

from spherikin.cli import main

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "tutorial.md"
FIGURES = ROOT / "docs" / "figures" / "tutorial"
WRITE = os.environ.get("SPHERIKIN_TUTORIAL_FIGURES") == "1"


def commands() -> list[tuple[str, list[str]]]:
    """(command, expected output lines) of every ``$`` line of the console blocks."""
    out: list[tuple[str, list[str]]] = []
    text = TUTORIAL.read_text(encoding="utf-8")
    for block in re.findall(r"```console\n(.*?)```", text, flags=re.DOTALL):
        for line in block.splitlines():
            if line.startswith("$ "):
                out.append((line[2:].strip(), []))
            elif out and line.strip():
                out[-1][1].append(line)
    return out


def files() -> dict[str, str]:
    """The files the tutorial has the reader write: ``yaml`` blocks opening with ``# file: NAME``."""
    text = TUTORIAL.read_text(encoding="utf-8")
    return {m.group(1): m.group(0)[len("```yaml\n"):-len("```")]
            for m in re.finditer(r"```yaml\n# file: (\S+)\n.*?```", text, flags=re.DOTALL)}


def figures() -> list[str]:
    return re.findall(r"!\[[^\]]*\]\(figures/tutorial/([^)]+)\)", TUTORIAL.read_text(encoding="utf-8"))


def normalise(text: str) -> str:
    return " ".join(text.split())


def test_the_tutorial_has_commands():
    cmds = commands()
    assert len(cmds) >= 10
    assert all(c.startswith("spherikin ") for c, _ in cmds), "the tutorial runs spherikin commands only"
    names = {shlex.split(c)[1] for c, _ in cmds}
    assert {"new", "analyze", "plot", "trace", "sweep", "map", "report"} <= names
    written = files()
    assert any("dimensions:" in body for body in written.values()), "a file written from its arcs"
    assert all(any(name in c for c, _ in cmds) for name in written), "every file written is used"


def test_every_command_of_the_tutorial(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("COLUMNS", "80")
    for name, body in files().items():
        (tmp_path / name).write_text(body, encoding="utf-8")
    for command, expected in commands():
        argv = shlex.split(command)[1:]
        code = main(argv)
        captured = capsys.readouterr()
        printed = normalise(captured.out + "\n" + captured.err)
        want = 2 if expected and expected[0].startswith("error:") else 0
        assert code == want, f"{command!r} exited {code}, expected {want}:\n{captured.out}\n{captured.err}"
        for line in expected:
            if line.strip() == "...":
                continue
            assert normalise(line) in printed, f"{command!r} did not print {line!r}; it printed:\n{captured.out}"
    # the figures the tutorial shows are written by its commands, and are real images
    import matplotlib.image as mpimg

    for name in figures():
        if name == "my-report.png":
            assert (tmp_path / "my-report.html").stat().st_size > 1_000_000
            continue
        img = mpimg.imread(tmp_path / name)
        assert img.ndim == 3 and float(np.var(img[..., :3])) > 0
        assert (FIGURES / name).exists() or WRITE, f"docs/figures/tutorial/{name} is missing"
    assert not (tmp_path / "impossible.yaml").exists()
    if WRITE:
        FIGURES.mkdir(parents=True, exist_ok=True)
        for name in figures():
            if name != "my-report.png":
                shutil.copy(tmp_path / name, FIGURES / name)
        _screenshot(tmp_path / "my-report.html", FIGURES / "my-report.png")


def _screenshot(page_file: Path, out: Path) -> None:
    from playwright.sync_api import sync_playwright

    args = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--no-first-run", "--disable-quic"]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=args)
        page = browser.new_page(viewport={"width": 1100, "height": 1000})
        page.goto(page_file.resolve().as_uri())
        page.wait_for_function("window.spherikinReport !== undefined && window.spherikinReport.drawn()")
        kinds = page.evaluate("() => window.spherikinFrames.map(f => f.type)")
        k = len(kinds) - 1 - kinds[::-1].index("I") if "I" in kinds else len(kinds) // 3
        page.evaluate(f"window.spherikinReport.go(0, [{k}])")  # the last type I pose
        page.wait_for_function("window.spherikinReport.drawn()")
        page.wait_for_timeout(800)
        top = page.locator("#controls").bounding_box()["y"]
        view = page.locator("#sphere-view").bounding_box()
        page.screenshot(path=str(out), clip={"x": 0, "y": top, "width": 1100, "height": view["y"] + view["height"] - top})
        browser.close()
