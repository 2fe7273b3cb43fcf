"""Hostile output paths: full disks, names over the system's limit, directories, paths
that resolve to an input; figures that must be identical byte for byte on a rerun; the
report's data that must belong to its mechanism; Ctrl-C at the start.

A full disk is the OS error ENOSPC raised at the write (a mock of the write: the bytes
before it do reach the file, as on a real disk). Every failure is one message naming the
path and the reason, exit status 2, and no file under the output's name (an earlier one
is left as it was).
"""

from __future__ import annotations

import errno
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from spherikin.cli import main

NAME_MAX = os.pathconf("/tmp", "PC_NAME_MAX")


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    capsys.readouterr()
    status = main(args)
    out, err = capsys.readouterr()
    return status, out, err


def one_error(status: int, out: str, err: str, pattern: str) -> str:
    assert status == 2, (status, out, err)
    assert "Traceback" not in out + err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert re.search(pattern, lines[0]), (pattern, lines[0])
    return lines[0]


def _no_space(*args: Any, **kwargs: Any) -> OSError:
    return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


#: Each writer's command, with {out} its output path.
WRITERS = {
    "trace": ("trace", "four-bar", "--input", "A=0:10:5", "--out", "{out}.csv"),
    "plot": ("plot", "four-bar", "--out", "{out}.png"),
    "plot svg": ("plot", "four-bar", "--out", "{out}.svg"),
    "report": ("report", "four-bar", "--frames", "2", "--no-sweep", "--no-progress", "--out", "{out}.html"),
    "modes --write": ("modes", "four-bar", "--write", "1", "{out}.yaml", "--force"),
}


def _args(writer: str, out: Path) -> list[str]:
    return [a.replace("{out}", str(out)) for a in WRITERS[writer]]


def _target(writer: str, out: Path) -> Path:
    return Path(next(a for a in _args(writer, out) if a.startswith(str(out))))


def _full_disk(monkeypatch: pytest.MonkeyPatch, writer: str) -> None:
    """The write of `writer` runs out of space after its first bytes."""
    if writer.startswith("plot"):
        from matplotlib.figure import Figure

        def savefig(self: Any, fname: Any, *args: Any, **kwargs: Any) -> None:
            Path(fname).write_bytes(b"\x89PNG partial")
            raise _no_space()

        monkeypatch.setattr(Figure, "savefig", savefig)
        return
    original_open = Path.open
    original_write_text = Path.write_text

    def write_text(self: Path, data: str, *args: Any, **kwargs: Any) -> int:
        original_write_text(self, data[: len(data) // 2], *args, **kwargs)
        raise _no_space()

    class Filling:
        def __init__(self, f: Any) -> None:
            self.f, self.written = f, 0

        def write(self, text: str) -> int:
            if self.written > 100:
                raise _no_space()
            self.written += len(text)
            return int(self.f.write(text))

        def __getattr__(self, name: str) -> Any:
            return getattr(self.f, name)

        def __enter__(self) -> Any:
            return self

        def __exit__(self, *exc: object) -> None:
            self.f.close()

    def open_(self: Path, mode: str = "r", *args: Any, **kwargs: Any) -> Any:
        f = original_open(self, mode, *args, **kwargs)
        return Filling(f) if "w" in mode else f

    monkeypatch.setattr(Path, "write_text", write_text)
    monkeypatch.setattr(Path, "open", open_)


@pytest.mark.parametrize("writer", sorted(WRITERS))
def test_a_full_disk_gives_one_message_and_no_partial_file(writer: str, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str],
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "out"
    target = _target(writer, out)
    target.write_text("the earlier file\n", encoding="utf-8")
    _full_disk(monkeypatch, writer)
    status, stdout, err = run_cli(_args(writer, out), capsys)
    one_error(status, stdout, err, re.escape(repr(str(target))) + r".*cannot write: No space left on device")
    assert target.read_text(encoding="utf-8") == "the earlier file\n", "the earlier file is left as it was"
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name], "no temporary file is left"


@pytest.mark.parametrize("writer", [*sorted(WRITERS), "sweep", "map", "design"])
def test_a_name_over_the_system_limit_is_refused_before_any_work(writer: str, tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / ("n" * (NAME_MAX + 10))
    args = {"sweep": ["sweep", "four-bar", "--input", "A=0:10:5", "--out", f"{out}.nc", "--no-progress"],
            "map": ["map", "5r", "--input", "A1=0:10:5", "--input", "A2=0:10:5", "--out", f"{out}.nc",
                    "--no-progress"],
            "design": ["design", "four-bar", "--param", "B.polar=0:2:1", "--scheduler", "inline", "--out",
                       f"{out}.nc", "--no-progress"]}.get(writer) or _args(writer, out)
    status, stdout, err = run_cli(args, capsys)
    one_error(status, stdout, err, rf"the file name is [\d,]+ bytes long; this file system allows {NAME_MAX}$")
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("writer", sorted(WRITERS))
def test_an_output_that_is_a_directory_or_in_a_missing_one(writer: str, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    _target(writer, out).mkdir()
    status, stdout, err = run_cli(_args(writer, out), capsys)
    one_error(status, stdout, err, r"is a directory")
    missing = tmp_path / "nowhere" / "out"
    status, stdout, err = run_cli(_args(writer, missing), capsys)
    one_error(status, stdout, err, re.escape(f"the directory {str(missing.parent)!r} does not exist"))
    assert not (tmp_path / "nowhere").exists()


# ---------------------------------------------------------------------- output over input
def _mech_file(tmp_path: Path) -> Path:
    from spherikin.spec import builtin_text

    file = tmp_path / "fb.yaml"
    file.write_text(builtin_text("four-bar"), encoding="utf-8")
    return file


OVER_INPUT = {
    "trace": ["trace", "{mech}", "--input", "A=0:10:1", "--out", "{out}"],
    "plot": ["plot", "{mech}", "--out", "{out}"],
    "report": ["report", "{mech}", "--frames", "2", "--out", "{out}"],
    "sweep": ["sweep", "{mech}", "--input", "A=0:10:5", "--out", "{out}", "--no-progress"],
    "map": ["map", "{mech}", "--input", "A=0:10:5", "--input", "A=0:10:5", "--out", "{out}", "--no-progress"],
    "design": ["design", "{mech}", "--param", "B.polar=0:2:1", "--scheduler", "inline", "--out", "{out}",
               "--no-progress"],
    "modes --write": ["modes", "{mech}", "--write", "1", "{out}", "--force"],
    "certify": ["certify", "{mech}", "--input", "A=0:1", "--out", "{out}"],
}


@pytest.mark.parametrize("spelling", ["same", "dotted", "link"])
@pytest.mark.parametrize("command", sorted(OVER_INPUT))
def test_an_output_that_resolves_to_the_input_file_is_refused(command: str, spelling: str, tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    mech = _mech_file(tmp_path)
    before = mech.read_bytes()
    out = {"same": str(mech), "dotted": str(tmp_path / "sub" / ".." / mech.name), "link": str(tmp_path / "l.yaml")}
    (tmp_path / "sub").mkdir()
    (tmp_path / "l.yaml").symlink_to(mech)
    args = [a.replace("{mech}", str(mech)).replace("{out}", out[spelling]) for a in OVER_INPUT[command]]
    status, stdout, err = run_cli(args, capsys)
    one_error(status, stdout, err, re.escape(f"{out[spelling]!r}") + r".*is the input file "
              + re.escape(repr(str(mech))) + r"; writing it would destroy it")
    assert mech.read_bytes() == before


def test_the_report_refuses_to_write_over_its_data(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = tmp_path / "s.nc"
    assert run_cli(["sweep", "four-bar", "--input", "A=0:10:5", "--out", str(data), "--no-progress"], capsys)[0] == 0
    before = data.read_bytes()
    status, stdout, err = run_cli(["report", "four-bar", "--data", str(data), "--out", str(data)], capsys)
    one_error(status, stdout, err, r"is the input file")
    assert data.read_bytes() == before


# ---------------------------------------------------------------------- the report's data
def test_the_report_refuses_data_of_another_mechanism(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import xarray as xr

    from spherikin.plot.report import check_data_mechanism
    from spherikin.spec import builtin_text, load_mechanism, mechanism_as_dict

    data = tmp_path / "fb.nc"
    assert run_cli(["sweep", "four-bar", "--input", "A=0:10:5", "--out", str(data), "--no-progress"], capsys)[0] == 0
    status, stdout, err = run_cli(["report", "slider-crank", "--data", str(data), "--frames", "2",
                                   "--out", str(tmp_path / "r.html")], capsys)
    one_error(status, stdout, err, re.escape(f"--data {str(data)!r}: the dataset is of another mechanism (its links"))
    assert not (tmp_path / "r.html").exists()
    # the same links and joints, another dimension: another mechanism too
    moved = tmp_path / "moved.json"
    data_moved = mechanism_as_dict(load_mechanism("four-bar"))
    axis = np.asarray(data_moved["joints"][0]["axis"]) + [0.0, 1e-3, 0.0]
    data_moved["joints"][0]["axis"] = list(axis / np.linalg.norm(axis))
    moved.write_text(json.dumps(data_moved), encoding="utf-8")
    status, stdout, err = run_cli(["report", str(moved), "--data", str(data), "--frames", "2",
                                   "--out", str(tmp_path / "r.html")], capsys)
    one_error(status, stdout, err, r"the axis of joint 'A': the dimensions differ")
    with xr.open_dataset(data) as ds:
        check_data_mechanism(ds, load_mechanism("four-bar"), data)  # its own mechanism: accepted
        renamed = builtin_text("four-bar").replace("name: spherical four-bar", "name: another title")
        from spherikin.spec import load_text

        check_data_mechanism(ds, load_text(renamed, "renamed.yaml", ".yaml"), data)  # the title does not count


# ---------------------------------------------------------------------- figures byte for byte
@pytest.mark.parametrize("suffix", [".svg", ".pdf", ".png"])
def test_figures_are_identical_byte_for_byte_on_a_rerun(suffix: str, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    data = tmp_path / "s.nc"
    assert run_cli(["sweep", "four-bar", "--input", "A=-180:180:30", "--out", str(data), "--no-progress"],
                   capsys)[0] == 0
    for source in ("four-bar", str(data)):
        outs = [tmp_path / f"{k}{suffix}" for k in range(2)]
        for out in outs:
            status, _, err = run_cli(["plot", source, "--out", str(out)], capsys)
            assert status == 0, err
        first, second = (p.read_bytes() for p in outs)
        assert first == second, f"{source} {suffix} differs between two runs"
        assert len(first) > 1000
        if suffix == ".svg":
            assert b"<dc:date>" not in first
        if suffix == ".pdf":
            assert b"/CreationDate" not in first


# ---------------------------------------------------------------------- Ctrl-C at the start
INTERRUPT_DURING_IMPORTS = r"""
import importlib.abc, os, signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)  # a terminal's Ctrl-C, whatever the suite's state

class Interrupt(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == "spherikin.cli.position":  # one of the commands cli/__init__ imports
            os.kill(os.getpid(), signal.SIGINT)
        return None

sys.meta_path.insert(0, Interrupt())
from spherikin.cli import main
sys.exit(main(["list"]))
"""


def test_ctrl_c_while_the_command_line_is_imported_is_one_line_and_130() -> None:
    done = subprocess.run([sys.executable, "-c", INTERRUPT_DURING_IMPORTS], capture_output=True, text=True,
                          timeout=120, check=False)
    assert done.returncode == 130, done
    assert done.stderr == "interrupted\n" and done.stdout == "", done


def test_ctrl_c_and_memory_errors_in_a_command_are_one_line(capsys: pytest.CaptureFixture[str],
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    import signal


    # Python's own Ctrl-C handler, as in a fresh process, whatever the suite left behind
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _ctrl_c_and_memory_errors(capsys, monkeypatch)
    finally:
        signal.signal(signal.SIGINT, previous)


def _ctrl_c_and_memory_errors(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    import spherikin.spec

    for error, status in ((KeyboardInterrupt(), 130), (MemoryError(), 2)):
        def fail(*args: Any, _error: BaseException = error, **kwargs: Any) -> Any:
            raise _error

        monkeypatch.setattr(spherikin.spec, "load_mechanism", fail)
        code, out, err = run_cli(["analyze", "four-bar"], capsys)
        assert code == status and out == "" and "Traceback" not in err
        assert len(err.strip().splitlines()) == 1, err
        assert err.strip() == "interrupted" if status == 130 else err.startswith("error: out of memory")
