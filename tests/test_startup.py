"""The command line imports the numerical stack only in the commands that need it.

Not a timing test: it checks which modules a fresh process has loaded after
``spherikin --help`` (and a command's ``--help``), which is what bounds start-up.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: pydantic is not listed: typer itself imports it to render a command's help.
HEAVY = ("numpy", "scipy", "numba", "xarray", "dask", "matplotlib", "plotly", "yaml")


def _loaded_after(argv: list[str]) -> list[str]:
    code = (
        "import sys, json, contextlib, io\n"
        "from spherikin.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    status = main({argv!r})\n"
        f"print(json.dumps([status, sorted(m for m in {HEAVY!r} if m in sys.modules)]))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True)
    status, loaded = json.loads(out.stdout.strip().splitlines()[-1])
    assert status == 0
    return list(loaded)


@pytest.mark.parametrize("argv", [["--help"], ["sweep", "--help"], ["trace", "--help"], ["new", "--help"],
                                  ["new", "four-bar", "--help"], ["--version"]])
def test_help_imports_no_numerical_module(argv: list[str]) -> None:
    assert _loaded_after(argv) == []


def test_a_command_that_computes_does_import_them() -> None:
    # the check above can fail: a real analysis loads numpy
    assert "numpy" in _loaded_after(["analyze", "four-bar", "--json"])


@pytest.mark.parametrize("argv", [["analyze", "four-bar", "--json"], ["analyze", "four-bar", "-i", "A=10"], ["analyze", "3-rrr"]])
def test_one_pose_analysis_does_not_load_the_compiled_kernels(argv: list[str]) -> None:
    # one pose per process: the NumPy reference, not numba's start-up (about 0.4 s)
    assert "numba" not in _loaded_after(argv)
    assert "numba" in _loaded_after([*argv, "--engine", "compiled"])
