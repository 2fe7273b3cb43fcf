"""The public API at the top level: ``import spherikin`` and one name per task.

Each entry point is checked against the command line (which users and tools read) and,
where it computes something new, against an independent computation.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

import spherikin
from compare import same_json
from spherikin import geometry
from spherikin.cli import main
from spherikin.spec import builtin_names


def test_namespace_is_the_documented_one() -> None:
    assert isinstance(spherikin.__version__, str) and spherikin.__version__
    for name in spherikin.__all__:
        assert getattr(spherikin, name) is not None, name
    assert set(dir(spherikin)) == set(spherikin.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        spherikin.nothing  # noqa: B018


def test_import_is_light() -> None:
    """``import spherikin`` loads none of the heavy dependencies (the CLI starts fast)."""
    code = "import sys, spherikin; print(sorted(m for m in ('numba', 'xarray', 'dask', 'scipy', 'matplotlib') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.parametrize("name", builtin_names())
def test_analyze_as_dict_is_the_cli_json(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    mech = spherikin.load_mechanism(name)
    first = mech.inputs[0]
    for inputs, argv in (({}, []), ({first: math.radians(12.0)}, ["--input", f"{first}=12"])):
        assert main(["analyze", name, "--json", *argv]) == 0
        cli = json.loads(capsys.readouterr().out)
        # the command runs the NumPy reference: its JSON is that engine's, exactly ...
        api = json.loads(json.dumps(spherikin.analyze(mech, inputs, engine="numpy").as_dict()))
        assert api == cli
        # ... and the compiled engine's (the API's default) to rounding, with the same decisions
        assert main(["analyze", name, "--json", "--engine", "compiled", *argv]) == 0
        compiled = json.loads(capsys.readouterr().out)
        assert compiled == json.loads(json.dumps(spherikin.analyze(mech, inputs).as_dict()))
        same_json(cli, compiled, name, 1e-9)


def _signed_angle(u: np.ndarray, v: np.ndarray, axis: np.ndarray) -> float:
    """Angle of v from u about `axis` (right-handed), both projected on its plane."""
    pu, pv = u - (u @ axis) * axis, v - (v @ axis) * axis
    return math.atan2(float(np.cross(pu, pv) @ axis), float(pu @ pv))


def test_trace_ratio_is_the_derivative_of_the_output_angle() -> None:
    """Along a traced four-bar path, the ratio at each step equals the central finite
    difference of the rocker's angle about P_ok (D on the positive shell)."""
    mech = spherikin.load_mechanism("four-bar")
    h = 1e-5
    centres = np.radians(np.arange(-60.0, 61.0, 15.0))
    path = np.sort(np.concatenate([centres - h, centres, centres + h]))
    result = spherikin.trace(mech, {"A": path})
    assert all(result.path.reached) and set(result.type) == {"none"}
    j = mech.joint_index
    axes = result.path.axes
    p_ok = geometry.to_positive_shell(mech.axes[j["D"]])
    for k in range(1, len(path) - 1, 3):
        psi = _signed_angle(axes[k - 1, j["C"]], axes[k + 1, j["C"]], p_ok)
        fd = psi / (path[k + 1] - path[k - 1])
        assert result.ratio[k] == pytest.approx(fd, rel=1e-6, abs=1e-8)
        assert result.ratio[k] == pytest.approx(spherikin.analyze(mech, {"A": float(path[k])}).ratio, rel=1e-9)


def test_solve_pose_and_modes() -> None:
    mech = spherikin.load_mechanism("four-bar")
    sol = spherikin.solve_pose(mech, {"A": 0.3})
    assert sol.success
    modes = spherikin.modes(mech, {"A": 0.3})
    assert len(modes) == 2  # a four-bar assembles in two modes where it assembles
    assert min(np.max(np.abs(m - sol.axes)) for m in modes.axes) < 1e-9


def test_sweep_and_map_equal_the_cli(tmp_path) -> None:
    mech = spherikin.load_mechanism("four-bar")
    out = tmp_path / "cli.nc"
    assert main(["sweep", "four-bar", "--input", "A=-90:90:5", "--out", str(out), "--no-progress"]) == 0
    api = spherikin.sweep(mech, {"A": (-90, 90, 5)}, degrees=True)
    radians = spherikin.sweep(mech, {"A": tuple(np.radians((-90.0, 90.0, 5.0)))})
    with xr.open_dataset(out) as cli:
        for name in ("ratio", "type", "measure_8a", "measure_rank_II"):
            np.testing.assert_allclose(api[name].values, cli[name].values, rtol=1e-12, equal_nan=True)
            np.testing.assert_allclose(radians[name].values, cli[name].values, rtol=1e-9, atol=1e-12, equal_nan=True)
    five = spherikin.load_mechanism("5r")
    ds = spherikin.map(five, {"A1": (-10, 10, 5), "A2": (-10, 10, 5)}, degrees=True, curves=False)
    assert ds["type"].shape == (5, 5)
    with pytest.raises(spherikin.InputError, match="a map sweeps two inputs"):
        spherikin.map(five, {"A1": (-10, 10, 5)}, degrees=True)


def test_design_equals_the_cli(tmp_path) -> None:
    out = tmp_path / "d.nc"
    args = ["design", "four-bar", "--param", "B.polar=28:32:2", "--input", "A=-180:180:10",
            "--scheduler", "inline", "--out", str(out), "--no-progress"]
    assert main(args) == 0
    api = spherikin.design(spherikin.load_mechanism("four-bar"), {"B.polar": (28, 32, 2)}, {"A": (-180, 180, 10)},
                           degrees=True)
    with xr.open_dataset(out) as cli:
        for name in cli.data_vars:
            if cli[name].dtype.kind == "f":
                np.testing.assert_allclose(api[name].values, cli[name].values, equal_nan=True, err_msg=name)
            else:
                assert (api[name].values == cli[name].values).all(), name


def _python_blocks(path) -> list[str]:
    import re

    return re.findall(r"```python\n(.*?)```", path.read_text(encoding="utf-8"), flags=re.DOTALL)


@pytest.mark.parametrize("doc", ["README.md", "docs/tutorial.md"])
def test_python_examples_of_the_docs_run_on_the_public_names_only(doc: str, tmp_path, monkeypatch) -> None:
    import re
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / doc
    blocks = _python_blocks(path)
    assert blocks, f"{doc} has no Python example"
    monkeypatch.chdir(tmp_path)
    for code in blocks:
        # only `import spherikin` and its top-level names: no submodule paths
        assert not re.search(r"from spherikin[.\w]* import|import spherikin\.", code), code
        used = set(re.findall(r"\bspherikin\.(\w+)", code))
        assert used <= set(spherikin.__all__), used - set(spherikin.__all__)
        exec(compile(code, doc, "exec"), {})  # noqa: S102 - the docs' own examples
