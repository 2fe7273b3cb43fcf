"""``spherikin serve``'s HTTP API, against a server in a child process.

Checked: ``/api/analyze`` answers exactly the JSON of ``spherikin analyze --json`` for
every built-in at two input values; bad requests (malformed JSON, an unknown mechanism, an
alias bomb, a NaN input, a 10 MB body, an impossible family, a path) get 400 or 413 with the
command line's message, and the server answers the next request; the drawing of
``/api/pose`` puts the joints on the analysed pose's axes and the poles on its poles; a
family's file has the arcs asked for; the located poses of ``/api/sweep`` are singular
by ``analyze``; the server listens on 127.0.0.1 only unless told otherwise.
"""

from __future__ import annotations

import json
import math
import socket
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("starlette")
pytest.importorskip("uvicorn")

from serve_server import get, post, server
from spherikin.spec import builtin_names, load_mechanism

BUILTINS = builtin_names()
BUILTIN_FILE = Path(__file__).resolve().parents[1] / "src" / "spherikin" / "mechanisms" / "four-bar.yaml"


@pytest.fixture(scope="module")
def url():
    with server() as (address, _proc):
        yield address


def _values(mech, which: int) -> dict[str, float]:
    """Two input values per built-in: every input at 5 degrees; the first at -12, the others 3."""
    if which == 0:
        return {n: 5.0 for n in mech.inputs}
    return {n: (-12.0 if k == 0 else 3.0) for k, n in enumerate(mech.inputs)}


def _cli(capsys, args: list[str]) -> tuple[int, str, str]:
    from spherikin.cli import main

    capsys.readouterr()
    status = main(args)
    out = capsys.readouterr()
    return status, out.out, out.err


@pytest.mark.parametrize("name", BUILTINS)
def test_analyze_is_the_json_of_analyze_json(url, capsys, name: str) -> None:
    mech = load_mechanism(name)
    answers = []
    for which in (0, 1):
        values = _values(mech, which)
        status, data = post(url, "/api/analyze", {"mechanism": name, "inputs": values})
        args = ["analyze", name, "--json", "--engine", "compiled"] + [a for n, v in values.items() for a in ("--input", f"{n}={v!r}")]
        code, out, _ = _cli(capsys, args)
        assert (status, code) == (200, 0)
        assert data == json.loads(out)
        answers.append(data)
    assert answers[0]["pose"] != answers[1]["pose"]  # two poses, not one twice


def _alias_bomb(levels: int = 9) -> str:
    lines = ["spherikin: 1", "name: x", "frame: ground", "inputs: [{joint: A}]", "output: {link: a, reference: b}",
             'a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels)]
    return "\n".join(lines + [f"links: *a{levels - 1}", f"joints: *a{levels - 1}"]) + "\n"


def _next_request_works(url: str) -> None:
    status, data = post(url, "/api/analyze", {"mechanism": "four-bar", "inputs": {"A": 10}})
    assert status == 200 and data["singularity"]["type"] == "none"


def test_bad_requests_get_the_command_lines_message(url, capsys, tmp_path: Path) -> None:
    # the command line's words for the same mistakes
    _, _, unknown = _cli(capsys, ["analyze", "no-such-mechanism"])
    _, _, nan = _cli(capsys, ["analyze", "four-bar", "--input", "A=nan"])
    _, _, far = _cli(capsys, ["analyze", "four-bar", "--input", "A=1000000.0"])  # the JSON 1e6 is the float 1000000.0
    _, _, who = _cli(capsys, ["analyze", "four-bar", "--input", "Q=1"])
    _, _, family = _cli(capsys, ["new", "four-bar", "--out", str(tmp_path / "x.yaml"), "--ground", "60", "--crank",
                                 "20", "--coupler", "5", "--rocker", "10", "--input-angle", "90"])
    cases = [
        ("/api/analyze", b'{"mechanism": "four-bar", "inputs": ', 400, "invalid JSON: Expecting value at line 1"),
        ("/api/analyze", b"[1, 2]", 400, "expected a JSON object"),
        ("/api/analyze", json.dumps({"mechanism": "no-such-mechanism"}).encode(), 400, unknown),
        ("/api/analyze", b'{"mechanism": "four-bar", "inputs": {"A": NaN}}', 400, nan),
        ("/api/analyze", b'{"mechanism": "four-bar", "inputs": {"A": 1e6}}', 400, far),
        ("/api/analyze", b'{"mechanism": "four-bar", "inputs": {"Q": 1}}', 400, who),
        ("/api/mechanism", json.dumps({"mechanism": _alias_bomb()}).encode(), 400, "aliases expand to more than"),
        ("/api/mechanism", json.dumps({"family": "four-bar", "dimensions": {
            "ground": 60, "crank": 20, "coupler": 5, "rocker": 10, "input_angle": 90}}).encode(), 400, family),
        ("/api/pose", json.dumps({"mechanism": "spherikin: 1\nlinks: [a\n"}).encode(), 400, "invalid YAML"),
        ("/api/sweep", json.dumps({"mechanism": "four-bar", "input": "A", "range": [0, 360, 0.001]}).encode(), 400,
         "more than"),
        ("/api/map", json.dumps({"mechanism": "four-bar"}).encode(), 400, "two inputs"),
        # no path is ever opened, not even a mechanism file that exists
        ("/api/analyze", json.dumps({"mechanism": str(BUILTIN_FILE)}).encode(), 400, "no such file or built-in"),
        ("/api/analyze", b"{" + b" " * 10_000_000 + b"}", 413, "larger than"),
    ]
    for path, raw, expected, words in cases:
        words = words.strip().removeprefix("error: ")
        assert words  # the command line said something
        status, data = post(url, path, raw=raw)
        assert status == expected, (path, raw[:80], data)
        assert words in data["error"], (data["error"], words)
        _next_request_works(url)


def test_an_alias_bomb_is_refused_before_it_is_built() -> None:
    from spherikin.errors import SpecError
    from spherikin.serve.core import check_aliases

    with pytest.raises(SpecError, match="aliases expand"):
        check_aliases(_alias_bomb(30))  # 9**30 nodes expanded: it returns only because it counts, not builds
    # anchors a file may use are fine, and the file is the same as without them
    text = load_text_builtin("four-bar").replace("frame: ground", "frame: &g ground").replace(
        "reference: ground", "reference: *g")
    check_aliases(text)


def load_text_builtin(name: str) -> str:
    from spherikin.spec import builtin_text

    return builtin_text(name)


def test_uploaded_text_is_the_file(url) -> None:
    text = load_text_builtin("four-bar").replace("frame: ground", "frame: &g ground").replace(
        "reference: ground", "reference: *g")
    status, by_text = post(url, "/api/analyze", {"mechanism": text, "inputs": {"A": 33}})
    _, by_name = post(url, "/api/analyze", {"mechanism": "four-bar", "inputs": {"A": 33}})
    assert status == 200 and by_text == by_name


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def test_the_drawing_is_the_analysed_pose(url) -> None:
    for name in ("four-bar", "3-rrr"):
        mech = load_mechanism(name)
        _, info = post(url, "/api/mechanism", {"mechanism": name})
        inputs = {n: 20.0 + 7 * k for k, n in enumerate(mech.inputs)}
        _, p = post(url, "/api/pose", {"mechanism": info["text"], "inputs": inputs, "view": info["view"]})
        _, plain = post(url, "/api/analyze", {"mechanism": name, "inputs": inputs})
        assert p["analysis"] == plain
        n_links = len(mech.links)
        joints = p["traces"][n_links + 1]
        drawn = np.array([joints["x"], joints["y"], joints["z"]]).T
        for k, j in enumerate(mech.joints):
            if j.type == "revolute":
                np.testing.assert_allclose(drawn[k], _unit(plain["pose"][j.name]), atol=1e-5)
        # every determined pole is drawn, at one end of its axis, the end facing the view
        view = np.asarray(info["view"])
        marks = []
        for t in p["traces"][n_links + 2:n_links + 4]:
            marks += [np.array(c) for c in zip(t["x"], t["y"], t["z"])]
        for pole in plain["poles"]:
            if pole["determined"] and pole["point"] is not None:
                q = _unit(pole["point"])
                q = q if q @ view >= 0 else -q
                assert min(np.linalg.norm(m - q) for m in marks) < 0.01, pole
        # the badge and the table are the analysis's
        assert p["type"] == plain["singularity"]["type"]
        assert [r["links"] for r in p["poles"]] == [q["links"] for q in plain["poles"]]


def test_a_family_has_the_arcs_asked_for(url) -> None:
    dims = {"ground": 70.0, "crank": 25.0, "coupler": 60.0, "rocker": 50.0, "input_angle": 80.0}
    status, info = post(url, "/api/mechanism", {"family": "four-bar", "dimensions": dims})
    assert status == 200
    _, data = post(url, "/api/analyze", {"mechanism": info["text"]})
    axis = {k: _unit(v) for k, v in data["pose"].items()}

    def arc(a: str, b: str) -> float:
        return math.degrees(math.acos(np.clip(axis[a] @ axis[b], -1, 1)))

    for (a, b), key in {("A", "D"): "ground", ("A", "B"): "crank", ("B", "C"): "coupler", ("C", "D"): "rocker"}.items():
        assert arc(a, b) == pytest.approx(dims[key], abs=1e-7)
    assert data["angles"]["A"]["absolute"] == pytest.approx(dims["input_angle"], abs=1e-6)


def test_sweep_poses_are_those_of_analyze(url) -> None:
    status, sw = post(url, "/api/sweep", {"mechanism": "four-bar", "input": "A", "range": [-180, 180, 10]})
    assert status == 200
    assert sw["singular"], "the built-in four-bar's rocker has dead centres"
    for s in sw["singular"]:
        _, at = post(url, "/api/analyze", {"mechanism": "four-bar", "inputs": {"A": s["turn"]}})
        assert at["singularity"]["type"] == s["type"] != "none"
    for k in (0, 7, 20):
        _, at = post(url, "/api/analyze", {"mechanism": "four-bar", "inputs": {"A": sw["turns"][k]}})
        assert at["singularity"]["type"] == sw["type"][k]
        assert at["ratio"] == pytest.approx(sw["ratio"][k], rel=1e-9, abs=1e-12)


def test_the_map_of_the_5r(url) -> None:
    status, m = post(url, "/api/map", {"mechanism": "5r"})
    assert status == 200 and m["inputs"] == ["A1", "A2"]
    kinds = [t.get("name") for t in m["figure"]["data"]]
    assert any(k and "type II curve" in k for k in kinds)
    assert m["marker"] == len(kinds) - 1


def test_the_page_and_plotly_are_served_locally(url) -> None:
    status, page = get(url, "/")
    assert status == 200 and b'src="plotly.min.js"' in page and b"https://" not in page
    status, js = get(url, "/plotly.min.js")
    from plotly.offline import get_plotlyjs_version

    assert status == 200 and get_plotlyjs_version().encode() in js[:500]


def _listening(port: int) -> list[str]:
    """Local addresses (hex, as /proc/net/tcp* write them) of the sockets listening on `port`."""
    out = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        path = Path(table)
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hexport = local.split(":")
            if state == "0A" and int(hexport, 16) == port:  # 0A: LISTEN
                out.append(address)
    return out


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="reads /proc/net/tcp (Linux)")
def test_serve_listens_on_loopback_only_by_default(url) -> None:
    port = int(url.rsplit(":", 1)[1].strip("/"))
    assert url.startswith("http://127.0.0.1:")
    assert _listening(port) == ["0100007F"]  # 127.0.0.1, and nothing else (not 0.0.0.0, not ::)
    with socket.create_connection(("127.0.0.1", port), timeout=10):
        pass


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="reads /proc/net/tcp (Linux)")
def test_another_host_is_said() -> None:
    with server("--host", "0.0.0.0") as (address, proc):
        port = int(address.rsplit(":", 1)[1].strip("/"))
        assert _listening(port) == ["00000000"]
        status, _ = get(f"http://127.0.0.1:{port}/", "/api/catalogue")
        assert status == 200
        proc.terminate()
        _, err = proc.communicate(timeout=30)
    assert "warning: listening on 0.0.0.0" in err and "no authentication" in err


def test_serve_refuses_a_bad_file_as_the_command_line_does(capsys, tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("spherikin: 1\nlinks: [a\n")
    status, _, err = _cli(capsys, ["serve", str(bad), "--port", "0"])
    _, _, expected = _cli(capsys, ["analyze", str(bad)])
    assert status == 2 and err == expected and "invalid YAML" in err


def test_near_pole_labels_take_different_sides(url) -> None:
    from spherikin.serve.core import NEAR

    _, info = post(url, "/api/mechanism", {"mechanism": "shaper"})
    _, p = post(url, "/api/pose", {"mechanism": "shaper", "inputs": {"A": 40}, "view": info["view"]})
    n = len(info["links"])
    marks = []
    for t in p["traces"][n + 2:n + 4]:
        marks += [(_unit(xyz), side) for *xyz, side in zip(t["x"], t["y"], t["z"], t["textposition"])]
    close = [(a, b) for i, a in enumerate(marks) for b in marks[i + 1:] if a[0] @ b[0] > math.cos(NEAR)]
    assert close, "the shaper at A = 40 has poles within 8 degrees of each other"
    assert all(a[1] != b[1] for a, b in close)


def test_beyond_a_dead_centre_the_page_shows_the_branch(url) -> None:
    """Where the straight path from the file's pose stops at a dead centre (422 from
    /api/analyze, exit 3 from analyze), /api/pose shows the file's closed-form branch there
    (the map's), says so, and that branch is analyze's pose wherever analyze reaches."""
    from spherikin.sweeps import Poser

    mech = load_mechanism("5r")
    poser = Poser(mech)
    beyond, agree = None, 0
    for a in range(-180, 181, 30):
        for b in range(-180, 181, 30):
            status, data = post(url, "/api/analyze", {"mechanism": "5r", "inputs": {"A1": a, "A2": b}})
            axes = poser.pose(np.radians([a, b]))
            if status == 200 and axes is not None:  # two algorithms, one pose
                np.testing.assert_allclose([data["pose"][j.name] for j in mech.joints], axes, atol=1e-12)
                agree += 1
            elif status == 422 and axes is not None and beyond is None:
                beyond = (a, b, data["error"])
    assert agree > 50 and beyond is not None
    a, b, said = beyond
    status, p = post(url, "/api/pose", {"mechanism": "5r", "inputs": {"A1": a, "A2": b}})
    assert status == 200 and said in p["via"]
    np.testing.assert_allclose([p["analysis"]["pose"][j.name] for j in mech.joints], poser.pose(np.radians([a, b])),
                               atol=1e-12)
