"""``spherikin serve`` in a real browser: Debian's chromium, headless, driven by playwright.

Playwright drives the chromium Debian installs (``executable_path``); it never downloads
a browser, and the page loads plotly.js from the server, so the context blocks every
request that is not to it. Checked: the page loads with no console error; a slider moved
to a dead centre changes the angle, the badge and the pole table to what ``spherikin
analyze --json`` says there; editing a family's arc re-assembles the mechanism (the
drawn joints are that arc apart); an arc that cannot close shows the family's
explanation; a click on the 5R's map sets both inputs; the exports (the analysis JSON of
the pose shown, the file, a PNG) and an uploaded file (a bad one explained, the last good
one kept).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("starlette")
pytest.importorskip("uvicorn")

from serve_server import post, server

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run", "--disable-quic"]

pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(), reason="needs Debian's chromium at /usr/bin/chromium (apt-get install chromium)"
)


@pytest.fixture(scope="module")
def url():
    with server() as (address, _proc):
        yield address


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield b
        b.close()


def _open(browser, url: str):
    context = browser.new_context(viewport={"width": 1300, "height": 950})
    page = context.new_page()
    page.set_default_timeout(120_000)  # a loaded machine: no timing is tested
    page.errors = []
    page.outside = []
    page.on("console", lambda m: page.errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: page.errors.append(str(e)))

    def only_the_server(route) -> None:
        if route.request.url.startswith(url) or route.request.url.startswith("blob:"):
            route.continue_()
        else:
            page.outside.append(route.request.url)
            route.abort()

    page.route("**/*", only_the_server)
    page.goto(url)
    _idle(page)
    return page


def _idle(page) -> None:
    page.wait_for_function("window.spherikinServe && window.spherikinServe.state().pose !== null"
                           " && window.spherikinServe.idle()")


def _state(page) -> dict:
    return page.evaluate("() => window.spherikinServe.state()")


def _table(page) -> list[list[str]]:
    return page.evaluate("""() => Array.from(document.querySelectorAll('#poles tbody tr')).map(
        tr => Array.from(tr.children).map(td => td.textContent))""")


def _joints(page) -> np.ndarray:
    """The drawn joints (the joints' trace of the 3-D view)."""
    xyz = page.evaluate("""() => { const s = window.spherikinServe.state(), gd = document.getElementById('sphere');
        const t = gd.data[s.info.dynamic[s.info.links.length + 1]]; return [t.x, t.y, t.z]; }""")
    return np.array(xyz, dtype=float).T


def _analyze_json(capsys, mech: str, inputs: dict[str, float]) -> dict:
    from spherikin.cli import main

    capsys.readouterr()
    args = ["analyze", mech, "--json", "--engine", "compiled"] + [a for n, v in inputs.items() for a in ("--input", f"{n}={v!r}")]
    assert main(args) == 0
    return json.loads(capsys.readouterr().out)


def test_page_loads_without_errors_and_a_slider_moves_the_pose(browser, url, capsys) -> None:
    page = _open(browser, url)
    assert page.errors == [] and page.outside == []
    before = (page.inner_text("#angle"), page.inner_text("#badge"), _table(page))
    assert before[1] == "no singularity"
    # a dead centre of the rocker, located by the sweep
    _, sw = post(url, "/api/sweep", {"mechanism": "four-bar", "input": "A", "range": [-180, 180, 10]})
    turn = sw["singular"][0]["turn"]
    page.fill("#in-A", repr(turn))
    _idle(page)
    after = (page.inner_text("#angle"), page.inner_text("#badge"), _table(page))
    sent = _state(page)["inputs"]["A"]  # the slider's value (its text may round the last digit)
    assert sent == pytest.approx(turn, abs=1e-9)
    expected = _analyze_json(capsys, "four-bar", {"A": sent})
    assert after[0] == f"A = {turn:.2f}°" != before[0]
    assert after[1] == f"type {expected['singularity']['type']}" != before[1]
    assert after[2] != before[2]
    shown = [[float(c) for c in row[2].strip("()").split(",")] for row in after[2] if row[2] != "—"]
    want = [p["point"] for p in expected["poles"] if p["point"] is not None]
    np.testing.assert_allclose(shown, want, atol=6e-5)  # 4 decimals
    assert _state(page)["pose"]["analysis"] == expected
    assert page.errors == []
    page.context.close()


def _pick_family(page, family: str) -> None:
    page.select_option("#picker", f"family:{family}")
    page.wait_for_function(f"window.spherikinServe.state().text.includes('made by `spherikin new {family}`')")
    _idle(page)


def _arc(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(float(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))))


def test_editing_an_arc_reassembles_and_an_impossible_one_is_explained(browser, url, capsys, tmp_path) -> None:
    page = _open(browser, url)
    _pick_family(page, "four-bar")
    joints = _joints(page)
    assert _arc(joints[0], joints[1]) == pytest.approx(20.0, abs=1e-3)  # the default crank A-B
    text = _state(page)["text"]
    page.fill("#dim-crank", "30")
    page.dispatch_event("#dim-crank", "change")
    page.wait_for_function(f"window.spherikinServe.state().text !== {json.dumps(text)}")
    _idle(page)
    joints = _joints(page)
    assert _arc(joints[0], joints[1]) == pytest.approx(30.0, abs=1e-3)
    assert _arc(joints[1], joints[2]) == pytest.approx(55.0, abs=1e-3)  # the coupler as it was
    assert page.inner_text("#message") == ""
    # arcs that cannot close: the family's own explanation, and the mechanism stays
    from spherikin.cli import main

    capsys.readouterr()
    assert main(["new", "four-bar", "--out", str(tmp_path / "x.yaml"), "--ground", "60", "--crank", "30",
                 "--coupler", "5", "--rocker", "10", "--input-angle", "90"]) == 2
    said = capsys.readouterr().err.strip().removeprefix("error: ")
    kept = _state(page)["text"]
    page.fill("#dim-coupler", "5")
    page.fill("#dim-rocker", "10")
    page.dispatch_event("#dim-rocker", "change")
    page.wait_for_function("document.getElementById('message').textContent.includes('cannot close')")
    _idle(page)
    assert said and said in page.inner_text("#message")
    assert _state(page)["text"] == kept
    # chromium logs each answer 400 as a failed resource: those are the refused arcs, shown above
    assert page.errors and all("status of 400" in e for e in page.errors), page.errors
    page.context.close()


def test_a_click_on_the_5r_map_sets_both_inputs(browser, url, capsys) -> None:
    page = _open(browser, url)
    page.select_option("#picker", "builtin:5r")
    page.wait_for_function("window.spherikinServe.state().map !== null")
    _idle(page)
    target = (100.0, 50.0)  # assembled, away from the curves
    point = page.evaluate(f"""() => {{ const gd = document.getElementById('map'), L = gd._fullLayout;
        const r = gd.getBoundingClientRect();
        return [r.left + L.xaxis._offset + L.xaxis.d2p({target[0]}),
                r.top + L.yaxis._offset + L.yaxis.d2p({target[1]})]; }}""")
    page.mouse.click(point[0], point[1])
    page.wait_for_function("window.spherikinServe.state().inputs.A1 !== 0 && window.spherikinServe.state().inputs.A2 !== 0")
    _idle(page)
    state = _state(page)
    a1, a2 = state["inputs"]["A1"], state["inputs"]["A2"]
    assert abs(a1 - target[0]) <= 1.0 and abs(a2 - target[1]) <= 1.0  # the map's grid is 1 degree
    assert float(page.input_value("#num-A1")) == a1 and float(page.input_value("#num-A2")) == a2
    assert state["pose"]["analysis"] == _analyze_json(capsys, "5r", {"A1": a1, "A2": a2})
    assert page.errors == []
    page.context.close()


def test_exports_and_an_uploaded_file(browser, url, tmp_path) -> None:
    from spherikin.spec import builtin_text

    page = _open(browser, url)
    page.fill("#in-A", "12.5")
    _idle(page)
    with page.expect_download() as got:
        page.click("#export-json")
    assert json.loads(Path(got.value.path()).read_text()) == _state(page)["pose"]["analysis"]
    with page.expect_download() as got:
        page.click("#export-file")
    assert Path(got.value.path()).read_text() == builtin_text("four-bar")
    with page.expect_download() as got:
        page.click("#export-png")
    assert Path(got.value.path()).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # a file of one's own: loaded as the server loads it; a bad one is explained
    mine = tmp_path / "mine.yaml"
    mine.write_text(builtin_text("four-bar").replace("name: spherical four-bar", "name: my own four-bar"))
    page.set_input_files("#upload", str(mine))
    page.wait_for_function("document.getElementById('title').textContent === 'my own four-bar'")
    _idle(page)
    assert _state(page)["text"] == mine.read_text() and page.inner_text("#message") == ""
    bad = tmp_path / "bad.yaml"
    bad.write_text("spherikin: 1\nlinks: [a\n")
    _, expected = post(url, "/api/mechanism", {"mechanism": bad.read_text()})
    page.set_input_files("#upload", str(bad))
    page.wait_for_function("document.getElementById('message').textContent.includes('invalid YAML')")
    assert page.inner_text("#message") == expected["error"]
    assert _state(page)["text"] == mine.read_text()  # the last good file stays
    assert all("status of 400" in e for e in page.errors), page.errors
    page.context.close()


def test_every_built_in_and_family_opens(browser, url, capsys) -> None:
    from spherikin.spec import builtin_names

    page = _open(browser, url)
    for name in builtin_names():
        page.select_option("#picker", f"builtin:{name}")
        page.wait_for_function(f"window.spherikinServe.state().info.text.includes({json.dumps('name:')})"
                               f" && document.getElementById('title').textContent !== ''")
        page.wait_for_function("(() => { const s = window.spherikinServe.state();"
                               " return s.pose && s.pose.analysis.name === s.info.name; })()")
        _idle(page)
        shown = _state(page)["pose"]["analysis"]
        expected = _analyze_json(capsys, name, dict.fromkeys(_state(page)["info"]["inputs"], 0.0))  # --input A=0
        assert shown == expected, name
        kind = expected["singularity"]["type"]
        assert page.inner_text("#badge") == ("no singularity" if kind == "none" else f"type {kind}")
        assert len(_table(page)) == len(expected["poles"])
    families = page.evaluate("() => Array.from(document.querySelectorAll('#picker option'))"
                             ".map(o => o.value).filter(v => v.startsWith('family:'))")
    assert len(families) >= 4
    for family in (f.removeprefix("family:") for f in families):
        _pick_family(page, family)
        assert page.inner_text("#message") == "", family
    assert page.errors == []
    page.context.close()
