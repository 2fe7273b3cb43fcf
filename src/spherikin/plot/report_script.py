"""The report page's script: it decodes the poses (:mod:`spherikin.plot.report_data`) and
draws the one shown.

For each pose it joins the joints' points by great-circle arcs (slerp, the links of
:mod:`spherikin.plot.scene`), labels the joints (those within 1.5 degrees share one label,
as :func:`spherikin.plot.scene.joint_labels`), draws the sliders' guides, the primary and secondary poles
at the end of their axis facing the first view and the Kennedy great circles through the
poles of every triple of links (as :func:`spherikin.plot.scene.kennedy_circles`), and
writes the status line, the pole table and the marks on the map and the sweep. The
controls: a slider per input (arrow keys step one pose), play / pause (the last input
moved turns, looping over its range), the speed, a click on the map of the input plane
(both inputs at once) and the located singular poses, each a button.

``window.spherikinReport`` lets a test read the state (``state()``), set a pose
(``go(set, index)``) and find the traces drawn per pose (``traces``: one per link, the
guides, the joints, the primary and the secondary poles, the Kennedy circles).
"""

from __future__ import annotations

SCRIPT = r"""
(function () {
  "use strict";
  var R = JSON.parse(document.getElementById("spherikin-data").textContent);
  var FIG = JSON.parse(document.getElementById("spherikin-figures").textContent);
  var S = R.structure, QUANT = 32767, MISSING = -32768;

  // ------------------------------------------------------------------ decoding
  function bytes(s) {
    var bin = atob(s), u = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) { u[i] = bin.charCodeAt(i); }
    return u;
  }
  function int16(s) { var u = bytes(s); return new Int16Array(u.buffer, 0, u.length >> 1); }
  function unrle(list, n) {
    var out = new Uint8Array(n), p = 0;
    for (var i = 0; i < list.length; i += 2) { out.fill(list[i], p, p + list[i + 1]); p += list[i + 1]; }
    return out;
  }
  R.sets.forEach(function (set, s) {
    set.index = s;
    set.n = set.shape.reduce(function (a, b) { return a * b; }, 1);
    set.codes = unrle(set.code, set.n);
    [set.joints, set.at, set.poles].forEach(function (qs) {
      qs.forEach(function (q) { if (q) { q.data = int16(q.q); } });
    });
  });

  // ------------------------------------------------------------------ geometry
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function norm(a) { return Math.sqrt(dot(a, a)); }
  function scale(a, s) { return [a[0] * s, a[1] * s, a[2] * s]; }
  function unit(a) { return scale(a, 1 / norm(a)); }
  function positive(p) {
    var t = 1e-9, s = Math.abs(p[0]) > t ? Math.sign(p[0]) : Math.abs(p[1]) > t ? Math.sign(p[1]) : Math.sign(p[2]) || 1;
    return scale(p, s);
  }
  function arc(p, q, n) {  // minor great-circle arc, as scene.arc_points
    var c = cross(p, q), omega = Math.atan2(norm(c), dot(p, q)), out = [], k, t;
    if (omega < 1e-12) { for (k = 0; k < n; k++) { out.push(p); } return out; }
    if (Math.PI - omega < 1e-9) {
      var perp = cross(p, [1, 0, 0]);
      if (norm(perp) < 0.1) { perp = cross(p, [0, 1, 0]); }
      perp = unit(perp);
      for (k = 0; k < n; k++) {
        t = Math.PI * k / (n - 1);
        out.push([Math.cos(t) * p[0] + Math.sin(t) * perp[0], Math.cos(t) * p[1] + Math.sin(t) * perp[1],
                  Math.cos(t) * p[2] + Math.sin(t) * perp[2]]);
      }
      return out;
    }
    var s = Math.sin(omega);
    for (k = 0; k < n; k++) {
      t = k / (n - 1);
      var a = Math.sin((1 - t) * omega) / s, b = Math.sin(t * omega) / s;
      out.push([a * p[0] + b * q[0], a * p[1] + b * q[1], a * p[2] + b * q[2]]);
    }
    return out;
  }
  function circle(axis, radius, n) {  // as scene.circle_points with its default start
    axis = unit(axis);
    var ref = [1, 0, 0], u = [ref[0] - dot(ref, axis) * axis[0], ref[1] - dot(ref, axis) * axis[1],
                               ref[2] - dot(ref, axis) * axis[2]];
    if (norm(u) < 1e-9) { u = cross(axis, [1, 0, 0]); if (norm(u) < 1e-9) { u = cross(axis, [0, 1, 0]); } }
    u = unit(u);
    var w = cross(axis, u), out = [], cr = Math.cos(radius), sr = Math.sin(radius);
    for (var k = 0; k < n; k++) {
      var phi = -Math.PI + 2 * Math.PI * k / (n - 1), c = Math.cos(phi), s = Math.sin(phi);
      out.push([cr * axis[0] + sr * (c * u[0] + s * w[0]), cr * axis[1] + sr * (c * u[1] + s * w[1]),
                cr * axis[2] + sr * (c * u[2] + s * w[2])]);
    }
    return out;
  }
  function kennedy(poles) {  // as scene.kennedy_circles
    var byPair = {}, numbers = [], found = [];
    S.poles.forEach(function (p, i) {
      if (poles[i]) { byPair[Math.min.apply(null, p.numbers) + "," + Math.max.apply(null, p.numbers)] = poles[i]; }
    });
    for (var l = 0; l < S.links.length; l++) { numbers.push(l); }
    function get(a, b) { return byPair[Math.min(a, b) + "," + Math.max(a, b)]; }
    for (var i = 0; i < numbers.length; i++) {
      for (var j = i + 1; j < numbers.length; j++) {
        for (var k = j + 1; k < numbers.length; k++) {
          var pts = [get(i, j), get(i, k), get(j, k)];
          if (!pts[0] || !pts[1] || !pts[2]) { continue; }
          var best = null, bestNorm = 1e-6;
          [[0, 1], [0, 2], [1, 2]].forEach(function (uv) {
            var c = cross(pts[uv[0]], pts[uv[1]]), nc = norm(c);
            if (nc > bestNorm) { best = scale(c, 1 / nc); bestNorm = nc; }
          });
          if (!best) { continue; }
          var same = found.some(function (nrm) { return norm(cross(nrm, best)) < 1e-6; });
          if (!same) { found.push(best); }
        }
      }
    }
    return found;
  }

  // ------------------------------------------------------------------ a pose
  function flat(set, idx) { var o = 0; for (var d = 0; d < set.shape.length; d++) { o = o * set.shape[d] + idx[d]; } return o; }
  function vec(set, q, idx) {
    if (!q) { return null; }
    var o = 0;
    for (var d = 0; d < set.shape.length; d++) { if (q.vary[d]) { o = o * set.shape[d] + idx[d]; } }
    if (q.data[3 * o] === MISSING) { return null; }
    return unit([q.data[3 * o] / QUANT, q.data[3 * o + 1] / QUANT, q.data[3 * o + 2] / QUANT]);
  }
  function deg(v) {
    var s = Math.abs(v * 10 - Math.round(v * 10)) < 1e-6 ? v.toFixed(1) : v.toFixed(4);
    if (/^-0\.0+$/.test(s)) { s = s.slice(1); }
    return (s.charAt(0) === "-" ? "" : "+") + s + "°";
  }
  function absolute(f) {
    // each moving input's absolute joint angle (the angle between its arcs), beside the offset
    var parts = [];
    Object.keys(f.values).forEach(function (n) {
      var a0 = S.absolute_at_file ? S.absolute_at_file[n] : null;
      if (a0 === null || a0 === undefined) { return; }
      var a = f.values[n] + a0;
      a = a - 360 * Math.floor((a + 180) / 360);
      parts.push(n + " " + deg(a));
    });
    return parts.length ? "absolute " + parts.join(", ") : "";
  }
  function fix3(r) { var s = r.toFixed(3); return /^-0\.0+$/.test(s) ? s.slice(1) : s; }
  function pose(set, idx) {
    var k = flat(set, idx), code = set.codes[k], f = {set: set.index, index: idx.slice(), code: code};
    f.assembled = (code & 7) > 0;
    f.type = f.assembled ? S.types[(code & 7) - 1] : "not assembled";
    f.conditions = set.conditions.filter(function (c, i) { return (code & (1 << (3 + i))) !== 0; });
    f.ratio = set.ratio ? set.ratio[k] : undefined;
    f.values = {};
    set.moving.forEach(function (n, d) { f.values[n] = set.values[d][idx[d]]; });
    set.held.forEach(function (n) { f.values[n] = 0; });
    f.angle = set.moving.map(function (n) { return n + " = " + deg(f.values[n]); }).join(", ") +
      (set.held.length && set.moving.length === 1 ? " (" + set.held.join(", ") + " at the file's pose)" : "");
    set.located.forEach(function (m) {
      if (m[0] === k) { f.located = {type: m[1], conditions: m[2]}; f.angle += " · located: type " + m[1]; }
    });
    if (!f.assembled) {
      f.text = "not assembled";
    } else {
      f.text = "type " + f.type + (f.conditions.length ? " (" + f.conditions.join(", ") + ")" : "");
      if (S.single) { f.text += " · ratio " + (f.ratio === null || f.ratio === undefined ? "—" : fix3(f.ratio)); }
      f.axes = set.joints.map(function (q) { return vec(set, q, idx); });
      f.points = f.axes.slice();
      S.sliders.forEach(function (j, s) { f.points[j] = vec(set, set.at[s], idx); });
      f.poles = S.poles.map(function (p, i) {
        return p.joint !== null ? positive(f.axes[p.joint]) : vec(set, set.poles[i], idx);
      });
    }
    f.color = S.colors[f.assembled ? f.type : "not assembled"] || S.colors["n/a"];
    return f;
  }

  // ------------------------------------------------------------------ drawing
  var view = S.view, T = R.traces;
  function polyline(chunks) {
    var x = [], y = [], z = [];
    chunks.forEach(function (c) {
      c.forEach(function (p) { x.push(p[0]); y.push(p[1]); z.push(p[2]); });
      x.push(null); y.push(null); z.push(null);
    });
    return [x, y, z];
  }
  function points(ps) { return [ps.map(function (p) { return p[0]; }), ps.map(function (p) { return p[1]; }),
                                ps.map(function (p) { return p[2]; })]; }
  function jointLabels(pts) {  // as scene.joint_labels: joints within 1.5 degrees share one label
    var first = [], text = S.joints.map(function () { return ""; }), near = Math.cos(1.5 * Math.PI / 180);
    pts.forEach(function (p, k) {
      for (var g = 0; g < first.length; g++) {
        if (dot(pts[first[g]], p) > near) { text[first[g]] += ", " + S.joints[k].name; return; }
      }
      first.push(k); text[k] = S.joints[k].name;
    });
    return text;
  }
  function toward(p) { return dot(p, view) >= 0 ? p : scale(p, -1); }
  function traces(f) {
    var out = [], ok = f.assembled;
    S.links.forEach(function (L) {
      var chunks = [];
      if (ok && L.joints.length >= 2) {
        var v = L.joints.map(function (j) { return f.points[j]; }), n = L.closed ? v.length : v.length - 1;
        for (var i = 0; i < n; i++) { chunks.push(arc(v[i], v[(i + 1) % v.length], 25)); }
      }
      out.push({xyz: polyline(chunks), text: [], hover: []});
    });
    out.push({xyz: polyline(ok ? S.sliders.map(function (j) {
      var a = f.axes[j], p = f.points[j];
      return circle(a, Math.acos(Math.max(-1, Math.min(1, dot(a, p)))), 121);
    }) : []), text: [], hover: []});
    out.push({xyz: points(ok ? f.points : []), text: ok ? jointLabels(f.points) : [],
              hover: ok ? S.joints.map(function (j) { return "joint " + j.name + " (" + j.type + ")"; }) : []});
    [true, false].forEach(function (primary) {
      var ps = [], text = [], hover = [];
      if (ok) {
        S.poles.forEach(function (p, i) {
          if ((p.joint !== null) === primary && f.poles[i]) {
            ps.push(toward(f.poles[i])); text.push(p.label); hover.push(p.label + ": " + p.links[0] + " / " + p.links[1]);
          }
        });
      }
      out.push({xyz: points(ps), text: text, hover: hover});
    });
    out.push({xyz: polyline(ok ? kennedy(f.poles).map(function (n) { return circle(n, Math.PI / 2, 73); }) : []),
              text: [], hover: []});
    return out;
  }
  var sphere = document.getElementById("sphere-view"), mapDiv = document.getElementById("map-view");
  var sweepDiv = document.getElementById("sweep-view");
  function draw3d(f) {
    var t = traces(f);
    return Plotly.restyle(sphere, {
      x: t.map(function (a) { return a.xyz[0]; }), y: t.map(function (a) { return a.xyz[1]; }),
      z: t.map(function (a) { return a.xyz[2]; }), text: t.map(function (a) { return a.text; }),
      hovertext: t.map(function (a) { return a.hover; })
    }, T.dynamic);
  }
  function drawMarks(f) {
    var jobs = [];
    if (mapDiv && FIG.map && FIG.mapSet === f.set) {
      var set = R.sets[f.set];
      jobs.push(Plotly.restyle(mapDiv, {x: [[set.values[0][f.index[0]]]], y: [[set.values[1][f.index[1]]]]},
                               [FIG.mapMarker]));
    }
    if (sweepDiv && FIG.sweep) {
      var v = R.sets[f.set].values[0][f.index[0]];
      jobs.push(Plotly.relayout(sweepDiv, {"shapes[0].x0": v, "shapes[0].x1": v}));
    }
    return Promise.all(jobs);
  }
  function poleRows(f) {
    var body = document.getElementById("pole-rows");
    body.textContent = "";
    if (!f.assembled) {
      var tr = document.createElement("tr"), td = document.createElement("td");
      td.colSpan = 5; td.textContent = "not assembled"; tr.appendChild(td); body.appendChild(tr);
      return;
    }
    S.poles.forEach(function (p, i) {
      var q = f.poles[i], row = [p.label, p.links[0] + " / " + p.links[1],
        q ? "(" + q.map(function (c) { var s = c.toFixed(4); return (/^-0\.0+$/.test(s) ? s.slice(1) : s).replace(/^(?!-)/, "+"); }).join(", ") + ")" : "—",
        p.joint !== null ? "yes" : "", q ? "yes" : "no"];
      var tr = document.createElement("tr");
      row.forEach(function (c) { var td = document.createElement("td"); td.textContent = c; tr.appendChild(td); });
      body.appendChild(tr);
    });
  }

  // ------------------------------------------------------------------ state and controls
  var cur = null, want = null, busy = false, active = S.inputs[0], timer = null;
  var owner = {};  // input -> [set, dim]
  R.sets.forEach(function (set, s) { set.moving.forEach(function (n, d) { if (!(n in owner)) { owner[n] = [s, d]; } }); });
  function sliderOf(n) { return document.getElementById("in-" + n); }
  function show(f) {
    document.getElementById("angle").textContent = f.angle;
    document.getElementById("absolute").textContent = absolute(f);
    var st = document.getElementById("status");
    st.textContent = f.text; st.style.background = f.color; st.setAttribute("data-type", f.type);
    S.inputs.forEach(function (n) {
      var o = owner[n], el = sliderOf(n), out = document.getElementById("val-" + n);
      if (!o || !el) { return; }
      var set = R.sets[o[0]];
      var i = o[0] === f.set ? f.index[o[1]] : set.home[o[1]];
      if (+el.value !== i) { el.value = i; }
      out.textContent = deg(set.values[o[1]][i]);
      el.parentNode.classList.toggle("moving", o[0] === f.set);
    });
    poleRows(f);
  }
  function flush() {
    if (busy || !want) { return; }
    var f = want; want = null; busy = true;
    Promise.all([draw3d(f), drawMarks(f)]).then(function () { busy = false; flush(); },
                                                function () { busy = false; flush(); });
  }
  function go(s, idx) {
    var set = R.sets[s];
    idx = idx.map(function (i, d) { return Math.max(0, Math.min(set.shape[d] - 1, i | 0)); });
    var f = pose(set, idx);
    if (sweepDiv && FIG.sweep && cur && cur.set !== s) {
      Plotly.restyle(sweepDiv, {visible: FIG.sweepSets.map(function (k) { return k === s; })});
      var shapes = {};
      FIG.sweepShapes.forEach(function (k, i) { if (k >= 0) { shapes["shapes[" + i + "].visible"] = k === s; } });
      Plotly.relayout(sweepDiv, shapes);
    }
    cur = f; want = f; show(f); flush();
    return f;
  }
  function moveInput(n, i) {
    var o = owner[n], idx = cur.set === o[0] ? cur.index.slice() : R.sets[o[0]].home.slice();
    idx[o[1]] = i; active = n;
    document.getElementById("play").textContent = timer ? "❚❚ pause " + active : "▶ play " + active;
    go(o[0], idx);
  }
  S.inputs.forEach(function (n) {
    var el = sliderOf(n);
    if (el) { el.addEventListener("input", function () { moveInput(n, +el.value); }); }
  });
  var playBtn = document.getElementById("play"), speed = document.getElementById("speed");
  function stop() { if (timer) { clearInterval(timer); timer = null; } playBtn.textContent = "▶ play " + active;
                    playBtn.setAttribute("aria-pressed", "false"); }
  function step() {
    if (busy) { return; }
    var o = owner[active], set = R.sets[o[0]], idx = cur.set === o[0] ? cur.index.slice() : set.home.slice();
    idx[o[1]] = (idx[o[1]] + (+speed.value || 1)) % set.shape[o[1]];
    go(o[0], idx);
  }
  playBtn.addEventListener("click", function () {
    if (timer) { stop(); return; }
    timer = setInterval(step, 40);
    playBtn.textContent = "❚❚ pause " + active; playBtn.setAttribute("aria-pressed", "true");
  });
  document.querySelectorAll("button.goto").forEach(function (b) {
    b.addEventListener("click", function () {
      stop(); var s = +b.getAttribute("data-set"), set = R.sets[s], idx = set.home.slice();
      idx[0] = +b.getAttribute("data-index"); active = set.moving[0]; go(s, idx);
    });
  });

  // ------------------------------------------------------------------ the figures
  var config = {displaylogo: false, responsive: true};
  Plotly.newPlot(sphere, FIG.sphere.data, FIG.sphere.layout, config);
  if (mapDiv && FIG.map) {
    Plotly.newPlot(mapDiv, FIG.map.data, FIG.map.layout, config).then(function () {
      mapDiv.on("plotly_click", function (e) {
        if (!e.points || !e.points.length) { return; }
        var set = R.sets[FIG.mapSet], p = {x: e.points[0].x, y: e.points[0].y}, L = mapDiv._fullLayout;
        if (e.event && L && L.xaxis && L.xaxis.p2d) {  // where the click was (the hover may lag behind)
          var r = mapDiv.getBoundingClientRect();
          p = {x: L.xaxis.p2d(e.event.clientX - r.left - L.xaxis._offset),
               y: L.yaxis.p2d(e.event.clientY - r.top - L.yaxis._offset)};
        }
        function nearest(vals, v) {
          var best = 0;
          for (var i = 1; i < vals.length; i++) { if (Math.abs(vals[i] - v) < Math.abs(vals[best] - v)) { best = i; } }
          return best;
        }
        stop(); go(FIG.mapSet, [nearest(set.values[0], p.x), nearest(set.values[1], p.y)]);
      });
    });
  }
  if (sweepDiv && FIG.sweep) { Plotly.newPlot(sweepDiv, FIG.sweep.data, FIG.sweep.layout, config); }

  window.spherikinReport = {
    go: function (s, idx) { stop(); return go(s, idx); },
    state: function () { return cur; },
    sets: R.sets.map(function (set) { return {moving: set.moving, held: set.held, values: set.values, shape: set.shape,
                                              home: set.home, located: set.located,
                                              conditions: set.conditions}; }),
    pose: function (s, idx) { return pose(R.sets[s], idx); },
    traces: T.dynamic,
    drawn: function () { return !busy && !want; }
  };
  var first = R.sets[0];
  window.spherikinFrames = first.shape.length === 1 ? first.values[0].map(function (v, i) {
    var f = pose(first, [i]);
    return {type: f.type, angle: f.angle, text: f.text};
  }) : [];
  go(0, first.home.slice());
})();
"""

__all__ = ["SCRIPT"]
