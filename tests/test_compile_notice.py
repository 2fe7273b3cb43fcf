"""No silent waits: a compilation on a cold numba cache is announced, a warm cache is not,
and `spherikin warm` leaves nothing to compile for the commands.

The cold and warm runs are separate processes sharing a fresh ``NUMBA_CACHE_DIR`` (the
first compiles and fills it, the second loads from it), with a small module of kernels
made by ``backends.jit.njit`` so that they take a second, not a minute.
"""

from __future__ import annotations

import os
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from spherikin import sweeps as sw
from spherikin.backends import jit
from spherikin.cli import main
from spherikin.spec import load_mechanism

PROBE = '''
from spherikin.backends.jit import njit


@njit
def inner(x):
    return x * x


@njit
def outer(x):
    return inner(x) + 1.0
'''

DRIVER = '''
import sys
sys.path.insert(0, sys.argv[1])
from spherikin.cli._app import install_compile_notice
install_compile_notice()
import probe
print(probe.outer(3.0))
print(probe.outer(4.0))
'''

NOTICE = "compiling kernels, first run only, about"


def _run(tmp_path: Path, cache: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "COLUMNS": "100"}
    return subprocess.run([sys.executable, "-c", DRIVER, str(tmp_path)], env=env, capture_output=True, text=True,
                          timeout=300, check=False)


@pytest.mark.skipif(not jit.HAVE_NUMBA, reason="numba is not installed")
def test_a_cold_cache_is_announced_once_and_a_warm_one_not(tmp_path: Path) -> None:
    (tmp_path / "probe.py").write_text(PROBE, encoding="utf-8")
    cache = tmp_path / "numba-cache"
    cold = _run(tmp_path, cache)
    assert cold.returncode == 0, cold.stderr
    assert cold.stdout.split() == ["10.0", "17.0"]
    # one line for the kernel and the helper it compiles on the way, none for the second call
    assert cold.stderr.count(NOTICE) == 1, cold.stderr
    assert [ln for ln in cold.stderr.splitlines() if ln.strip()] == [f"{NOTICE} 10 s"]
    assert any(p.suffix == ".nbi" for p in cache.rglob("*")), "numba kept nothing in its cache"
    warm = _run(tmp_path, cache)
    assert warm.returncode == 0, warm.stderr
    assert warm.stdout.split() == ["10.0", "17.0"]
    assert NOTICE not in warm.stderr
    # the cache removed (rm -rf): cold again
    for p in sorted(cache.rglob("*"), reverse=True):
        p.unlink() if p.is_file() else p.rmdir()
    again = _run(tmp_path, cache)
    assert again.returncode == 0 and again.stderr.count(NOTICE) == 1, again.stderr


@contextmanager
def _record(events: list[Any]) -> Any:
    @contextmanager
    def notice(kernel: Any) -> Any:
        events.append(kernel)
        yield

    jit.on_compile(notice)
    try:
        yield
    finally:
        jit.on_compile(None)


@pytest.mark.skipif(not jit.HAVE_NUMBA, reason="numba is not installed")
def test_warm_leaves_nothing_to_compile(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """After `spherikin warm`, the compiled paths of sweeps, maps, traces and analyses of
    several mechanisms compile nothing more."""
    assert main(["warm"]) == 0
    assert capsys.readouterr().out.startswith("kernels ready")
    # what warm compiled or loaded: a path with another signature would add one (and
    # compile it on a cold cache)
    before = {k: set(k.signatures) for k in jit.compiled_kernels()}
    assert sum(map(len, before.values())) >= 4
    # the commands install the notice of the command line: it would print on stderr
    assert main(["trace", "four-bar", "--input", "A=0:90:1", "--json"]) == 0
    assert main(["analyze", "3-rrr", "--json"]) == 0
    assert main(["sweep", "four-bar", "--input", "A=0:360:1", "--out", str(tmp_path / "s.nc"), "--json"]) == 0
    assert NOTICE not in capsys.readouterr().err
    events: list[Any] = []
    with _record(events):
        for name, ranges in [("four-bar", {"A": (0, 360, 0.1)}), ("5r", {"A1": (-30, 30, 1), "A2": (-30, 30, 1)}),
                             ("shaper", {"A": (-180, 180, 0.1)})]:
            mech = load_mechanism(name)
            spec = sw.spec_from_ranges(ranges)
            assert int(np.prod(spec.shape)) >= jit.MIN_BATCH  # the compiled analysis, in parallel
            sw.run(mech, spec, curves=len(ranges) == 2)
    assert [k.py_func.__name__ for k in events] == []
    after = {k: set(k.signatures) for k in jit.compiled_kernels()}
    grown = [k.py_func.__name__ for k in after if after[k] != before.get(k, set())]
    assert grown == []


def test_warm_is_hidden_from_the_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    listing = capsys.readouterr().out.split("Commands")[1]
    assert " warm " not in listing and " sweep " in listing
