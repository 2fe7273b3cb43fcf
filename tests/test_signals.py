"""Interrupts at any moment lose nothing: `sweep`, `map` and `design` run as processes
and are sent SIGINT (once, or twice in quick succession) and SIGKILL at random moments
(checkpoints made at every chunk, so that signals land while a checkpoint is written);
the file left is a whole NetCDF file, and `--resume` completes it to a file identical
to an uninterrupted run's. Two runs on one file are refused."""

from __future__ import annotations

import glob
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

xr = pytest.importorskip("xarray")
netCDF4 = pytest.importorskip("netCDF4")

SPHERIKIN = str(Path(sys.executable).parent / "spherikin")

SWEEP = ["sweep", "four-bar", "--input", "A=0:360:0.0004", "--chunk", "25000"]
MAP = ["map", "5r", "--input", "A1=-60:60:0.15", "--input", "A2=-60:60:0.15", "--chunk", "40000"]
DESIGN = ["design", "four-bar", "--param", "B.polar=20:60:2", "--input", "A=-180:180:2", "--scheduler", "inline",
          "--chunk", "1"]


def _start(args: list[str], out: Path, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen([SPHERIKIN, *args, "--out", str(out), "--no-progress", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(predicate, timeout: float = 120.0) -> None:
    end = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < end, "timed out waiting for the run to start"
        time.sleep(0.02)


def _started(out: Path) -> bool:
    """The run holds its lock (its arguments are parsed and the mechanism loaded)."""
    return os.path.exists(f"{out}.lock")


def _whole(path: Path) -> xr.Dataset:
    with xr.open_dataset(path) as ds:
        return ds.load()


def _identical(a: Path, b: Path) -> None:
    xr.testing.assert_identical(_whole(a), _whole(b))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Each command's file, uninterrupted."""
    d = tmp_path_factory.mktemp("reference")
    out = {}
    for name, args in (("sweep", SWEEP), ("map", MAP), ("design", DESIGN)):
        out[name] = d / f"{name}.nc"
        run = subprocess.run([SPHERIKIN, *args, "--out", str(out[name]), "--no-progress"], capture_output=True,
                             text=True, timeout=600, check=False)
        assert run.returncode == 0, run.stderr
    return out


def _interrupt(proc: subprocess.Popen[str], out: Path, delay: float, second: float | None) -> None:
    _wait_for(lambda: _started(out) or proc.poll() is not None)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    if second is not None:
        time.sleep(second)
        proc.send_signal(signal.SIGINT)


def _stopped(proc: subprocess.Popen[str], seconds: float) -> str:
    """The stderr of `proc` once it has ended, or a failure if it runs `seconds` more."""
    try:
        return proc.communicate(timeout=seconds)[1]
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail(f"the interrupted run did not stop within {seconds:g} s")


def _check_interrupted(proc: subprocess.Popen[str], out: Path) -> None:
    """The run stops within 5 s, with exit 130 and one message that is true, or it had
    finished; no traceback; `OUT` is a whole NetCDF file and no temporary is left."""
    begin = time.monotonic()
    err = _stopped(proc, 5)
    assert time.monotonic() - begin < 5
    assert "Traceback" not in err, err
    assert proc.returncode in (0, 130), err
    if proc.returncode == 130:
        assert "--resume" in err or "before anything was written" in err, err
    if os.path.exists(out):
        with netCDF4.Dataset(out) as nc:  # a whole file
            assert "computed" in nc.variables
    else:
        assert "before anything was written" in err
    assert not glob.glob(f"{out}.part-*") and not glob.glob(f"{out}.ckpt-*")
    assert not os.path.exists(f"{out}.lock")


def _resume_to_identical(args: list[str], out: Path, reference: Path) -> None:
    resume = ["--resume"] if os.path.exists(out) else []
    run = subprocess.run([SPHERIKIN, *args, "--out", str(out), "--no-progress", *resume], capture_output=True,
                         text=True, timeout=600, check=False)
    assert run.returncode == 0, run.stderr
    _identical(out, reference)


@pytest.mark.parametrize("kind", ["sweep", "map"])
@pytest.mark.parametrize("case", range(3))
def test_sigint_during_checkpoints_keeps_a_whole_file_that_resumes(tmp_path, reference, kind, case):
    rng = random.Random(f"{kind}-{case}")
    args = SWEEP if kind == "sweep" else MAP
    out = tmp_path / "out.nc"
    proc = _start(args, out, "--checkpoint-seconds", "0")  # a checkpoint after every chunk
    second = (None, rng.uniform(0.05, 0.15), 0.3)[case]  # once, twice quickly, twice 0.3 s apart
    _interrupt(proc, out, rng.uniform(0.2, 1.5), second)
    _check_interrupted(proc, out)
    _resume_to_identical(args, out, reference[kind])


@pytest.mark.parametrize("kind", ["sweep", "map", "design"])
def test_sigkill_keeps_the_last_checkpoint_and_resumes(tmp_path, reference, kind):
    rng = random.Random(kind)
    args = {"sweep": SWEEP, "map": MAP, "design": DESIGN}[kind]
    out = tmp_path / "out.nc"
    extra = ("--checkpoint-seconds", "0") if kind != "design" else ()
    proc = _start(args, out, *extra)
    _wait_for(lambda: out.exists() or proc.poll() is not None)  # the first checkpoint
    time.sleep(rng.uniform(0.0, 0.5))
    proc.kill()
    proc.communicate()
    with netCDF4.Dataset(out) as nc:  # a whole file, from a checkpoint
        assert "computed" in nc.variables
    _resume_to_identical(args, out, reference[kind])


def test_sigint_during_design_resumes(tmp_path, reference):
    out = tmp_path / "out.nc"
    proc = _start(DESIGN, out)
    _interrupt(proc, out, 2.0, None)
    _check_interrupted(proc, out)
    _resume_to_identical(DESIGN, out, reference["design"])


def test_sigint_during_a_design_on_a_local_cluster_says_one_thing(tmp_path):
    # the cluster's workers are stopped with the run, busy: their warnings (tasks
    # cancelled, processes killed) are not the user's business; the file is whole
    out = tmp_path / "out.nc"
    args = ["design", "four-bar", "--dim", "crank=10:40:1", "--dim", "coupler=30:90:1", "--scheduler", "local"]
    proc = _start(args, out)
    _wait_for(lambda: out.exists() or proc.poll() is not None, timeout=300)  # computing on the cluster
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    err = _stopped(proc, 60)
    assert "Traceback" not in err and "distributed." not in err and "WARNING" not in err, err
    assert proc.returncode in (0, 130), err
    if proc.returncode == 130:
        assert "--resume" in err, err
    with netCDF4.Dataset(out) as nc:
        assert "computed" in nc.variables
    assert not os.path.exists(f"{out}.lock")


@pytest.mark.parametrize("kind", ["sweep", "design"])
def test_a_second_run_on_the_same_file_is_refused(tmp_path, kind):
    args = SWEEP if kind == "sweep" else DESIGN
    out = tmp_path / "out.nc"
    first = _start(args, out)
    _wait_for(lambda: _started(out) or first.poll() is not None)
    second = subprocess.run([SPHERIKIN, *args, "--out", str(out), "--no-progress"], capture_output=True, text=True,
                            timeout=300, check=False)
    busy = first.poll() is None
    _, err = first.communicate(timeout=600)
    assert first.returncode == 0, err
    if busy:  # (the first run still held the file)
        assert second.returncode == 2, second.stderr
        assert "another run" in second.stderr and "Traceback" not in second.stderr
    assert not os.path.exists(f"{out}.lock")


def test_a_numeric_map_checkpoints_within_seconds(tmp_path):
    # the 3-RRR's poses need the numeric position analysis: its chunks are small, so a
    # run killed after 30 s has samples on disk
    out = tmp_path / "out.nc"
    proc = _start(["map", "3-rrr", "--input", "A1=-45:45:0.5", "--input", "A2=-45:45:0.5"], out)
    time.sleep(30)
    proc.kill()
    proc.communicate()
    assert out.exists(), "nothing on disk after 30 s"
    with netCDF4.Dataset(out) as nc:
        computed = np.asarray(nc.variables["computed"][:])
    assert 0 < int(computed.sum()) < computed.size
