"""A/B timing of two source trees of spherikin on this machine, through the user's paths.

Usage::

    git worktree add /tmp/before <commit>
    python benchmarks/ab.py --before /tmp/before/src [--rounds 3]

Each measurement runs in a fresh interpreter, alternating the two trees round by round
(so that the machine's load falls on both alike); the table gives the median of the
rounds. Measured: the command line (``sweep``, ``map``, ``--help``), and in Python the
batched analysis of 2 million four-bar poses and one ``analyze`` call. The numba caches
are warmed by a first untimed run of each tree.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
AFTER = HERE.parent / "src"

#: Code run in a fresh interpreter with the tree's ``src`` first on sys.path.
PROBE = r'''
import sys, time, json
src = sys.argv[1]
sys.path[:] = [src] + [p for p in sys.path if not p.endswith("/src")]
kind = sys.argv[2]
t0 = time.perf_counter()
if kind == "cli":
    from spherikin.cli import main
    rc = main(sys.argv[3:])
    assert rc == 0, rc
    print(json.dumps({"s": time.perf_counter() - t0}))
elif kind == "batch":
    import numpy as np
    from spherikin.spec import load_mechanism
    try:
        from spherikin.backends import analyze_poses
        from spherikin.backends import compiled as cf
    except ImportError:
        from spherikin.sweep import analyze_poses
        from spherikin import fastpath as cf
    mech = load_mechanism("four-bar")
    vals = np.random.default_rng(0).uniform(-np.pi, np.pi, (2_000_000, 1))
    axes, _ = cf.closed_form_poses(mech, vals, cf.file_mode(mech))
    axes = axes[np.all(np.isfinite(axes), axis=(1, 2))]
    analyze_poses(mech, axes[:5000], engine="compiled")
    times = []
    for _ in range(3):
        t = time.perf_counter(); analyze_poses(mech, axes, engine="compiled"); times.append(time.perf_counter() - t)
    print(json.dumps({"rate": len(axes) / min(times)}))
elif kind == "single":
    from spherikin.spec import load_mechanism
    from spherikin.analysis import analyze_pose
    mech = load_mechanism("four-bar")
    analyze_pose(mech)
    t = time.perf_counter()
    for _ in range(300):
        analyze_pose(mech)
    print(json.dumps({"ms": (time.perf_counter() - t) / 300 * 1e3}))
'''

CASES = [
    ("sweep four-bar, 1,000,001 samples (CLI, s)", "cli", "s",
     ["sweep", "four-bar", "--input", "A=0:360:0.00036", "--out", "/tmp/ab-sweep.nc", "--no-progress"]),
    ("map 5r, 1001 x 1001 with curves (CLI, s)", "cli", "s",
     ["map", "5r", "--input", "A1=-180:180:0.36", "--input", "A2=-180:180:0.36", "--out", "/tmp/ab-map.nc",
      "--no-progress"]),
    ("spherikin --help (CLI, s)", "cli", "s", ["--help"]),
    ("four-bar batched analysis (API, poses/s)", "batch", "rate", []),
    ("one analyze_pose of the four-bar (API, ms)", "single", "ms", []),
]


def run(src: Path, kind: str, key: str, args: list[str]) -> float:
    out = subprocess.run([sys.executable, "-c", PROBE, str(src), kind, *args], capture_output=True, text=True,
                         check=True).stdout.strip().splitlines()[-1]
    return float(json.loads(out)[key])


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--before", type=Path, required=True, help="the src folder of the other tree")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    trees = {"before": args.before.resolve(), "after": AFTER}
    for tree in trees.values():  # warm the numba caches of both trees
        run(tree, "batch", "rate", [])
    results: dict[str, dict[str, list[float]]] = {c[0]: {"before": [], "after": []} for c in CASES}
    for _ in range(args.rounds):
        for name, kind, key, cli_args in CASES:
            for label, tree in trees.items():
                results[name][label].append(run(tree, kind, key, cli_args))
    print("| measurement | before (median) | after (median) | after / before |")
    print("| --- | --- | --- | --- |")
    for name, by in results.items():
        b, a = statistics.median(by["before"]), statistics.median(by["after"])
        print(f"| {name} | {b:,.3g} | {a:,.3g} | {a / b:.2f} |")


if __name__ == "__main__":
    main()
