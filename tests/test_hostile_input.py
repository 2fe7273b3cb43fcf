"""Hostile input: files, names, sizes and arguments built to exhaust, confuse or destroy.

Each case through the command line gives exit status 2 (or the documented status), one
error line, no traceback and no output file; each misuse of the Python API raises a
:class:`~spherikin.errors.SpherikinError` (the bad-input ones also ``ValueError``) that
says what was expected and what was got. The catalogue of ordinary bad input is in
``tests/test_catalogue.py``; the output side (full disks, long names, output over input,
figures byte for byte) is in ``tests/test_hostile_output.py``.
"""

from __future__ import annotations

import copy
import json
import math
import re
from pathlib import Path
from typing import Any, Self

import numpy as np
import pytest
import yaml

from randmech import four_bar_file
from spherikin import checks
from spherikin.cli import main, printable
from spherikin.errors import InputError, SpecError, SpherikinError
from spherikin.spec import load_file, load_mechanism, mechanism_from_dict, parse_text

BASE: dict[str, Any] = four_bar_file("hostile four-bar")
BASE_YAML = yaml.safe_dump(BASE, sort_keys=False)
OUT_NC = "{tmp}/out.nc"


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    capsys.readouterr()
    status = main(args)
    out, err = capsys.readouterr()
    return status, out, err


def one_error(status: int, out: str, err: str, pattern: str, code: int = 2) -> str:
    """The one error line (after ``error: ``), checked: `code`, nothing on stdout, no traceback."""
    assert status == code, (status, out, err)
    assert out == "", out
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "\x1b" not in err, "no raw escape sequence reaches the terminal"
    assert re.search(pattern, lines[0]), (pattern, lines[0])
    return lines[0][len("error: "):]


def with_joint_a_named(name: str) -> dict[str, Any]:
    """BASE with joint A (the input) renamed."""
    data = copy.deepcopy(BASE)
    data["joints"][0]["name"] = name
    data["inputs"] = [{"joint": name}]
    return data


COMMANDS = {
    "analyze": ("analyze", "{file}", "--json"),
    "trace": ("trace", "{file}", "--input", "A=0:10:5"),
    "sweep": ("sweep", "{file}", "--input", "A=0:10:5", "--out", OUT_NC, "--no-progress"),
    "plot": ("plot", "{file}", "--out", "{tmp}/f.png"),
}


def run_file(command: str, content: str | bytes, tmp_path: Path, capsys: pytest.CaptureFixture[str],
             suffix: str = ".yaml") -> tuple[int, str, str, Path, Path]:
    file = tmp_path / f"mech{suffix}"
    if isinstance(content, bytes):
        file.write_bytes(content)
    else:
        file.write_text(content, encoding="utf-8", errors="surrogatepass")
    tmp = tmp_path / "work"
    tmp.mkdir(exist_ok=True)
    args = [a.replace("{file}", str(file)).replace("{tmp}", str(tmp)) for a in COMMANDS[command]]
    status, out, err = run_cli(args, capsys)
    return status, out, err, file, tmp


# ---------------------------------------------------------------------- alias bombs
def _laughs(levels: int = 9, width: int = 9) -> str:
    """A "billion laughs" as one flow value: each level a list of `width` aliases of the last."""
    parts = [f"&l0 [{', '.join(['lol'] * width)}]"]
    parts += [f"&l{k} [{', '.join([f'*l{k - 1}'] * width)}]" for k in range(1, levels)]
    return "[" + ", ".join(parts) + "]"


def _bomb_in(where: str) -> str:
    """BASE with a billion laughs as the value of the field `where`."""
    data = copy.deepcopy(BASE)
    if where == "axis":
        data["joints"][1]["axis"] = "BOMB"
    elif where == "links of a joint":
        data["joints"][2]["links"] = "BOMB"
    else:
        data[where] = "BOMB"
    return yaml.safe_dump(data, sort_keys=False, width=10**6).replace("BOMB", _laughs())


@pytest.mark.parametrize("where", ["axis", "description", "links of a joint", "output", "spherikin"])
@pytest.mark.parametrize("command", ["analyze", "sweep"])
def test_an_alias_bomb_is_refused_while_it_is_read(where: str, command: str, tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    text = _bomb_in(where)
    assert len(text) < 2000
    status, out, err, file, tmp = run_file(command, text, tmp_path, capsys)
    one_error(status, out, err, re.escape(str(file)) + r": invalid YAML: the document holds more than "
              r"200,000 values once its aliases are expanded, the limit at line \d+, column \d+$")
    assert not list(tmp.glob("*"))


def test_the_count_of_expanded_values_matches_the_documents_size() -> None:
    """Just below the budget is read, just above refused: a mapping of k + 1 keys whose
    first value is an anchored list of n values and the others aliases of it holds
    1 + (k + 1) + (n + 1)(k + 1) values with the aliases expanded."""
    n = 999

    def doc(k: int) -> str:
        return f"a: &a [{', '.join(['0'] * n)}]\n" + "".join(f"b{i}: *a\n" for i in range(k))

    def count(k: int) -> int:
        return 1 + (1 + k) + (n + 1) * (1 + k)

    k_in = max(k for k in range(400) if count(k) <= checks.MAX_NODES)
    parsed = parse_text(doc(k_in), "ok.yaml")
    assert len(parsed) == k_in + 1 and parsed["b0"] is parsed["a"]  # aliases refer, they do not copy
    with pytest.raises(SpecError, match="more than 200,000 values"):
        parse_text(doc(k_in + 1), "bomb.yaml")


def test_a_recursive_alias_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err, _file, _ = run_file("analyze", BASE_YAML + "x: &r [a, *r]\n", tmp_path, capsys)
    one_error(status, out, err, r"invalid YAML: the alias \*r is inside its own anchor \(a recursive structure\)")


def test_ordinary_anchors_still_load(tmp_path: Path) -> None:
    text = yaml.safe_dump(BASE, sort_keys=False)
    assert "frame: ground\n" in text and "- ground\n" in text
    text = text.replace("frame: ground\n", "").replace("- ground\n", "- &g ground\n", 1)
    text = text.replace("joints:\n", "frame: *g\njoints:\n", 1)
    file = tmp_path / "anchored.yaml"
    file.write_text(text, encoding="utf-8")
    mech = load_file(file)
    assert mech.frame == "ground" and mech.joints == mechanism_from_dict(BASE).joints


# ---------------------------------------------------------------------- non-list types
@pytest.mark.parametrize("field, value, got", [
    ("links", "!!set {ground, crank, coupler, rocker}", r"a set \(YAML !!set: it has no order\)"),
    ("inputs", "!!set {A}", r"a set"),
    ("description", "!!binary aGVsbG8=", r"binary data \(YAML !!binary\)"),
    ("name", "2001-12-14t21:59:43.10-05:00", r"a timestamp"),
    ("links", "!!omap [ground: 1, crank: 2]", r"a pair \(YAML !!omap or !!pairs\)"),
])
def test_sets_and_other_non_list_types_are_refused_where_they_stand(field: str, value: str, got: str, tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    data = copy.deepcopy(BASE)
    data[field] = "VALUE"
    text = yaml.safe_dump(data, sort_keys=False).replace("VALUE", value)
    status, out, err, file, tmp = run_file("sweep", text, tmp_path, capsys)
    one_error(status, out, err, re.escape(f"{file}: {field}") + r"(\[\d+\])?: expected a list, mapping, string or "
              r"number, got " + got)
    assert not list(tmp.glob("*"))


def test_a_set_inside_a_joint_is_named_by_its_field(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = copy.deepcopy(BASE)
    data["joints"][2]["links"] = "VALUE"
    text = yaml.safe_dump(data, sort_keys=False).replace("VALUE", "!!set {coupler, rocker}")
    status, out, err, file, _ = run_file("analyze", text, tmp_path, capsys)
    one_error(status, out, err, re.escape(f"{file}: joints[2].links: expected a list") + r".*got a set")


def test_a_top_level_set_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err, file, _ = run_file("analyze", "!!set {spherikin, frame}\n", tmp_path, capsys)
    one_error(status, out, err, re.escape(str(file)) + r": expected a mapping at the top level, got a set")


# ---------------------------------------------------------------------- names
BAD_JOINT_NAMES = {
    "a slash": ("A/B", r"expected a joint name of ASCII letters, digits, '_' and '-'"),
    "brackets": ("[A]", r"expected a joint name of ASCII letters"),
    "a plus first": ("+A", r"expected a joint name of ASCII letters"),
    "a dot": ("A.1", r"expected a joint name of ASCII letters"),
    "a comma": ("A,B", r"expected a joint name of ASCII letters"),
    "a space inside": ("A 1", r"expected a joint name of ASCII letters"),
    "300 characters": ("A" * 300, r"300 characters long; names have at most 64"),
    "an escape sequence": ("A\x1b[31m", r"contains the control character U\+001B; names are printable text"),
    "a tab": ("A\tB", r"contains the control character U\+0009"),
    "a lone surrogate": ("A\ud800", r"expected text, got a string with a lone surrogate"),
    **{f"the variable {v}": (v, r"is the name of a variable of the sweep and map files")
       for v in ("ratio", "type", "computed", "measure_8a", "singular", "curve_point", "angle_B", "xyz")},
}


@pytest.mark.parametrize("case", sorted(BAD_JOINT_NAMES))
def test_a_joint_name_no_output_can_hold_is_refused_at_load(case: str, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    name, rule = BAD_JOINT_NAMES[case]
    text = json.dumps(with_joint_a_named(name))  # JSON: any string, lone surrogates included
    status, out, err, file, tmp = run_file("sweep", text, tmp_path, capsys, suffix=".json")
    one_error(status, out, err, re.escape(f"{file}: joints[0].name: ") + r"(joint name .*: )?" + rule)
    assert not list(tmp.glob("*")), "refused before any work: no file"


@pytest.mark.parametrize("where, name, rule", [
    ("links[2]", "coup,ler", r"contains a comma"),
    ("links[2]", "coupler\x1b]0;owned\x07", r"contains the control character U\+001B"),
    ("links[2]", "c" * 65, r"65 characters long"),
    ("links[2]", " coupler", r"starts or ends with a space"),
    ("name", "four\x1b[2Jbar", r"contains the control character U\+001B"),
])
def test_link_and_mechanism_names_are_printable_and_short(where: str, name: str, rule: str, tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    data = copy.deepcopy(BASE)
    if where == "name":
        data["name"] = name
    else:
        old = data["links"][2]
        data["links"][2] = name
        for joint in data["joints"]:
            joint["links"] = [name if n == old else n for n in joint["links"]]
        if data["output"]["link"] == old:
            data["output"]["link"] = name
    status, out, err, file, _ = run_file("trace", json.dumps(data), tmp_path, capsys, suffix=".json")
    one_error(status, out, err, re.escape(f"{file}: {where}: ") + r".*" + rule)


def test_names_within_the_rules_go_through_every_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Hyphens, underscores, markup-like link names: the sweep file, the CSV, the figure."""
    data = with_joint_a_named("in_put-1")
    file = tmp_path / "ok.json"
    file.write_text(json.dumps(data), encoding="utf-8")
    for args in (["sweep", str(file), "--input", "in_put-1=0:10:5", "--out", str(tmp_path / "s.nc"), "--no-progress"],
                 ["trace", str(file), "--input", "in_put-1=0:10:5", "--out", str(tmp_path / "t.csv")]):
        status, _, err = run_cli(args, capsys)
        assert status == 0, err
    import xarray as xr

    with xr.open_dataset(tmp_path / "s.nc") as ds:
        assert "in_put-1" in ds.dims and "angle_in_put-1" in ds


def test_the_reserved_names_cover_every_variable_of_the_sweep_and_map_files(tmp_path: Path,
                                                                           capsys: pytest.CaptureFixture[str]) -> None:
    """Every variable and dimension of real files that is not a swept input's coordinate
    is reserved, or begins like the variables named after joints: so no input joint can
    take the name of another variable."""
    import xarray as xr

    runs = [(["sweep", "four-bar", "--input", "A=-180:180:30", "--trace-point", "coupler:1,0.2,0.1"], {"A"}),
            (["map", "5r", "--input", "A1=-20:20:10", "--input", "A2=-20:20:10"], {"A1", "A2"})]
    for k, (args, inputs) in enumerate(runs):
        out = tmp_path / f"d{k}.nc"
        status, _, err = run_cli([*args, "--out", str(out), "--no-progress"], capsys)
        assert status == 0, err
        with xr.open_dataset(out) as ds:
            names = set(ds.variables) | set(ds.dims)
        for name in names - inputs:
            assert name in checks.RESERVED_NAMES or name.startswith(checks.RESERVED_PREFIXES), name
            assert checks.name_problem(name, "joint") is not None


def test_escape_sequences_in_a_message_are_shown_escaped(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A name that the loader refuses is quoted by repr; an argument quoted by another
    message, or a path, reaches the terminal escaped too."""
    evil = "Z\x1b[31mred\x1b[0m"
    status, out, err = run_cli(["analyze", "four-bar", "--input", f"{evil}=10"], capsys)
    message = one_error(status, out, err, r"is not an input joint")
    assert "\\x1b[31m" in message
    status, out, err = run_cli(["analyze", str(tmp_path / f"{evil}.yaml")], capsys)
    one_error(status, out, err, r"no such file")


def test_printable_escapes_and_truncates() -> None:
    text = "a\x1b[31mb\rc\u2028d\x7f\ud800 é ok"
    shown = printable(text)
    assert shown == "a\\x1b[31mb\\rc\\u2028d\\x7f\\ud800 é ok"
    assert not any(ord(c) < 32 or 0x7f <= ord(c) <= 0x9f for c in shown)
    long = printable("x" * 5000)
    assert long.startswith("x" * 2000) and long.endswith("(3,000 more characters)")


# ---------------------------------------------------------------------- sizes
def test_dev_zero_is_refused_after_reading_at_most_the_limit(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run_cli(["analyze", "/dev/zero"], capsys)
    one_error(status, out, err, r"^error: /dev/zero: larger than 1,048,576 bytes, the limit of a mechanism file$")


def test_a_huge_file_is_refused_unread(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    file = tmp_path / "huge.yaml"
    with file.open("wb") as f:  # 3 GB, sparse: nothing is written but its length
        f.truncate(3 * 10**9)

    class Counting:
        def __init__(self, f: Any) -> None:
            self.f, self.read_bytes = f, 0

        def read(self, size: int = -1) -> bytes:
            data = self.f.read(size)
            self.read_bytes += len(data)
            return data

        def __enter__(self) -> Self:
            return self

        def __exit__(self, *exc: object) -> None:
            self.f.close()

    opened: list[Counting] = []
    original = Path.open

    def counting_open(self: Path, *args: Any, **kwargs: Any) -> Any:
        opened.append(Counting(original(self, *args, **kwargs)))
        return opened[-1]

    monkeypatch.setattr(Path, "open", counting_open)
    with pytest.raises(SpecError, match=r"larger than 1,048,576 bytes"):
        load_file(file)
    assert opened and sum(c.read_bytes for c in opened) <= checks.MAX_FILE_BYTES + 1


def test_a_file_at_the_limit_is_read(tmp_path: Path) -> None:
    text = BASE_YAML + "#" * (checks.MAX_FILE_BYTES - len(BASE_YAML.encode()) - 1) + "\n"
    file = tmp_path / "padded.yaml"
    file.write_text(text, encoding="utf-8")
    assert file.stat().st_size == checks.MAX_FILE_BYTES
    assert load_file(file).joints == mechanism_from_dict(BASE).joints


def _chain(n_links: int) -> dict[str, Any]:
    """A serial chain of `n_links` links (compact JSON), each joint an input."""
    links = [f"l{k}" for k in range(n_links)]
    joints = [{"name": f"J{k}", "type": "revolute", "links": [links[k], links[k + 1]], "axis": [1, 0, 0]}
              for k in range(n_links - 1)]
    return {"spherikin": 1, "frame": "l0", "links": links, "joints": joints,
            "inputs": [{"joint": j["name"]} for j in joints], "output": {"link": links[-1], "reference": "l0"}}


@pytest.mark.parametrize("key, n, data", [
    ("links", 1001, lambda: _chain(1001)),
    ("joints", 1501, lambda: {**_chain(3), "joints": [_chain(3)["joints"][0]] * 1501}),
])
def test_too_many_links_or_joints_are_refused_before_validation(key: str, n: int, data: Any, tmp_path: Path,
                                                                capsys: pytest.CaptureFixture[str],
                                                                monkeypatch: pytest.MonkeyPatch) -> None:
    from spherikin import spec

    def no_validation(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("validated a file over the limits")

    monkeypatch.setattr(spec.MechanismSpec, "model_validate", no_validation)
    text = json.dumps(data(), separators=(",", ":"))
    assert len(text) < checks.MAX_FILE_BYTES
    status, out, err, file, _ = run_file("analyze", text, tmp_path, capsys, suffix=".json")
    limit = checks.MAX_LINKS if key == "links" else checks.MAX_JOINTS
    one_error(status, out, err, re.escape(f"{file}: {key}: {n:,} {key}; a mechanism has at most {limit:,}"))


def test_a_hundred_thousand_links_are_refused_by_the_size(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = json.dumps(_chain(100_000), separators=(",", ":"))
    status, out, err, file, _ = run_file("sweep", text, tmp_path, capsys, suffix=".json")
    one_error(status, out, err, re.escape(f"{file}: larger than 1,048,576 bytes"))


def test_a_long_list_of_names_in_a_message_is_truncated_with_a_count(tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    data = _chain(900)
    data["joints"][5]["links"][1] = "nowhere"
    status, out, err, file, _ = run_file("analyze", json.dumps(data), tmp_path, capsys, suffix=".json")
    message = one_error(status, out, err, re.escape(f"{file}: joints[5].links[1]: unknown link 'nowhere'; links are "
                                                    "['l0', 'l1', 'l2', 'l3', 'l4', 'l5', 'l6', 'l7', 'l8', 'l9', "
                                                    "... and 890 more]"))
    assert len(message) < 400


def test_listing_shows_ten_and_counts_the_rest() -> None:
    assert checks.listing(["a", "b"]) == "['a', 'b']"
    names = [f"n{k}" for k in range(100_000)]
    text = checks.listing(names)
    assert text.count("'") == 2 * checks.LISTED and text.endswith(f"... and {100_000 - checks.LISTED:,} more]")


# ---------------------------------------------------------------------- huge grids
@pytest.mark.parametrize("args, samples", [
    (("map", "5r", "--input", "A1=-180:180:0.000036", "--input", "A2=-180:180:0.000036"), 10_000_001 ** 2),
    (("map", "3-rrr", "--input", "A1=-180:180:0.001", "--input", "A2=-180:180:0.001"), 360_001 ** 2),
    (("map", "5r", "--input", "A1=-180:180:0.02", "--input", "A2=-180:180:0.02"), 18_001 ** 2),
])
def test_a_huge_grid_is_refused_before_allocating_with_its_size(args: tuple[str, ...], samples: int, tmp_path: Path,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m.nc"
    status, stdout, err = run_cli([*args, "--out", str(out), "--no-progress"], capsys)
    one_error(status, stdout, err, re.escape(f"--input: the grid has {samples:,} samples") + r" \(.* x .*\), about "
              r"[\d.]+ [kMGTPE]?B on disk; a sweep or map has at most 100,000,000")
    assert not list(tmp_path.glob("*"))


def test_a_map_row_too_long_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run_cli(["map", "5r", "--input", "A1=0:1:1", "--input", "A2=-180:180:0.0001",
                                "--out", str(tmp_path / "m.nc"), "--no-progress"], capsys)
    one_error(status, out, err, r"--input A2: a row of the map has 3,600,001 samples")


def test_the_grid_limit_in_the_library() -> None:
    import spherikin
    from spherikin.sweeps import grid

    mech = load_mechanism("5r")
    spec = grid.spec_from_ranges({"A1": (-180, 180, 0.01), "A2": (-180, 180, 0.01)})
    with pytest.raises(InputError, match="the grid has 1,296,072,001 samples") as info:
        grid.check_spec(mech, spec)
    assert info.value.argument == "ranges"
    # the estimate: samples times the bytes of a sample, in decimal units
    size = 36_001 ** 2 * grid.bytes_per_sample(mech, spec)
    assert 1e11 < size < 1e12 and f"about {size / 1e9:.1f} GB" in str(info.value)
    with pytest.raises(InputError, match="at most 100,000,000"):
        spherikin.map(mech, {"A1": (-180, 180, 0.01), "A2": (-180, 180, 0.01)}, degrees=True)


# ---------------------------------------------------------------------- schedulers
@pytest.mark.parametrize("scheduler, reason", [
    ("not a url", r"expected a scheduler address PROTOCOL://HOST:PORT .* \(missing port number"),
    ("http://127.0.0.1:8786", r"expected a scheduler address .*unknown address scheme 'http'"),
    ("tcp://127.0.0.1:1", r"cannot connect \(Timed out trying to connect"),
])
def test_a_scheduler_that_cannot_be_used_gives_one_message(scheduler: str, reason: str, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run_cli(["design", "four-bar", "--param", "B.polar=0:2:1", "--scheduler", scheduler,
                                "--out", str(tmp_path / "d.nc"), "--no-progress"], capsys)
    one_error(status, out, err, re.escape(f"--scheduler {scheduler!r}: ") + reason)


# ---------------------------------------------------------------------- the Python API
def _api_cases() -> dict[str, tuple[Any, str]]:
    from spherikin.analysis import analyze, analyze_multi_dof, analyze_pose, analyze_single_dof
    from spherikin.backends.batch import analyze_poses

    fb = load_mechanism("four-bar")
    five = load_mechanism("5r")
    return {
        "tol a string": (lambda: analyze_pose(fb, tol="x"), r"tol: expected a positive number, got 'x'"),
        "tol None": (lambda: analyze_pose(fb, tol=None), r"tol: expected a positive number, got None"),
        "tol NaN": (lambda: analyze(fb, tol=math.nan), r"tol: expected a positive number, got nan"),
        "tol a bool": (lambda: analyze(fb, tol=True), r"tol: expected a positive number, got True"),
        "mech None": (lambda: analyze_pose(None), r"mech: expected a Mechanism, got None"),
        "mech a string": (lambda: analyze_pose("four-bar"),
                          r"mech: expected a Mechanism, got a string \('four-bar'\); load it first"),
        "analyze mech a dict": (lambda: analyze(BASE), r"mech: expected a Mechanism, got a mapping"),
        "a pole of an unknown link": (lambda: analyze_pose(fb).poles.point("crank", "nope"),
                                      r"no pole of links 'crank' and 'nope'; links are \['ground', 'crank'"),
        "unknown input_joint": (lambda: analyze_single_dof(fb, input_joint="Z"),
                                r"input_joint 'Z': not a joint of .*; joints are \['A', 'B', 'C', 'D'\]"),
        "unknown locked joint": (lambda: analyze_single_dof(five, input_joint="A1", locked=["Q"]),
                                 r"locked 'Q': not a joint"),
        "locked a string": (lambda: analyze_single_dof(five, input_joint="A1", locked="A2"),
                            r"locked: expected a sequence of joint names"),
        "multi-dof axes wrong": (lambda: analyze_multi_dof(five, np.zeros((3, 3))),
                                 r"axes: expected poses of shape \(\.\.\., 5, 3\)"),
        "poses of the wrong shape": (lambda: analyze_poses(fb, np.zeros((5, 3, 3))),
                                     r"axes: expected poses of shape \(\.\.\., 4, 3\) .* got shape \(5, 3, 3\)"),
        "a 1-D batch": (lambda: analyze_poses(fb, np.zeros(12)), r"got shape \(12,\)"),
        "poses of words": (lambda: analyze_poses(fb, "abc"), r"axes: expected numbers of shape \(\.\.\., 4, 3\)"),
        "poses without a mechanism": (lambda: analyze_poses(None, np.zeros((2, 4, 3))), r"mech: expected a Mechanism"),
        "poses with tol 0": (lambda: analyze_poses(fb, fb.axes[None], tol=0), r"tol: expected a positive number"),
    }


API_CASES = sorted(_api_cases())


@pytest.mark.parametrize("case", API_CASES)
def test_api_misuse_raises_a_spherikin_error_saying_expected_and_got(case: str) -> None:
    call, message = _api_cases()[case]
    with pytest.raises(SpherikinError) as info:
        call()
    assert isinstance(info.value, ValueError), "bad input is also a ValueError"
    assert re.search(message, str(info.value)), str(info.value)


def test_an_unknown_pole_is_still_a_key_error() -> None:
    from spherikin.analysis import analyze_pose

    poles = analyze_pose(load_mechanism("four-bar")).poles
    with pytest.raises(KeyError):
        poles.get("crank", "crank")


@pytest.mark.parametrize("tol", [math.nan, 0.0, -1.0, math.inf, "1e-9", None])
def test_sweep_run_validates_tol(tol: Any, tmp_path: Path) -> None:
    import spherikin
    from spherikin.sweeps import run, spec_from_ranges

    mech = load_mechanism("four-bar")
    with pytest.raises(InputError, match="tol: expected a positive number"):
        spherikin.sweep(mech, {"A": (0, 10, 5)}, degrees=True, tol=tol)
    if isinstance(tol, float):
        with pytest.raises(InputError, match="tol: expected a positive number"):
            run(mech, spec_from_ranges({"A": (0.0, 10.0, 5.0)}, tol=tol), tmp_path / "s.nc")
        assert not list(tmp_path.glob("*"))


def test_messages_speak_of_fields_not_of_classes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for field, value in (("inputs", ["A"]), ("output", "rocker"), ("joints", ["A"]), ("dimensions", 3)):
        data = copy.deepcopy(BASE)
        data[field] = value
        status, out, err, _, _ = run_file("analyze", json.dumps(data), tmp_path, capsys, suffix=".json")
        message = one_error(status, out, err, re.escape(field))
        assert not re.search(r"instance of|Spec\b|[A-Z][a-z]+Spec", message), message


def _kennedy_plan_by_scanning(n_nodes: int, pairs: list[tuple[int, int]]) -> list[tuple[tuple[int, int], tuple[int, ...]]]:
    """The repeated Kennedy construction's rounds by the plain scan of every third node
    (the definition): a pair is planned once two third nodes have known poles with both."""
    from itertools import combinations

    known = {(min(p), max(p)) for p in pairs if p[0] != p[1]}
    steps = []
    while True:
        new = []
        for a, b in combinations(range(n_nodes), 2):
            if (a, b) in known:
                continue
            cands = tuple(c for c in range(n_nodes)
                          if c not in (a, b) and (min(a, c), max(a, c)) in known and (min(b, c), max(b, c)) in known)
            if len(cands) >= 2:
                new.append(((a, b), cands))
        if not new:
            return steps
        steps += new
        known.update(p for p, _ in new)


@pytest.mark.parametrize("seed", range(6))
def test_the_kennedy_plan_of_a_large_linkage_is_the_scans(seed: int) -> None:
    """The plan found by set intersections (fast on 200 links) equals the plain scan, on
    ladders of four-bar loops and on random graphs."""
    from spherikin.kinematics.poles import kennedy_plan

    rng = np.random.default_rng(seed)
    if seed < 3:  # a ladder: a four-bar, then a dyad on the last two links, again and again
        pairs = [(0, 1), (1, 2), (2, 3), (3, 0)]
        a, b = 2, 3
        for k in range(4, 4 + 2 * (10 + 10 * seed), 2):
            pairs += [(a, k), (k, k + 1), (k + 1, b)]
            a, b = k, k + 1
        n = max(max(p) for p in pairs) + 1
    else:
        n = 25
        pairs = [(int(x), int(y)) for x, y in rng.integers(0, n, size=(40, 2)) if x != y]
    plan = kennedy_plan(n, pairs)
    first = [(s.pair, s.candidates) for s in plan.steps if not s.retry]
    assert first == _kennedy_plan_by_scanning(n, pairs)
    assert len(first) > 0


def test_no_answer_depends_on_the_hash_seed(tmp_path: Path) -> None:
    """The same file gives the same JSON under different PYTHONHASHSEEDs (a set would be
    refused; nothing else iterates over one in an order that reaches the answer)."""
    import os
    import subprocess
    import sys

    file = tmp_path / "m.json"
    file.write_text(json.dumps(BASE), encoding="utf-8")
    outputs = set()
    for seed in ("0", "1", "12345"):
        done = subprocess.run([sys.executable, "-c", "import sys; from spherikin.cli import main; sys.exit(main())",
                               "analyze", str(file), "--input", "A=20", "--json"],
                              capture_output=True, text=True, timeout=300, check=False,
                              env={**os.environ, "PYTHONHASHSEED": seed})
        assert done.returncode == 0, done.stderr
        outputs.add(done.stdout)
    assert len(outputs) == 1
    assert json.loads(outputs.pop())["singularity"]["type"] in ("none", "I", "II", "III")
