"""The HTML report in a real browser: Debian's chromium, headless, driven by playwright.

Playwright only drives the chromium that Debian installs (``executable_path``); it never
downloads a browser. The pages are opened from disk (file://) in an offline context, so
nothing can come from the network. Checked: play advances the pose and pause stops it;
the second input of the 5R and a click on its map of the input plane change the pose and
the status; at 800 px wide nothing scrolls sideways and the controls stay in view; a page
with ``--plotly directory`` loads offline; the status line is what ``spherikin analyze
--json`` says at the same inputs; the drawn joints and Kennedy circles are those of the
pose.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import spherikin

CHROMIUM = Path("/usr/bin/chromium")
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]

pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(), reason="needs Debian's chromium at /usr/bin/chromium (apt-get install chromium)"
)
NAMES = ("four-bar", "shaper", "5r", "3-rrr")


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """name -> its report (every degree, a full turn; plotly.js shared beside the pages)."""
    pytest.importorskip("plotly")
    pytest.importorskip("xarray")
    from spherikin.plot.report import write_report
    from spherikin.spec import load_mechanism

    root = tmp_path_factory.mktemp("reports")
    out = {}
    for name in NAMES:
        out[name] = write_report(load_mechanism(name), root / f"{name}.html", source=name, plotly="directory")
    return out


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield b
        b.close()


def _open(browser, path: Path, width: int = 1200, height: int = 900):
    """The page, loaded and drawn, in an offline context; its console errors and requests."""
    context = browser.new_context(viewport={"width": width, "height": height}, offline=True)
    page = context.new_page()
    page.set_default_timeout(120_000)  # a loaded machine: no timing is tested
    page.errors = []
    page.requests = []
    page.on("console", lambda m: page.errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: page.errors.append(str(e)))
    page.on("request", lambda r: page.requests.append(r.url))
    page.goto(path.resolve().as_uri())
    page.wait_for_function("window.spherikinReport !== undefined && window.spherikinReport.drawn()")
    return page


def _drawn(page) -> None:
    page.wait_for_function("window.spherikinReport.drawn()")


def _trace(page, k: int):
    """x, y, z of dynamic trace k as drawn (null -> nan)."""
    xyz = page.evaluate(f"""() => {{ const gd = document.getElementById('sphere-view');
        const t = gd.data[window.spherikinReport.traces[{k}]]; return [t.x, t.y, t.z]; }}""")
    return np.array([[np.nan if v is None else v for v in c] for c in xyz], dtype=float).T


def _analyze_json(capsys, name: str, inputs: dict[str, float]) -> dict:
    from spherikin.cli import main

    capsys.readouterr()
    args = ["analyze", name, "--json"] + [a for n, v in inputs.items() for a in ("--input", f"{n}={v!r}")]
    assert main(args) == 0
    return json.loads(capsys.readouterr().out)


def _expected_status(result: dict, single: bool) -> str:
    """The status line from ``analyze --json``: type, conditions, ratio (3 decimals)."""
    sing = result["singularity"]
    text = f"type {sing['type']}" + (f" ({', '.join(sing['conditions'])})" if sing["conditions"] else "")
    if single:
        r = result["ratio"]
        text += " · ratio " + ("—" if r is None else f"{r:.3f}".replace("-0.000", "0.000"))
    return text


def _close(page) -> None:
    assert not page.errors, page.errors
    assert all(u.startswith("file://") for u in page.requests), page.requests
    page.context.close()


# ---------------------------------------------------------------------- play, pause
def test_play_advances_the_pose_and_pause_stops_it(reports, browser):
    page = _open(browser, reports["four-bar"])
    angle0, status0 = page.text_content("#angle"), page.text_content("#status")
    value0 = page.input_value("#in-A")
    xs0 = _trace(page, 1)
    assert angle0 == "A = +0.0°" and page.text_content("#play").startswith("▶ play")
    # the absolute joint angle beside the offset: the four-bar's file has the crank at 30 degrees
    from spherikin.kinematics.angles import absolute_at_file

    a0 = math.degrees(absolute_at_file(spherikin.load_mechanism("four-bar"), "A"))
    assert page.text_content("#absolute") == f"absolute A {a0:+.1f}°"
    page.click("#play")
    assert page.text_content("#play").startswith("❚❚ pause")
    page.wait_for_function(f"document.getElementById('in-A').value !== {value0!r}")
    page.wait_for_function(f"document.getElementById('angle').textContent !== {angle0!r}")
    page.wait_for_function(f"document.getElementById('status').textContent !== {status0!r}")
    page.click("#play")  # pause
    _drawn(page)
    held = page.input_value("#in-A"), page.text_content("#angle")
    assert page.text_content("#play").startswith("▶ play")
    page.wait_for_timeout(600)
    assert (page.input_value("#in-A"), page.text_content("#angle")) == held
    state = page.evaluate("window.spherikinReport.state()")
    assert state["values"]["A"] > 0 and page.text_content("#angle") == state["angle"]
    assert not np.allclose(_trace(page, 1), xs0, equal_nan=True)  # the crank moved
    _close(page)


# ---------------------------------------------------------------------- two inputs
def test_the_second_input_and_the_map_change_the_pose_of_the_5r(reports, browser, capsys):
    page = _open(browser, reports["5r"])
    assert page.text_content("#angle") == "A1 = +0.0°, A2 = +0.0°"
    joints0 = _trace(page, 6)  # 5 links, the guides, then the joints
    page.focus("#in-A2")
    for _ in range(20):
        page.keyboard.press("ArrowRight")
    _drawn(page)
    assert page.text_content("#angle") == "A1 = +0.0°, A2 = +20.0°"
    joints = _trace(page, 6)
    moved = np.nonzero(~np.all(np.isclose(joints, joints0), axis=1))[0]
    assert set(moved) == {3, 4}  # C and D move with A2; A1, A2 (on the frame) and B do not

    # a click on the map: into the unassembled region, then back onto an assembled pose
    sets = page.evaluate("window.spherikinReport.sets")
    codes = np.asarray(page.evaluate("""() => { const s = window.spherikinReport.sets[0], out = [];
        for (let i = 0; i < s.shape[0]; i++) for (let j = 0; j < s.shape[1]; j++)
          out.push(window.spherikinReport.pose(0, [i, j]).assembled ? 1 : 0); return out; }""")).reshape(
        sets[0]["shape"])
    inner = np.argwhere(np.lib.stride_tricks.sliding_window_view(np.pad(codes, 3, constant_values=1), (7, 7))
                        .max(axis=(-1, -2)) == 0)
    assert len(inner), "no unassembled region"
    i, j = inner[len(inner) // 2]
    page.locator("#map-view").scroll_into_view_if_needed()

    def click(a1: float, a2: float) -> None:
        x, y = page.evaluate(f"""() => {{ const gd = document.getElementById('map-view'), L = gd._fullLayout,
            r = gd.getBoundingClientRect();
            return [r.left + L.xaxis._offset + L.xaxis.d2p({a1}), r.top + L.yaxis._offset + L.yaxis.d2p({a2})]; }}""")
        page.mouse.move(x, y)
        page.wait_for_timeout(100)
        page.mouse.click(x, y)
        _drawn(page)

    a1, a2 = sets[0]["values"][0][i], sets[0]["values"][1][j]
    click(a1, a2)
    assert page.text_content("#status") == "not assembled"
    state = page.evaluate("window.spherikinReport.state()")
    assert abs(state["values"]["A1"] - a1) <= 2 and abs(state["values"]["A2"] - a2) <= 2
    assert np.all(np.isnan(_trace(page, 6)))  # nothing drawn
    click(100.0, 100.0)
    state = page.evaluate("window.spherikinReport.state()")
    assert abs(state["values"]["A1"] - 100) <= 1 and abs(state["values"]["A2"] - 100) <= 1
    assert page.text_content("#angle") == state["angle"]
    assert [page.input_value("#in-A1"), page.input_value("#in-A2")] == [str(i) for i in state["index"]]
    result = _analyze_json(capsys, "5r", state["values"])
    assert page.text_content("#status") == _expected_status(result, single=False)
    marker = page.evaluate("() => { const gd = document.getElementById('map-view'), t = gd.data[gd.data.length - 1];"
                           " return [t.x[0], t.y[0]]; }")
    assert marker == [state["values"]["A1"], state["values"]["A2"]]
    _close(page)


# ---------------------------------------------------------------------- 800 px
@pytest.mark.parametrize("name", NAMES)
def test_the_page_fits_800_px_and_the_controls_stay_in_view(reports, browser, name):
    from spherikin.spec import load_mechanism

    page = _open(browser, reports[name], width=800, height=900)
    assert page.evaluate("document.documentElement.scrollWidth") <= 800
    assert page.evaluate("document.body.scrollWidth") <= 800
    controls = [f"#in-{n}" for n in load_mechanism(name).inputs] + ["#play", "#speed", "#status", "#angle"]

    def in_view() -> None:
        for sel in controls:
            box = page.locator(sel).bounding_box()
            assert page.locator(sel).is_visible() and box is not None, sel
            assert box["x"] >= 0 and box["x"] + box["width"] <= 800, (sel, box)
            assert box["y"] >= 0 and box["y"] + box["height"] <= 900, (sel, box)
            assert box["width"] >= 8 and box["height"] >= 8, (sel, box)

    in_view()
    for sel in [f"#in-{n}" for n in load_mechanism(name).inputs]:
        assert page.locator(sel).bounding_box()["width"] >= 120, sel  # room to move the slider
    page.evaluate("window.scrollTo(0, document.body.scrollHeight)")
    page.wait_for_timeout(200)
    in_view()  # the controls are sticky
    assert page.evaluate("document.documentElement.scrollWidth") <= 800
    assert page.locator("#sphere-view").bounding_box()["width"] <= 800
    _close(page)


# ---------------------------------------------------------------------- offline, shared plotly.js
def test_a_page_with_plotly_beside_it_loads_offline(reports, browser):
    path = reports["shaper"]
    text = path.read_text(encoding="utf-8")
    assert '<script type="text/javascript" src="plotly.min.js"></script>' in text
    assert (path.parent / "plotly.min.js").exists()
    page = _open(browser, path)
    assert page.evaluate("typeof window.Plotly") == "object"
    assert page.locator("#sphere-view .gl-container canvas").count() >= 1
    assert page.locator("#sweep-view .main-svg").count() >= 1
    assert any(u.endswith("/plotly.min.js") for u in page.requests)
    assert page.text_content("#status").startswith("type ")
    _close(page)


# ---------------------------------------------------------------------- the status is analyze's
@pytest.mark.parametrize("name", NAMES)
def test_the_status_at_the_file_pose_is_what_analyze_json_says(reports, browser, capsys, name):
    from spherikin.spec import load_mechanism

    mech = load_mechanism(name)
    page = _open(browser, reports[name])
    single = len(mech.inputs) == 1
    assert page.text_content("#status") == _expected_status(_analyze_json(capsys, name, {}), single)
    assert page.evaluate("window.spherikinReport.state().values") == {n: 0 for n in mech.inputs}
    _close(page)


def test_a_located_singular_pose_is_a_button_and_its_status_is_analyze_s(reports, browser, capsys):
    page = _open(browser, reports["four-bar"])
    buttons = page.locator("button.goto")
    assert buttons.count() == 2
    for k in range(2):
        label = buttons.nth(k).text_content()
        buttons.nth(k).click()
        _drawn(page)
        state = page.evaluate("window.spherikinReport.state()")
        assert label.startswith(f"A = {state['values']['A']:+.4f}° · type I (8b)")
        result = _analyze_json(capsys, "four-bar", state["values"])
        assert page.text_content("#status") == _expected_status(result, single=True) == "type I (8b) · ratio 0.000"
        assert page.get_attribute("#status", "data-type") == "I"
        assert page.text_content("#angle").endswith("· located: type I")
    _close(page)


def test_three_inputs_move_one_at_a_time_and_say_so(reports, browser):
    page = _open(browser, reports["3-rrr"])
    assert page.text_content("#angle") == "A1 = +0.0° (A2, A3 at the file's pose)"
    page.focus("#in-A2")
    page.keyboard.press("ArrowRight")
    _drawn(page)
    assert page.text_content("#angle") == "A2 = +1.0° (A1, A3 at the file's pose)"
    assert page.text_content("#val-A1") == "+0.0°" and page.text_content("#val-A2") == "+1.0°"
    assert page.text_content("#play") == "▶ play A2"
    _close(page)


# ---------------------------------------------------------------------- what is drawn is the pose
def test_the_drawn_joints_and_kennedy_circles_are_those_of_the_pose(reports, browser):
    from spherikin.analysis import analyze
    from spherikin.plot.scene import build_scene, joint_labels
    from spherikin.spec import load_mechanism

    mech = load_mechanism("shaper")
    page = _open(browser, reports["shaper"])
    n_links = len(mech.links)
    for turn in (0, 37, 200):
        page.evaluate(f"window.spherikinReport.go(0, [{turn}])")
        _drawn(page)
        state = page.evaluate("window.spherikinReport.state()")
        result = analyze(mech, {"A": math.radians(state["values"]["A"])})
        scene = build_scene(mech, result.mechanism.axes)
        joints = _trace(page, n_links + 1)
        assert np.allclose(joints, [j.point for j in scene.joints], atol=2e-4), turn
        labels = page.evaluate(f"""() => document.getElementById('sphere-view')
            .data[window.spherikinReport.traces[{n_links + 1}]].text.filter(t => t)""")
        assert labels == [name for _, name in joint_labels(scene.joints)], turn
        circles = _trace(page, n_links + 4)
        chunks = np.split(circles, np.nonzero(np.isnan(circles[:, 0]))[0])
        chunks = [c[~np.isnan(c[:, 0])] for c in chunks if np.isfinite(c[:, 0]).sum() > 2]
        assert len(chunks) == len(scene.kennedy), turn
        drawn = [np.linalg.svd(c)[2][-1] for c in chunks]  # the normal of each drawn great circle
        for k in scene.kennedy:
            assert min(np.linalg.norm(np.cross(k.normal, d)) for d in drawn) < 1e-3, turn
    _close(page)


def test_an_undefined_ratio_reads_ratio_dash(browser, tmp_path):
    """A double-rocker's input dead centre (type II, located at the fold): no ratio there."""
    import re

    from spherikin import families
    from spherikin.plot.report import write_report
    from spherikin.spec import mechanism_from_dict

    mech = mechanism_from_dict(families.four_bar(*(math.radians(d) for d in (60, 50, 30, 45, 60))))
    path = write_report(mech, tmp_path / "rocker.html", step=math.radians(2), plotly="inline")
    page = _open(browser, path)
    seen = 0
    for k in range(page.locator("button.goto").count()):
        button = page.locator("button.goto").nth(k)
        button.click()
        _drawn(page)
        state = page.evaluate("window.spherikinReport.state()")
        if state["type"] == "II":
            assert re.fullmatch(r"type II( \([0-9ab, ]+\))? · ratio —", page.text_content("#status"))
            seen += 1
        elif state["type"] == "I":
            assert page.text_content("#status").endswith("· ratio 0.000")
    assert seen >= 1
    _close(page)
