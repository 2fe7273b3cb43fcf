"""The workbench's page: HTML, style and the script that asks the server for each pose.

The script keeps the current mechanism's file text and input offsets. A slider move (or
a typed value, or a click on the map) schedules one request to ``/api/pose``: events
within :data:`DEBOUNCE_MS` are merged and, while a request is out, only the latest
values wait, so that dragging never queues stale poses. The answer fills the 3-D view's
per-pose traces (``Plotly.restyle``), the badge, the measures' bars and the pole table.

``window.spherikinServe`` lets a test read the state (``state()``) and wait until every
request is answered (``idle()``).
"""

from __future__ import annotations

#: Milliseconds that merge slider events into one request.
DEBOUNCE_MS = 25

_CSS = """
* { box-sizing: border-box; }
body { font-family: system-ui, sans-serif; margin: 0 auto; padding: 0 12px 2em; max-width: 1500px; color: #222; }
h1 { font-size: 1.3em; margin: 0.5em 0 0.3em; }
.bar { display: flex; flex-wrap: wrap; gap: 8px 14px; align-items: center; padding: 6px 0;
  border-bottom: 1px solid #ddd; }
button, select { font: inherit; padding: 3px 9px; border: 1px solid #999; border-radius: 5px; background: #f6f6f6; }
button:hover { background: #e9eef5; cursor: pointer; }
#message { margin: 8px 0; padding: 8px 10px; border-radius: 6px; background: #fdecea; color: #8a1c12;
  border: 1px solid #f5c2bd; white-space: pre-wrap; }
#message:empty { display: none; }
#dims { display: flex; flex-wrap: wrap; gap: 6px 14px; padding: 6px 0; }
#dims:empty { display: none; }
#dims label { display: flex; gap: 4px; align-items: center; font-size: 0.92em; }
#dims input { width: 6.5em; font: inherit; }
.input-row { display: flex; align-items: center; gap: 8px; margin: 4px 0; }
.input-row label { font-weight: bold; min-width: 2.8em; }
.input-row input[type=range] { flex: 1 1 auto; }
.input-row input[type=number] { width: 7em; font: inherit; }
.input-row output { min-width: 9em; color: #555; font-variant-numeric: tabular-nums; }
.status { display: flex; flex-wrap: wrap; gap: 4px 14px; align-items: center; margin: 6px 0; }
#badge { padding: 0.25em 0.7em; border-radius: 6px; color: white; font-weight: bold; }
#angle { font-weight: bold; font-variant-numeric: tabular-nums; }
.views { display: grid; grid-template-columns: minmax(0, 5fr) minmax(0, 4fr); gap: 12px; }
#sphere { height: min(640px, 80vw); }
#map { height: 430px; width: 100%; display: none; }
#measures { height: 220px; }
.table-wrap { overflow-x: auto; max-width: 100%; }
table { border-collapse: collapse; font-size: 0.85em; } td, th { border-bottom: 1px solid #ddd; padding: 2px 6px; }
th { text-align: left; background: #f4f4f4; } td { font-variant-numeric: tabular-nums; white-space: nowrap; }
.muted { color: #666; font-size: 0.88em; }
@media (max-width: 900px) { .views { grid-template-columns: minmax(0, 1fr); } }
"""

_BODY = """
<h1>spherikin serve <span class="muted" id="title"></span></h1>
<div class="bar">
  <label>mechanism <select id="picker"></select></label>
  <label>open a file <input type="file" id="upload" accept=".yaml,.yml,.json"></label>
  <span>export:</span>
  <button id="export-file" type="button">mechanism file</button>
  <button id="export-png" type="button">figure (PNG)</button>
  <button id="export-json" type="button">analysis JSON</button>
</div>
<div id="dims"></div>
<div id="message" role="alert"></div>
<div id="inputs"></div>
<div class="status">
  <span id="angle"></span><span id="badge"></span><span id="summary"></span><span id="ratio"></span>
</div>
<div class="muted" id="note"></div>
<div class="views">
  <div id="sphere"></div>
  <div>
    <div id="map"></div>
    <div id="measures"></div>
    <div class="table-wrap"><table id="poles"><thead><tr><th>pole</th><th>links</th><th>point</th><th>determined</th><th>source</th></tr>
    </thead><tbody></tbody></table></div>
  </div>
</div>
<p class="muted">The Kennedy great circles: click their name in the legend. Inputs are turns from the file's
pose (degrees); each pose is solved on the file's assembly branch.</p>
"""

_SCRIPT = r"""
(function () {
  "use strict";
  var START = JSON.parse(document.getElementById("serve-start").textContent);
  var DEBOUNCE = %(debounce)d, MAX_UPLOAD = %(max_upload)d;
  var $ = function (id) { return document.getElementById(id); };
  var cur = {text: null, info: null, inputs: {}, pose: null, map: null, family: null}, families = {};
  var timer = null, busy = false, want = false, pending = 0, seq = 0;

  function api(path, body) {
    pending += 1;
    return fetch(path, {method: "POST", headers: {"Content-Type": "application/json"}, body: JSON.stringify(body)})
      .then(function (r) { return r.json().then(function (d) { return {ok: r.ok, status: r.status, data: d}; }); })
      .catch(function (e) { return {ok: false, status: 0, data: {error: "no answer from the server: " + e}}; })
      .finally(function () { pending -= 1; });
  }
  var said = "";  // what the message is about: "mechanism" or "pose"
  function say(text, about) { $("message").textContent = text || ""; said = text ? about : ""; }
  function unsay(about) { if (said === about) { say(""); } }
  function fmt(x, d) { return x === null || x === undefined ? "—" : (+x).toFixed(d); }
  function download(name, type, text) {
    var a = document.createElement("a");
    a.href = URL.createObjectURL(new Blob([text], {type: type}));
    a.download = name; document.body.appendChild(a); a.click(); a.remove();
  }
  function slug() { return (cur.info ? cur.info.name : "mechanism").replace(/[^A-Za-z0-9._-]+/g, "-"); }

  // ------------------------------------------------------------------ the mechanism
  function inputsPanel(info) {
    var box = $("inputs");
    box.textContent = "";
    info.inputs.forEach(function (n) {
      var row = document.createElement("div"), label = document.createElement("label");
      row.className = "input-row";
      label.textContent = n;
      var range = document.createElement("input"), num = document.createElement("input"),
          out = document.createElement("output");
      range.type = "range"; range.min = -180; range.max = 180; range.step = "any"; range.value = 0; range.id = "in-" + n;
      num.type = "number"; num.step = "any"; num.value = 0; num.id = "num-" + n;
      out.id = "abs-" + n;
      range.addEventListener("input", function () { set(n, +range.value, num); });
      num.addEventListener("change", function () {
        if (num.value !== "" && isFinite(+num.value)) { set(n, +num.value, range); }
      });
      row.appendChild(label); row.appendChild(range); row.appendChild(num); row.appendChild(out);
      box.appendChild(row);
    });
  }
  function set(n, value, other) {
    cur.inputs[n] = value;
    if (other) { other.value = value; }
    schedule();
  }
  function setAll(values) {
    Object.keys(values).forEach(function (n) {
      cur.inputs[n] = values[n];
      $("in-" + n).value = values[n]; $("num-" + n).value = values[n];
    });
    schedule();
  }
  function dimsPanel(fam) {
    var box = $("dims");
    box.textContent = "";
    if (!fam) { return; }
    families[fam].forEach(function (f) {
      var label = document.createElement("label"), el;
      label.textContent = f.name.replace(/_/g, "-") + (f.sign ? "" : " (°)");
      if (f.sign) {
        el = document.createElement("select");
        [1, -1].forEach(function (s) { var o = document.createElement("option"); o.value = s; o.textContent = s > 0 ? "+1" : "-1"; el.appendChild(o); });
      } else {
        el = document.createElement("input"); el.type = "number"; el.step = "any";
      }
      el.value = f.value; el.id = "dim-" + f.name; el.dataset.name = f.name;
      el.addEventListener("change", function () { loadFamily(fam); });
      label.appendChild(el); box.appendChild(label);
    });
  }
  function loadFamily(fam) {
    var dims = {};
    families[fam].forEach(function (f) {
      var v = $("dim-" + f.name).value;
      dims[f.name] = v === "" ? NaN : +v;
    });
    return load({family: fam, dimensions: dims}, fam);
  }
  function load(body, fam) {
    return api("/api/mechanism", body).then(function (r) {
      if (!r.ok) { say(r.data.error, "mechanism"); return false; }
      say("");
      var info = r.data, same = cur.info && cur.info.inputs.join() === info.inputs.join() && fam && cur.family === fam;
      cur.info = info; cur.text = info.text; cur.family = fam || null;
      $("title").textContent = info.name;
      var fig = info.figure;
      return Plotly.react($("sphere"), fig.data, fig.layout, {responsive: true, displaylogo: false}).then(function () {
        if (!same) {
          cur.inputs = {};
          info.inputs.forEach(function (n) { cur.inputs[n] = 0; });
          inputsPanel(info);
        }
        schedule();
        return drawMap(info);
      }).then(function () { return true; });
    });
  }
  function drawMap(info) {
    var div = $("map");
    cur.map = null;
    if (!info.map) { Plotly.purge(div); div.style.display = "none"; return Promise.resolve(); }
    return api("/api/map", {mechanism: cur.text}).then(function (r) {
      if (!r.ok) { say(r.data.error, "map"); return; }
      if (cur.text !== info.text) { return; }
      cur.map = r.data;
      div.style.display = "block";
      return Plotly.newPlot(div, r.data.figure.data, r.data.figure.layout, {displaylogo: false, responsive: true}).then(function () {
        div.on("plotly_click", function (e) {
          if (!e.points || !e.points.length) { return; }
          var v = {}; v[cur.map.inputs[0]] = +e.points[0].x; v[cur.map.inputs[1]] = +e.points[0].y;
          setAll(v);
        });
        markMap();
      });
    });
  }
  function markMap() {
    if (!cur.map) { return; }
    var a = cur.map.inputs[0], b = cur.map.inputs[1];
    Plotly.restyle($("map"), {x: [[cur.inputs[a]]], y: [[cur.inputs[b]]]}, [cur.map.marker]);
  }

  // ------------------------------------------------------------------ one pose
  function schedule() {
    if (timer) { clearTimeout(timer); }
    timer = setTimeout(function () { timer = null; send(); }, DEBOUNCE);
  }
  function send() {
    if (busy) { want = true; return; }
    busy = true;
    var text = cur.text, body = {mechanism: text, inputs: Object.assign({}, cur.inputs), view: cur.info.view};
    var mine = ++seq;
    api("/api/pose", body).then(function (r) {
      if (text !== cur.text || mine !== seq) { return; }
      if (!r.ok) { say(r.data.error, "pose"); return; }
      unsay("pose");
      return show(r.data);
    }).finally(function () {
      busy = false;
      if (want) { want = false; send(); }
    });
  }
  function show(p) {
    cur.pose = p;
    var t = p.traces, k = ["x", "y", "z", "text", "hovertext"], upd = {};
    k.forEach(function (key) { upd[key] = t.map(function (tr) { return tr[key] || []; }); });
    var labelled = [], sides = [];
    t.forEach(function (tr, i) { if (tr.textposition) { labelled.push(cur.info.dynamic[i]); sides.push(tr.textposition); } });
    var names = Object.keys(p.inputs);
    $("angle").textContent = names.map(function (n) { return n + " = " + fmt(p.inputs[n], 2) + "°"; }).join(", ");
    names.forEach(function (n) {
      var el = $("abs-" + n);
      if (el) { el.textContent = "absolute " + fmt(p.absolute[n], 2) + "°"; }
    });
    var badge = $("badge");
    badge.textContent = p.type === "none" ? "no singularity" : "type " + p.type;
    badge.style.background = p.color;
    $("summary").textContent = p.summary + (p.conditions.length ? " · conditions " + p.conditions.join(", ") : "");
    var subs = Object.keys(p.ratios);
    function num(r) { return r === null || r === undefined ? "undefined" : (+r).toPrecision(6); }
    $("ratio").textContent = subs.length && (p.ratio === null || p.ratio === undefined) ?
      "ratios of the sub-mechanisms: " + subs.map(function (n) { return n + " " + num(p.ratios[n]); }).join(", ") :
      "ratio " + num(p.ratio);
    $("note").textContent = (p.via ? "pose: " + p.via + ". " : "") + (p.note ? "note: " + p.note : "");
    var body = $("poles").tBodies[0];
    body.textContent = "";
    p.poles.forEach(function (q) {
      var tr = document.createElement("tr");
      [q.label, q.links.join("–"), q.point ? "(" + q.point.map(function (c) { return (c >= 0 ? "+" : "") + c.toFixed(4); }).join(", ") + ")" : "—",
       q.determined ? "yes" : "no", q.source].forEach(function (c) {
        var td = document.createElement("td"); td.textContent = c; tr.appendChild(td);
      });
      body.appendChild(tr);
    });
    var mnames = Object.keys(p.measures);
    var bars = [{type: "bar", x: mnames, y: mnames.map(function (m) { return Math.max(Math.abs(p.measures[m] || 0), 1e-16); }),
                 marker: {color: mnames.map(function (m) { return p.conditions.indexOf(m) >= 0 ? "#c0392b" : "#4f7cac"; })},
                 hovertemplate: "%%{x}: %%{y:.3e}<extra></extra>"}];
    markMap();
    return Promise.all([
      Plotly.restyle($("sphere"), upd, cur.info.dynamic).then(function () {
        return Plotly.restyle($("sphere"), {textposition: sides}, labelled);
      }),
      Plotly.react($("measures"), bars, {margin: {l: 55, r: 10, t: 28, b: 30}, title: {text: "measures (0 where a condition holds)", font: {size: 12}},
                                         xaxis: {type: "category"}, yaxis: {type: "log", exponentformat: "power"}, showlegend: false}, {displaylogo: false})]);
  }

  // ------------------------------------------------------------------ controls
  $("picker").addEventListener("change", function () {
    var v = $("picker").value, kind = v.split(":")[0], name = v.slice(kind.length + 1);
    if (kind === "family") { dimsPanel(name); loadFamily(name); }
    else if (kind === "builtin") { dimsPanel(null); load({mechanism: name}); }
  });
  $("upload").addEventListener("change", function () {
    var f = $("upload").files[0];
    if (!f) { return; }
    if (f.size > MAX_UPLOAD) { say(f.name + ": larger than " + MAX_UPLOAD + " bytes", "mechanism"); return; }
    f.text().then(function (text) {
      load({mechanism: text}).then(function (ok) {
        if (ok) { dimsPanel(null); addOption("file:" + f.name, f.name + " (file)"); $("picker").value = "file:" + f.name; }
      });
    });
  });
  function addOption(value, label, group) {
    var o = document.createElement("option"); o.value = value; o.textContent = label;
    (group || $("picker")).appendChild(o);
  }
  $("export-file").addEventListener("click", function () { if (cur.text) { download(slug() + ".yaml", "application/yaml", cur.text); } });
  $("export-json").addEventListener("click", function () {
    if (cur.pose) { download(slug() + "-analysis.json", "application/json", JSON.stringify(cur.pose.analysis, null, 2) + "\n"); }
  });
  $("export-png").addEventListener("click", function () {
    Plotly.downloadImage($("sphere"), {format: "png", width: 1000, height: 900, filename: slug()});
  });

  fetch("/api/catalogue").then(function (r) { return r.json(); }).then(function (c) {
    families = c.families;
    var g1 = document.createElement("optgroup"), g2 = document.createElement("optgroup");
    g1.label = "built-ins"; g2.label = "families (editable dimensions)";
    c.builtins.forEach(function (n) { addOption("builtin:" + n, n, g1); });
    Object.keys(c.families).forEach(function (n) { addOption("family:" + n, "new " + n, g2); });
    $("picker").appendChild(g1); $("picker").appendChild(g2);
    if (c.builtins.indexOf(START) >= 0) { $("picker").value = "builtin:" + START; }
    else { addOption("file:start", "the given file"); $("picker").value = "file:start"; }
    return load({mechanism: START});
  });

  window.spherikinServe = {
    state: function () { return {inputs: cur.inputs, pose: cur.pose, text: cur.text, info: cur.info, map: cur.map,
                                 message: $("message").textContent}; },
    idle: function () { return pending === 0 && !busy && !want && timer === null; }
  };
})();
"""


def page_html(start_json: str) -> str:
    """The page; `start_json` is the JSON string of the mechanism it opens on."""
    from .core import MAX_BODY

    script = _SCRIPT % {"debounce": DEBOUNCE_MS, "max_upload": MAX_BODY // 2}
    start = start_json.replace("<", "\\u003c")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            "<link rel=\"icon\" href=\"data:,\"><title>spherikin serve</title>"
            f"<style>{_CSS}</style><script src=\"plotly.min.js\"></script></head><body>{_BODY}"
            f"<script type=\"application/json\" id=\"serve-start\">{start}</script>"
            f"<script>{script}</script></body></html>\n")


__all__ = ["DEBOUNCE_MS", "page_html"]
