"""Benchmarks: batched analysis, the 5R map, a per-pose baseline, the command line, scaling.

Run: ``python benchmarks/bench.py [--quick]``; writes ``benchmarks/RESULTS.md``.

* Full batched analysis (:func:`spherikin.sweeps.analyze_poses`: ratio, every measure,
  the rank truth, types) of the four-bar over poses of a full crank turn (closed-form
  poses of its assembly mode) and of the 3-RRR over poses around its file pose (any set
  of joint axes is a pose; the 3-RRR has no closed form, so the poses of the benchmark
  are not those of a continuation).
* The 1000 x 1000 map of the 5R (:func:`spherikin.sweeps.run`): closed-form poses and the
  analysis of every grid point (the map's variables), then also the traced curves.
* Single calls: the latency of one ``spherikin.analyze`` (and ``analyze_single_dof``)
  from Python on the four-bar, the 5R and the 3-RRR, against the NumPy reference.
* The per-pose baseline: a Python loop that solves each four-bar pose with SciPy
  (``scipy.optimize.fsolve`` on the loop closure, from the previous pose) and takes an
  SVD of its loop equations (null space -> ratio), against the batched pipeline doing
  the same and more (closed-form poses + the full analysis).

Each timing is the best of a few repeats, as wall time and as CPU time of this process
(the machine may be shared: the CPU time is what the work costs; the wall time is what
a user waits).
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import fsolve

from spherikin import sweeps as sw
from spherikin.backends import compiled
from spherikin.geometry import rotation_matrix
from spherikin.kinematics.velocity import loop_equations
from spherikin.spec import load_mechanism

HERE = Path(__file__).resolve().parent


def best(fun, repeats: int = 3) -> tuple[float, float]:
    """Best wall time and best CPU time (seconds) of `repeats` calls."""
    wall, cpu = math.inf, math.inf
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fun()
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


def four_bar_poses(n: int) -> tuple[object, np.ndarray, np.ndarray]:
    mech = load_mechanism("four-bar")
    theta = np.linspace(0.0, 2 * np.pi, n)
    axes, _ = compiled.closed_form_poses(mech, theta[:, None], compiled.file_mode(mech))
    return mech, theta, axes


def bench_four_bar(n: int) -> dict[str, float]:
    mech, theta, axes = four_bar_poses(n)
    sw.analyze_poses(mech, axes[:4096])  # compile / load the cache
    wall, cpu = best(lambda: sw.analyze_poses(mech, axes, engine="compiled"))
    pw, pc = best(lambda: compiled.closed_form_poses(mech, theta[:, None], compiled.file_mode(mech)))
    m = min(n, 100_000)
    nw, _nc = best(lambda: sw.analyze_poses(mech, axes[:m], engine="numpy"), 1)
    return {"n": n, "wall": wall, "cpu": cpu, "poses_wall": pw, "poses_cpu": pc, "numpy_rate": m / nw}


def bench_3rrr(n: int) -> dict[str, float]:
    mech = load_mechanism("3-rrr")
    rng = np.random.default_rng(0)
    axes = mech.axes + 0.05 * rng.normal(size=(n, *mech.axes.shape))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    sw.analyze_poses(mech, axes[:4096])
    wall, cpu = best(lambda: sw.analyze_poses(mech, axes, engine="compiled"))
    m = min(n, 20_000)
    nw, _ = best(lambda: sw.analyze_poses(mech, axes[:m], engine="numpy"), 1)
    return {"n": n, "wall": wall, "cpu": cpu, "numpy_rate": m / nw}


def bench_map(side: int) -> dict[str, float]:
    mech = load_mechanism("5r")
    step = 360.0 / side
    spec = sw.spec_from_ranges({"A1": (-180, 180 - step, step), "A2": (-180, 180 - step, step)})
    assert len(spec.axes[0].degrees) == side
    sw.run(mech, sw.spec_from_ranges({"A1": (-10, 10, 1), "A2": (-10, 10, 1)}))
    grid_wall, grid_cpu = best(lambda: sw.run(mech, spec, curves=False), 2)
    out: dict[str, float] = {}

    def full() -> None:
        out["ds"] = sw.run(mech, spec, curves=True)  # type: ignore[assignment]

    full_wall, full_cpu = best(full, 1)
    summary = sw.summarize(out["ds"])
    return {"side": side, "grid_wall": grid_wall, "grid_cpu": grid_cpu, "full_wall": full_wall,
            "full_cpu": full_cpu, "curves": sum(summary["curves"].values())}


def baseline(n: int) -> dict[str, float]:
    """Per pose: fsolve the rocker angle from the loop closure, then an SVD of M."""
    mech, theta, ref_axes = four_bar_poses(n)
    idx = mech.joint_index
    a0, b0, c0, d0 = (mech.axes[idx[k]] for k in "ABCD")
    coupler_cos = float(np.dot(b0, c0))

    def closure(phi: np.ndarray, b: np.ndarray) -> np.ndarray:
        c = rotation_matrix(d0, phi[0]) @ c0
        return np.array([np.dot(b, c) - coupler_cos])

    def run() -> np.ndarray:
        phi = np.zeros(1)
        ratios = np.empty(n)
        for k in range(n):
            b = rotation_matrix(a0, theta[k]) @ b0
            phi = fsolve(closure, phi, args=(b,), xtol=1e-13)
            c = rotation_matrix(d0, phi[0]) @ c0
            axes = np.stack([a0, b, c, d0])
            _, _, vt = np.linalg.svd(loop_equations(mech, axes))
            x = vt[-1]
            # the rocker's rate relative to the ground is minus D's joint rate (D: rocker -> ground)
            ratios[k] = -x[idx["D"]] / x[idx["A"]]
        return ratios

    wall, cpu = best(run, 1)
    ratios = run()
    # the baseline is a correct analysis: its ratio is the batched one (rocker rate / crank rate)
    batched = sw.analyze_poses(mech, ref_axes)["ratio"]
    sign = np.sign(ref_axes[:, idx["D"], 0])  # the output pole is D's axis on the positive shell
    err = float(np.nanmax(np.abs(ratios * sign - batched)))
    return {"n": n, "wall": wall, "cpu": cpu, "check": err}


def bench_single_calls(number: int) -> list[dict[str, Any]]:
    """Latency of one call: ``spherikin.analyze`` on one pose (compiled single-pose path)
    and, for comparison, the NumPy reference (``analyze_pose(engine="numpy")``) on the same
    pose. Best of 7 repeats of `number` calls, after a warm-up call."""
    import timeit

    import spherikin
    from spherikin.analysis import analyze_pose, analyze_single_dof
    from spherikin.position import solve_inputs

    fb, r5, rr = (load_mechanism(n) for n in ("four-bar", "5r", "3-rrr"))
    moved = solve_inputs(fb, {"A": 0.3})
    cases = [
        ("analyze(four-bar)", lambda: spherikin.analyze(fb), lambda: analyze_pose(fb, engine="numpy"), 100e-6),
        ('analyze(four-bar, {"A": 0.3})', lambda: spherikin.analyze(fb, {"A": 0.3}),
         lambda: analyze_pose(fb, solve_inputs(fb, {"A": 0.3}), engine="numpy"), 100e-6),
        ("analyze_pose(four-bar, solved pose)", lambda: analyze_pose(fb, moved),
         lambda: analyze_pose(fb, moved, engine="numpy"), None),
        ("analyze_single_dof(four-bar)", lambda: analyze_single_dof(fb), None, None),
        ("analyze(5r)", lambda: spherikin.analyze(r5), lambda: analyze_pose(r5, engine="numpy"), None),
        ("analyze(3-rrr)", lambda: spherikin.analyze(rr), lambda: analyze_pose(rr, engine="numpy"), None),
    ]
    out = []
    for name, fast, ref, target in cases:
        row: dict[str, Any] = {"name": name, "target": target}
        for key, fun in (("fast", fast), ("ref", ref)):
            if fun is None:
                continue
            fun()
            n = number if key == "fast" else max(1, number // 20)
            row[key + "_wall"] = min(timeit.repeat(fun, number=n, repeat=7)) / n
            row[key + "_cpu"] = min(timeit.repeat(fun, number=n, repeat=7, timer=time.process_time)) / n
        out.append(row)
    return out


def single_call_lines(rows: list[dict[str, Any]]) -> list[str]:
    """The table of :func:`bench_single_calls`."""
    lines = [
        "## Single calls",
        "",
        "One pose per call from Python (best of 7 repeats, after a warm-up call); the reference is",
        "the NumPy path (`analyze_pose(..., engine=\"numpy\")`, with the continuation for inputs).",
        "",
        "| call | wall time | CPU time | calls/s (wall) | NumPy reference (wall) | speed-up | target | verdict |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        fw, fc = r["fast_wall"], r["fast_cpu"]
        ref = f"{r['ref_wall'] * 1e6:,.0f} us" if "ref_wall" in r else ""
        up = f"{r['ref_wall'] / fw:,.0f} x" if "ref_wall" in r else ""
        target = r["target"]
        goal = f"< {target * 1e6:.0f} us" if target else ""
        ok = verdict(fw, target, higher=False) if target else ""
        lines.append(f"| `{r['name']}` | {fw * 1e6:,.1f} us | {fc * 1e6:,.1f} us | {1 / fw:,.0f} | {ref} | {up} | "
                     f"{goal} | {ok} |")
    return lines + [""]


# ---------------------------------------------------------------------- the user's path: the command line
#: Spawns a command, waits for it and prints its wall time, CPU time, peak memory and
#: status: a small process between this one and the command, so that the command's peak
#: memory is its own (a child spawned from this process would count this one's pages).
_LAUNCHER = """import json, os, sys, time
quiet = [(os.POSIX_SPAWN_OPEN, 1, os.devnull, os.O_WRONLY, 0), (os.POSIX_SPAWN_OPEN, 2, os.devnull, os.O_WRONLY, 0)]
t0 = time.perf_counter()
pid = os.posix_spawn(sys.argv[1], sys.argv[1:], os.environ, file_actions=quiet)
_, status, usage = os.wait4(pid, 0)
print(json.dumps([time.perf_counter() - t0, usage.ru_utime + usage.ru_stime, usage.ru_maxrss, status]))
"""


def run_command(args: list[str]) -> dict[str, float]:
    """One ``spherikin`` command in a fresh process: its wall time, CPU time (user +
    system, all threads) and peak resident memory (kB), from the command's own rusage."""
    import json
    import sys

    exe = Path(sys.executable).with_name("spherikin")
    argv = [str(exe), *args] if exe.exists() else [sys.executable, "-c",
                                                    "import sys; from spherikin.cli import main; sys.exit(main())",
                                                    *args]
    done = subprocess.run([sys.executable, "-c", _LAUNCHER, *argv], capture_output=True, text=True, check=True)
    wall, cpu, rss, status = json.loads(done.stdout.strip().splitlines()[-1])
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"spherikin {' '.join(args)} failed (status {status})")
    return {"wall": wall, "cpu": cpu, "rss_kb": float(rss)}


def best_command(args: list[str], repeats: int) -> dict[str, float]:
    """The best wall and best CPU time of `repeats` runs, and the largest peak memory."""
    runs = [run_command(args) for _ in range(repeats)]
    return {"wall": min(r["wall"] for r in runs), "cpu": min(r["cpu"] for r in runs),
            "rss_kb": max(r["rss_kb"] for r in runs)}


def kernel_alone(mech: object, vec: np.ndarray) -> dict[str, float]:
    """``analyze_poses(mech, axes, engine="compiled")`` on the closed-form poses of the
    input vectors `vec` (the poses of the sweep), best of 3 (the poses are not timed)."""
    axes, _ = sw.Poser(mech).poses(vec)
    sw.analyze_poses(mech, axes[:4096], engine="compiled")
    wall, cpu = best(lambda: sw.analyze_poses(mech, axes, engine="compiled"))
    return {"n": float(len(axes.reshape(-1, *axes.shape[-2:]))), "wall": wall, "cpu": cpu}


#: The one-shot commands timed by :func:`bench_startup`, with their targets (seconds).
STARTUP = [
    (["--help"], 0.3),
    (["--version"], None),
    (["analyze", "four-bar"], 0.5),
    (["analyze", "four-bar", "--json"], None),
    (["analyze", "four-bar", "--input", "A=30"], None),
    (["analyze", "four-bar", "--engine", "compiled"], None),
    (["analyze", "3-rrr"], None),
]


def bench_startup(repeats: int = 5) -> list[dict[str, Any]]:
    """Start-up: each command of :data:`STARTUP` in a fresh process, best of `repeats`."""
    return [{"args": args, "target": target, **best_command(args, repeats)} for args, target in STARTUP]


def _wall_target(wall: float, target: float | None) -> str:
    """The target and verdict cells of a wall time with an upper bound (empty without one)."""
    return f"< {target:g} s | {verdict(wall, target, higher=False)}" if target else " | "


def startup_lines(rows: list[dict[str, Any]]) -> list[str]:
    """The table of :func:`bench_startup`."""
    lines = ["## Start-up", "",
             "A fresh process per command, its output discarded (best of the repeats; imports, the file's",
             "parsing and the analysis of one pose; `analyze` runs the NumPy reference unless",
             "`--engine compiled`, which loads numba and the compiled kernels from their cache).", "",
             "| command | wall time | CPU time | peak memory | target | verdict |",
             "| --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| `spherikin {' '.join(r['args'])}` | {r['wall']:.2f} s | {r['cpu']:.2f} s | "
                     f"{r['rss_kb'] / 1024:,.0f} MB | {_wall_target(r['wall'], r['target'])} |")
    return lines + [""]


#: The certifications timed by :func:`bench_certify`: the command's arguments and target (s).
CERTIFY = [
    (["four-bar", "--input", "A=-180:180"], 1.0),
    (["four-bar", "--input", "A=-180:180", "--types", "I"], None),
    (["5r", "--input", "A1=-40:40", "--input", "A2=-40:40"], 10.0),
    (["5r", "--input", "A1=0:80", "--input", "A2=-80:0"], None),
    (["3-rrr", "--input", "A1=-10:10", "--input", "A2=-10:10", "--input", "A3=-10:10"], None),
]


def bench_certify(repeats: int = 2) -> list[dict[str, Any]]:
    """``spherikin certify MECH --input ... --json --no-progress`` in a fresh process (best
    of `repeats`), with the verdict and the certificate's own ``seconds`` (the paving alone)."""
    import json
    import tempfile

    rows = []
    with tempfile.TemporaryDirectory(prefix="spherikin-bench-") as tmp:
        for args, target in CERTIFY:
            out = f"{tmp}/cert.json"
            run = best_command(["certify", *args, "--no-progress", "--out", out], repeats)
            data = json.loads(Path(out).read_text())
            rows.append({"args": args, "target": target, "verdict": data["verdict"],
                         "boxes": sum(len(data[k]) for k in ("free", "singular", "undecided", "unassembled")),
                         "paving": data["seconds"], **run})
    return rows


def certify_lines(rows: list[dict[str, Any]]) -> list[str]:
    """The table of :func:`bench_certify`."""
    lines = ["## Certification", "",
             "A fresh process per command (best of the repeats); `paving` is the certificate's own time",
             "(the proof and the witness search, without the start-up).", "",
             "| command | verdict | boxes | paving | wall time | CPU time | target | verdict |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| `spherikin certify {' '.join(r['args'])}` | {r['verdict']} | {r['boxes']:,} | "
                     f"{r['paving']:.2f} s | {r['wall']:.2f} s | {r['cpu']:.2f} s | "
                     f"{_wall_target(r['wall'], r['target'])} |")
    return lines + [""]


def bench_cli_sweep(samples: tuple[int, int] = (1_000_000, 4_000_000), repeats: int = 2) -> dict[str, Any]:
    """``spherikin sweep four-bar --input A=0:360:STEP --out FILE --no-progress`` for two
    numbers of samples; their difference (start-up, imports and the located poses cancel)
    against the kernel alone on the poses of the larger one."""
    import tempfile

    from spherikin.sweeps.grid import input_vectors

    mech = load_mechanism("four-bar")
    out: dict[str, Any] = {"runs": []}
    with tempfile.TemporaryDirectory(prefix="spherikin-bench-") as tmp:
        for n in samples:
            step = 360.0 / n
            spec = sw.spec_from_ranges({"A": (0.0, 360.0, step)})
            args = ["sweep", "four-bar", "--input", f"A=0:360:{step:g}", "--out", f"{tmp}/s.nc", "--no-progress"]
            run = best_command(args, repeats)
            run["n"] = float(spec.shape[0])
            run["step"] = step
            out["runs"].append(run)
        out["kernel"] = kernel_alone(mech, input_vectors(mech, spec))
    small, large = out["runs"]
    dn = large["n"] - small["n"]
    out["rate_wall"] = dn / (large["wall"] - small["wall"])
    out["rate_cpu"] = dn / (large["cpu"] - small["cpu"])
    out["kernel_rate_wall"] = out["kernel"]["n"] / out["kernel"]["wall"]
    out["kernel_rate_cpu"] = out["kernel"]["n"] / out["kernel"]["cpu"]
    return out


def bench_cli_map(repeats: int = 2) -> dict[str, Any]:
    """The 5R's 1001 x 1001 map with its curves: ``spherikin map 5r --input A1=-60:60:0.12
    --input A2=-60:60:0.12 --out FILE --no-progress`` in a fresh process, and
    :func:`spherikin.sweeps.run` in this process (to a file, the kernels' caches loaded),
    against the kernel alone on the map's poses."""
    import tempfile

    from spherikin.sweeps.grid import input_vectors

    mech = load_mechanism("5r")
    ranges = {"A1": (-60.0, 60.0, 0.12), "A2": (-60.0, 60.0, 0.12)}
    spec = sw.spec_from_ranges(ranges)
    out: dict[str, Any] = {"shape": spec.shape}
    with tempfile.TemporaryDirectory(prefix="spherikin-bench-") as tmp:
        args = ["map", "5r", "--input", "A1=-60:60:0.12", "--input", "A2=-60:60:0.12", "--out", f"{tmp}/m.nc",
                "--no-progress"]
        out["cli"] = best_command(args, repeats)
        sw.run(mech, sw.spec_from_ranges({"A1": (-10, 10, 0.5), "A2": (-10, 10, 0.5)}))  # load the caches
        found: dict[str, Any] = {}

        def in_process() -> None:
            path = Path(tmp) / "inproc.nc"
            if path.exists():
                path.unlink()
            found["ds"] = sw.run(mech, spec, path, curves=True)

        wall, cpu = best(in_process, repeats)
        out["in_process"] = {"wall": wall, "cpu": cpu, "curves": len(np.unique(found["ds"]["curve_id"].values))}
        found.clear()
    out["kernel"] = kernel_alone(mech, input_vectors(mech, spec))
    return out


def bench_scaling(sizes: tuple[int, ...] = (10**4, 10**5, 10**6, 10**7, 10**8)) -> list[dict[str, Any]]:
    """Time and peak memory as the work grows: ``spherikin sweep four-bar`` of n samples
    and ``spherikin map 5r`` of about n samples (sqrt(n) x sqrt(n), with its curves), a
    fresh process each, the file deleted after each run (a 10^8 sweep writes 15 GB)."""
    import math
    import tempfile

    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory(prefix="spherikin-bench-") as tmp:
        out = Path(tmp) / "s.nc"
        for n in sizes:
            step = 360.0 / (n - 1)
            side = round(math.sqrt(n))
            mstep = 120.0 / (side - 1)
            for kind, args in (
                ("sweep", ["sweep", "four-bar", "--input", f"A=0:360:{step!r}"]),
                ("map", ["map", "5r", "--input", f"A1=-60:60:{mstep!r}", "--input", f"A2=-60:60:{mstep!r}"]),
            ):
                run = run_command([*args, "--out", str(out), "--no-progress"])
                import netCDF4

                with netCDF4.Dataset(out) as nc:
                    samples = int(np.prod([len(nc.dimensions[d]) for d in nc.variables["type"].dimensions]))
                size = out.stat().st_size
                out.unlink()
                rows.append({"kind": kind, "samples": samples, "file_bytes": size, **run})
    return rows


def scaling_lines(rows: list[dict[str, Any]]) -> list[str]:
    lines = ["## Time linear, memory flat", "",
             "A fresh process per command (`--no-progress`, checkpoints every 10 s as by default); the file is",
             "deleted after each. Peak memory is the command's own resident set.", "",
             "| command | samples | wall time | CPU time | samples per second (wall) | peak memory | file | target |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        cmd = "`spherikin sweep four-bar`" if r["kind"] == "sweep" else "`spherikin map 5r` (with curves)"
        lines.append(f"| {cmd} | {r['samples']:,} | {r['wall']:.1f} s | {r['cpu']:.1f} s | "
                     f"{r['samples'] / r['wall']:,.0f} | {r['rss_kb'] / 1024:,.0f} MB | {r['file_bytes'] / 1e9:.2f} GB | "
                     f"{'< 1 GB: ' + verdict(r['rss_kb'] / 1024, 1024, higher=False) if r['samples'] >= 10**8 - 10**6 else ''} |")
    return lines + [""]


def cli_path_lines(sweep: dict[str, Any], grid: dict[str, Any]) -> list[str]:
    """The tables of :func:`bench_cli_sweep` and :func:`bench_cli_map`."""
    small, large = sweep["runs"]
    ratio_wall = sweep["rate_wall"] / sweep["kernel_rate_wall"]
    ratio_cpu = sweep["rate_cpu"] / sweep["kernel_rate_cpu"]
    lines = [
        "## The command line",
        "",
        "A fresh process per command (best of the repeats; CPU = user + system of all threads; memory =",
        "peak resident set). The sweep's rate is that of the difference of two sizes (start-up, imports,",
        "the located poses cancel); the kernel alone is `analyze_poses(mech, axes, engine=\"compiled\")`",
        "on the poses of the larger sweep.",
        "",
        "| run | samples | wall time | CPU time | peak memory |",
        "| --- | --- | --- | --- | --- |",
    ]
    for r in (small, large):
        lines.append(f"| `spherikin sweep four-bar --input A=0:360:{r['step']:g}` | {int(r['n']):,} | {r['wall']:.2f} s | "
                     f"{r['cpu']:.2f} s | {r['rss_kb'] / 1024:,.0f} MB |")
    k = sweep["kernel"]
    lines += [
        f"| kernel alone, the same poses | {int(k['n']):,} | {k['wall']:.2f} s | {k['cpu']:.2f} s | |",
        "",
        "| rate | command line (difference) | kernel alone | command line / kernel | target | verdict |",
        "| --- | --- | --- | --- | --- | --- |",
        (f"| samples per second (wall) | {sweep['rate_wall']:,.0f} | {sweep['kernel_rate_wall']:,.0f} | "
         f"{ratio_wall:.0%} | >= 80 % | {verdict(ratio_wall, 0.8)} |"),
        (f"| samples per CPU second | {sweep['rate_cpu']:,.0f} | {sweep['kernel_rate_cpu']:,.0f} | {ratio_cpu:.0%} | | |"),
        "",
        "| 5R map with its curves | grid | wall time | CPU time | peak memory | target | verdict |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    side = " x ".join(str(s) for s in grid["shape"])
    c, p, k = grid["cli"], grid["in_process"], grid["kernel"]
    lines += [
        (f"| `spherikin map 5r --input A1=-60:60:0.12 --input A2=-60:60:0.12` | {side} | {c['wall']:.2f} s | "
         f"{c['cpu']:.2f} s | {c['rss_kb'] / 1024:,.0f} MB | < 2 s | {verdict(c['wall'], 2.0, higher=False)} |"),
        (f"| `sweeps.run(..., curves=True)` in process ({p['curves']} curves) | {side} | {p['wall']:.2f} s | "
         f"{p['cpu']:.2f} s | | < 1 s | {verdict(p['wall'], 1.0, higher=False)} |"),
        f"| kernel alone, the map's poses | {side} | {k['wall']:.2f} s | {k['cpu']:.2f} s | | | |",
        "",
    ]
    return lines


def bench_serve(moves: int = 100) -> list[dict[str, Any]]:
    """Server time of a slider move of ``spherikin serve``.

    A drag of the first input in 0.5 degree steps (``moves`` requests, each pose solved
    from the file's pose on its branch, as the page asks): per mechanism the time of the
    handler's work (``/api/pose``: solve, analyse, draw, encode the JSON) and the round
    trip of the HTTP request to a uvicorn server on 127.0.0.1 (the server's time plus the
    local client's). Median, 90th percentile and maximum, milliseconds.
    """
    import json
    import statistics
    import threading
    import urllib.request

    import uvicorn

    from spherikin.serve import core, listen
    from spherikin.serve.app import create_app

    sock = listen("127.0.0.1", 0)
    port = sock.getsockname()[1]
    server = uvicorn.Server(uvicorn.Config(create_app(), log_level="warning", access_log=False, lifespan="off"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    while not server.started:
        time.sleep(0.05)

    def post(path: str, body: dict[str, Any]) -> bytes:
        req = urllib.request.Request(f"http://127.0.0.1:{port}{path}", data=json.dumps(body).encode(),
                                     headers={"Content-Type": "application/json"}, method="POST")
        with urllib.request.urlopen(req, timeout=300) as r:
            return r.read()

    def stats(ms: list[float]) -> dict[str, float]:
        q = sorted(ms)
        return {"median": statistics.median(q), "p90": q[int(0.9 * (len(q) - 1))], "max": q[-1]}

    rows = []
    try:
        for name, target in (("four-bar", 50.0), ("3-rrr", 100.0), ("5r", None)):
            info = json.loads(post("/api/mechanism", {"mechanism": name}))
            mech = core.mechanism(info["text"])
            first = mech.inputs[0]
            values = [0.5 * (k + 1) for k in range(moves)]
            for v in values[:5]:  # kernels loaded, caches filled
                post("/api/pose", {"mechanism": info["text"], "inputs": {first: v}, "view": info["view"]})
            work, cpu, trip = [], [], []
            for v in values:
                t0, c0 = time.perf_counter(), time.thread_time()
                json.dumps(core.pose(mech, {first: v}, None, info["view"]), allow_nan=False)
                work.append(1e3 * (time.perf_counter() - t0))
                cpu.append(1e3 * (time.thread_time() - c0))
            for v in values:
                t0 = time.perf_counter()
                post("/api/pose", {"mechanism": info["text"], "inputs": {first: v}, "view": info["view"]})
                trip.append(1e3 * (time.perf_counter() - t0))
            rows.append({"name": name, "moves": moves, "target": target, "work": stats(work), "cpu": stats(cpu),
                         "trip": stats(trip)})
    finally:
        server.should_exit = True
        thread.join(timeout=30)
    return rows


def serve_lines(rows: list[dict[str, Any]]) -> list[str]:
    lines = ["## spherikin serve: a slider move", "", f"Load average: {os.getloadavg()}.", "",
             ("| mechanism | moves | handler's CPU time: median / p90 / max | handler's wall time: median / p90 / max | "
              "HTTP round trip: median / p90 / max | target | verdict (p90 round trip) |"),
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        c, w, t = r["cpu"], r["work"], r["trip"]
        target = r["target"]
        lines.append(f"| {r['name']} | {r['moves']} | {c['median']:.1f} / {c['p90']:.1f} / {c['max']:.1f} ms | "
                     f"{w['median']:.1f} / {w['p90']:.1f} / {w['max']:.1f} ms | "
                     f"{t['median']:.1f} / {t['p90']:.1f} / {t['max']:.1f} ms | "
                     f"{f'< {target:g} ms' if target else '(none)'} | "
                     f"{verdict(t['p90'], target, higher=False) if target else ''} |")
    return lines + [""]


def bench_designs(side: int = 100, step: float = 1.0, workers: int = 2) -> dict[str, Any]:
    """Designs per second of a four-bar family grid (``spherikin design four-bar --dim ...``):
    `side` x `side` designs (crank 10..60, coupler 20..100 degrees, ground 60 and rocker 45
    held), each with its crank swept over -180:180 in `step` degrees (361 samples, 360
    steps, every singular pose located), on a LocalCluster of `workers` single-threaded
    workers (0: in this process)."""
    from distributed import Client, LocalCluster

    from spherikin import design_dims as dd

    dims = [f"crank=10:{10 + 50 * (side - 1) / side}:{50 / side}",
            f"coupler=20:{20 + 80 * (side - 1) / side}:{80 / side}"]
    spec, mech = dd.family_spec("four-bar", dims, ["rocker=45"], {"A": (-180.0, 180.0, step)})
    assert spec.shape == (side, side), spec.shape
    n = side * side
    if workers:
        with LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=None) as lc, Client(lc) as c:
            warm, _ = dd.family_spec("four-bar", ["crank=10:20:10"], ["rocker=45"], {"A": (-180.0, 180.0, step)})
            dd.run_family_design(warm, mech, None, scheduler=c, chunk=1)  # load the kernels in the workers
            t0 = time.perf_counter()
            ds = dd.run_family_design(spec, mech, None, scheduler=c, chunk=max(1, n // (workers * 32)))
            wall = time.perf_counter() - t0
    else:
        t0 = time.perf_counter()
        ds = dd.run_family_design(spec, mech, None, scheduler="inline", chunk=64)
        wall = time.perf_counter() - t0
    samples = len(spec.inputs[0].degrees)
    return {"designs": n, "samples": samples, "workers": workers, "wall": wall, "rate": n / wall,
            "valid": int(ds["valid"].values.sum()), "full_turns": int(ds["full_turn"].values.sum())}


def design_lines(r: dict[str, Any]) -> list[str]:
    where = f"a LocalCluster of {r['workers']} workers" if r["workers"] else "this process"
    return [(f"four-bar family design grid: {r['designs']:,} designs x {r['samples']} crank samples on {where}: "
             f"{r['wall']:.1f} s wall, {r['rate']:,.1f} designs/s ({r['valid']:,} valid, "
             f"{r['full_turns']:,} full turns)")]


def machine() -> str:
    def sh(cmd: list[str]) -> str:
        try:
            return subprocess.run(cmd, capture_output=True, text=True, check=False).stdout.strip()
        except OSError:
            return "(not available)"
    keep = ("Architecture", "CPU(s)", "Model name", "Thread(s) per core", "Core(s) per socket", "L1d cache",
            "L2 cache", "L3 cache")
    lscpu = "\n".join(line for line in sh(["lscpu"]).splitlines() if line.split(":")[0].strip() in keep)
    return f"{lscpu}\n\n$ uname -a\n{sh(['uname', '-a'])}\n\nload average at the start: {os.getloadavg()}"


def verdict(value: float, target: float, higher: bool = True) -> str:
    ok = value >= target if higher else value <= target
    if ok:
        return f"met ({value / target:.2f}x the target)" if higher else f"met ({target / value:.2f}x under)"
    return (f"NOT met: {value / target:.2f} of the target ({target / value:.2f}x short)" if higher
            else f"NOT met: {value / target:.2f}x the target")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="small sizes (a smoke test)")
    parser.add_argument("--serve", action="store_true", help="only the slider moves of spherikin serve (printed)")
    parser.add_argument("--designs", action="store_true",
                        help="only the designs per second of a 100 x 100 four-bar design grid, 360 crank steps (printed)")
    parser.add_argument("--workers", type=int, default=2, help="with --designs: LocalCluster workers (0: in-process)")
    parser.add_argument("--startup", action="store_true", help="only the start-up of one-shot commands (printed)")
    parser.add_argument("--certify", action="store_true", help="only the certifications (printed)")
    parser.add_argument("--scaling", action="store_true",
                        help="only time and peak memory of sweeps and maps from 10^4 to 10^8 samples (printed)")
    args = parser.parse_args()
    if args.certify:
        print("\n".join(certify_lines(bench_certify(1 if args.quick else 2))))
        return
    if args.startup:
        print("\n".join(startup_lines(bench_startup(1 if args.quick else 5))))
        return
    if args.scaling:
        print("\n".join(scaling_lines(bench_scaling((10**4, 10**5) if args.quick else (10**4, 10**5, 10**6, 10**7, 10**8)))))
        return
    if args.designs:
        print("\n".join(design_lines(bench_designs(20 if args.quick else 100, workers=args.workers))))
        return
    if args.serve:
        print("\n".join(serve_lines(bench_serve(30 if args.quick else 100))))
        return
    n4, n3, side, nb = (20_000, 5_000, 100, 500) if args.quick else (2_000_000, 200_000, 1000, 5_000)
    header = machine()
    fb = bench_four_bar(n4)
    rr = bench_3rrr(n3)
    mp = bench_map(side)
    bl = baseline(nb)
    single = bench_single_calls(200 if args.quick else 2000)
    cli_sweep = bench_cli_sweep((20_000, 80_000) if args.quick else (1_000_000, 4_000_000))
    cli_map = bench_cli_map(1 if args.quick else 2)
    startup = bench_startup(1 if args.quick else 5)
    certs = bench_certify(1 if args.quick else 2)
    rate_wall, rate_cpu = fb["n"] / fb["wall"], fb["n"] / fb["cpu"]
    pipeline_wall = fb["n"] / (fb["wall"] + fb["poses_wall"])
    base_rate = bl["n"] / bl["wall"]
    speedup = pipeline_wall / base_rate
    lines = [
        "# Benchmark results",
        "",
        (f"Date: {datetime.datetime.now(datetime.UTC).strftime('%Y-%m-%d %H:%M UTC')}; "
        f"Python {platform.python_version()}, NumPy {np.__version__}, numba "
        f"{'{}'.format(__import__('numba').__version__) if compiled.HAVE_NUMBA else 'not installed'}; "
        f"threads: {__import__('numba').get_num_threads() if compiled.HAVE_NUMBA else 1}."),
        "Made by `python benchmarks/bench.py` (the tables) and `python benchmarks/profile_kernel.py`.",
        "",
        "## Machine",
        "",
        "```",
        "$ lscpu (abridged)",
        header,
        "```",
        "",
        "## Results",
        "",
        "| benchmark | size | wall time | rate (wall) | CPU time | rate per CPU second | target | verdict |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
        (f"| four-bar, full batched analysis | {fb['n']:,} poses | {fb['wall']:.3f} s | {rate_wall:,.0f} poses/s | "
        f"{fb['cpu']:.3f} s | {rate_cpu:,.0f} poses/s | >= 2,000,000 poses/s | {verdict(rate_wall, 2e6)} |"),
        (f"| four-bar, closed-form poses of the same | {fb['n']:,} poses | {fb['poses_wall']:.3f} s | "
        f"{fb['n'] / fb['poses_wall']:,.0f} poses/s | {fb['poses_cpu']:.3f} s | {fb['n'] / fb['poses_cpu']:,.0f} poses/s | | |"),
        f"| four-bar, NumPy kernels (before) | | | {fb['numpy_rate']:,.0f} poses/s | | | | |",
        (f"| 3-RRR, full batched analysis | {rr['n']:,} poses | {rr['wall']:.3f} s | {rr['n'] / rr['wall']:,.0f} poses/s | "
        f"{rr['cpu']:.3f} s | {rr['n'] / rr['cpu']:,.0f} poses/s | (none) | |"),
        f"| 3-RRR, NumPy kernels (before) | | | {rr['numpy_rate']:,.0f} poses/s | | | | |",
        (f"| 5R map, poses + analysis of every point | {mp['side']} x {mp['side']} | {mp['grid_wall']:.2f} s | | "
        f"{mp['grid_cpu']:.2f} s | | < 2 s | {verdict(mp['grid_wall'], 2.0, higher=False)} |"),
        (f"| 5R map, the same + {int(mp['curves'])} traced curves | {mp['side']} x {mp['side']} | {mp['full_wall']:.2f} s | | "
        f"{mp['full_cpu']:.2f} s | | < 2 s | {verdict(mp['full_wall'], 2.0, higher=False)} |"),
        (f"| per-pose baseline (fsolve + SVD, Python loop) | {bl['n']:,} poses | {bl['wall']:.3f} s | "
        f"{base_rate:,.0f} poses/s | {bl['cpu']:.3f} s | | | |"),
        (f"| batched pipeline (closed-form poses + full analysis) | {fb['n']:,} poses | "
        f"{fb['wall'] + fb['poses_wall']:.3f} s | {pipeline_wall:,.0f} poses/s | | | >= 100 x the baseline | "
        f"{speedup:,.0f} x: {verdict(speedup, 100.0)} |"),
        "",
        f"The baseline's ratios agree with the batched ones to {bl['check']:.1e}.",
        "",
        *single_call_lines(single),
        *cli_path_lines(cli_sweep, cli_map),
        *startup_lines(startup),
        *certify_lines(certs),
    ]
    (HERE / "RESULTS.md").write_text("\n".join(lines) + "\n" + KEPT + "\n" + kept_text(HERE / "RESULTS.md"))
    print("\n".join(lines))


#: The line after the tables this script writes; what follows it in RESULTS.md (the
#: notes, the earlier measurements) is kept when the tables are written anew.
KEPT = "<!-- Above: written by benchmarks/bench.py. Below: notes and earlier measurements, kept. -->"


def kept_text(path: Path) -> str:
    """What RESULTS.md holds after :data:`KEPT` (all of it after its first table section
    where the line is not there yet)."""
    if not path.exists():
        return ""
    text = path.read_text()
    if KEPT in text:
        return text.split(KEPT, 1)[1].lstrip("\n")
    at = text.find("\n## ", text.find("## Results"))
    return text[at + 1:] if at >= 0 else ""


if __name__ == "__main__":
    main()
