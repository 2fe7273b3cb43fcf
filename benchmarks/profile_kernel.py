"""Profile of the compiled analysis kernel: where the time of a pose goes, what bounds it.

Run: ``python benchmarks/profile_kernel.py [--poses N] [--mechanisms four-bar,5r,3-rrr]``.

For each mechanism (the four-bar on closed-form poses of a crank turn, the 5R on a grid
of closed-form poses, the 3-RRR on poses around its file's pose, as ``bench.py`` makes
them) it prints

* the time per pose of the kernel on one thread (CPU time, best of seven), with its
  steps switched on one by one: a copy of ``compiled._analyze_block`` whose steps are
  guarded by a bit mask (the base is loading the block, the constraint matrix, its QR,
  the null space and, for n-dof, the bounds of the sub-mechanisms' ranks);
* the share of poses handed to the reference (not certified);
* the rates of ``analyze_poses(engine="compiled")`` on one and on two threads, wall and
  CPU time (the machine may be shared: the load average is printed);
* the memory the kernel reads and writes per pose, against its time.
"""

from __future__ import annotations

import argparse
import inspect
import os
import textwrap
import time
from typing import Any

import numpy as np

from spherikin.backends import analyze_poses, compiled
from spherikin.backends.plan import analysis_plan
from spherikin.spec import load_mechanism
from spherikin.tolerances import TOL

#: The steps, their bit and the statement of ``_analyze_block`` each guards (a call,
#: an ``if`` or a ``for`` whose first line is given).
STEPS = (
    ("Kennedy construction", 1, "kennedy_lanes(s, nb,"),
    ("six poles, relation, measures", 2, "for t in range(6):"),
    ("", 2, "relation_lanes(nb,"),
    ("rank_II of the sub-mechanisms", 4, "if cnt:\n                for j in range(n_j):"),
    ("rank_I of the sub-mechanisms", 8, "if cnt:\n                _output_rows("),
    ("rank truth of the whole (n-dof)", 16, "if n_sub > 1:\n            # rank truth of the whole"),
    ("outputs", 32, "_write_block(e0,"),
)


def staged_block() -> Any:
    """``compiled._analyze_block`` with a first argument ``stage``: a step runs where its
    bit is set."""
    from numba import njit

    src = textwrap.dedent(inspect.getsource(compiled._analyze_block.py_func))
    src = src.replace("@njit\n", "", 1).replace("def _analyze_block(start: int,", "def _staged(stage: int, start: int,")
    for _name, bit, anchor in STEPS:
        lines = anchor.split("\n")
        at = src.find(lines[0])
        if at < 0 or (len(lines) > 1 and anchor not in src):
            raise SystemExit(f"profile_kernel: the step {anchor!r} is no longer in compiled._analyze_block")
        if lines[0].startswith("if "):
            src = src.replace(anchor, anchor.replace("if ", f"if (stage & {bit}) and ", 1), 1)
        elif lines[0].startswith("for t in range(6)"):
            src = src.replace(anchor, f"for t in range(6 if stage & {bit} else 0):", 1)
        else:
            src = src.replace(anchor, f"if stage & {bit}: {anchor}", 1)
    scope = dict(vars(compiled))
    exec(compile(src, "<staged _analyze_block>", "exec"), scope)  # noqa: S102 (the kernel's own source)
    return njit(error_model="numpy")(scope["_staged"])


def poses(name: str, n: int) -> tuple[Any, np.ndarray]:
    mech = load_mechanism(name)
    if name == "four-bar":
        axes, _ = compiled.closed_form_poses(mech, np.linspace(0, 2 * np.pi, n)[:, None], compiled.file_mode(mech))
    elif name == "5r":
        side = round(np.sqrt(n))
        g = np.linspace(-np.pi, np.pi, side, endpoint=False)
        a, b = np.meshgrid(g, g, indexing="ij")
        vals = np.stack([a.ravel(), b.ravel()], -1)
        axes, _ = compiled.closed_form_poses(mech, vals, compiled.file_mode(mech) or 0)
    else:
        rng = np.random.default_rng(0)
        axes = mech.axes + 0.05 * rng.normal(size=(n, *mech.axes.shape))
        axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    return mech, axes


def profile(name: str, n: int, staged: Any) -> list[str]:
    import numba

    mech, axes = poses(name, n)
    tables = compiled.plan_tables(analysis_plan(mech))
    assert tables is not None
    n = len(axes)
    n_in = len(mech.inputs)
    vals = np.empty((compiled.ROW_SUB + n_in, n))
    codes = np.empty((2, n), np.int8)
    w = np.empty((0, 3, n_in))
    cert = np.empty(n, np.bool_)
    ok = np.empty(n, np.bool_)
    args = (axes, np.ascontiguousarray(mech.axes), *tables, TOL, True, vals, codes, w, cert, ok)
    staged(63, 0, min(n, 1000), *args)
    masks = [(0, "base: load, C^T, QR, null space, bounds")]
    acc = 0
    for label, bit, _anchor in STEPS:
        acc |= bit
        if label:
            masks.append((acc, f"+ {label}"))
    best: dict[int, float] = {}
    for _ in range(7):
        for mask, _label in masks:
            t = time.process_time()
            staged(mask, 0, n, *args)
            best[mask] = min(best.get(mask, np.inf), time.process_time() - t)
    handed = int((ok & ~cert).sum())
    lines = [(f"### {name}: {n:,} poses, {int(ok.sum()):,} assembled, {handed:,} handed to the "
              f"reference ({handed / max(int(ok.sum()), 1):.2%})"), "",
             "| kernel on one thread | ns per pose (CPU) | the step alone |", "| --- | --- | --- |"]
    prev = 0.0
    for mask, label in masks:
        ns = best[mask] / n * 1e9
        lines.append(f"| {label} | {ns:.0f} | {ns - prev:+.0f} |")
        prev = ns
    full = best[63] / n
    bytes_per_pose = axes[0].nbytes + vals.shape[0] * 8 + 2 + 2
    lines += ["", (f"Memory: {bytes_per_pose} bytes per pose in and out, {bytes_per_pose / full / 1e9:.2f} GB/s at "
                   "this speed on one thread."), "",
              "| analyze_poses | threads | wall (poses/s) | CPU (poses/s) | load |", "| --- | --- | --- | --- | --- |"]
    analyze_poses(mech, axes[:4096], engine="compiled")
    threads = numba.get_num_threads()
    for nt in sorted({1, threads}):
        numba.set_num_threads(nt)
        bw = bc = np.inf
        for _ in range(5):
            t, c = time.perf_counter(), time.process_time()
            analyze_poses(mech, axes, engine="compiled")
            bw, bc = min(bw, time.perf_counter() - t), min(bc, time.process_time() - c)
        lines.append(f"| | {nt} | {n / bw:,.0f} | {n / bc:,.0f} | {os.getloadavg()[0]:.1f} |")
    numba.set_num_threads(threads)
    return lines


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--poses", type=int, default=1_000_000, help="four-bar and 5R poses (3-RRR: a quarter)")
    parser.add_argument("--mechanisms", default="four-bar,5r,3-rrr")
    args = parser.parse_args()
    if not compiled.HAVE_NUMBA:
        raise SystemExit("profile_kernel: numba is not installed")
    staged = staged_block()
    out = [f"load average at the start: {os.getloadavg()}", ""]
    for name in args.mechanisms.split(","):
        out += profile(name, args.poses if name != "3-rrr" else args.poses // 4, staged) + [""]
    print("\n".join(out))


if __name__ == "__main__":
    main()
