"""The replay page's side panel (HTML, CSS, JavaScript), beside meshcat's 3D pane.

It follows meshcat's animation clock (`viewer.animator`): the endoscope frame of that moment,
the force plot per instrument (true force, the force shown with its sigma, coloured by band,
the haptic command, warning spans, events, a cursor; a click seeks), the cue's state and the
event log. Page options after `#` (e.g. `replay.html#t=4.2&panel=0`):

    t=SECONDS     pause at that time       panel=0   the 3D pane alone
    hide=a,b      hide scene nodes (robot, tissue, endoscope, cue, warning, event)
"""

from __future__ import annotations

__all__ = ["PANEL_CSS", "PANEL_HTML", "PANEL_JS"]

PANEL_CSS = """
body.sp-with-panel #meshcat-pane { width: calc(100vw - 440px) !important; }
#silsim-panel { position: fixed; right: 0; top: 0; width: 440px; height: 100vh;
  overflow-y: auto; box-sizing: border-box; padding: 8px 10px; background: #f7f7f8;
  border-left: 1px solid #c8c8cc; font: 12px/1.35 -apple-system, Segoe UI, Helvetica, Arial,
  sans-serif; color: #222; }
body.sp-no-panel #silsim-panel { display: none; }
#silsim-panel h1 { font-size: 14px; margin: 0 0 4px 0; }
#sp-ctl { display: flex; gap: 6px; align-items: center; margin: 4px 0 8px 0; }
#sp-ctl input { flex: 1; }
#sp-time { font-variant-numeric: tabular-nums; min-width: 70px; text-align: right; }
#sp-cam { position: relative; width: 256px; height: 256px; margin: 0 auto 4px auto;
  background: #222; color: #bbb; display: flex; align-items: center; justify-content: center; }
#sp-cam img { width: 256px; height: 256px; object-fit: contain; image-rendering: auto; }
#sp-cap { text-align: center; color: #666; margin-bottom: 6px; }
#sp-status { width: 100%; border-collapse: collapse; margin-bottom: 6px; }
#sp-status td, #sp-status th { border-bottom: 1px solid #ddd; padding: 2px 4px; text-align: left; }
.sp-chip { display: inline-block; width: 10px; height: 10px; border-radius: 2px;
  margin-right: 4px; vertical-align: -1px; }
canvas.sp-plot { display: block; width: 100%; height: 130px; margin-bottom: 4px;
  cursor: crosshair; }
#sp-legend { color: #555; margin: 2px 0 6px 0; }
#sp-events { max-height: 180px; overflow-y: auto; border-top: 1px solid #ddd; }
#sp-events div { padding: 1px 2px; cursor: pointer; white-space: nowrap; overflow: hidden;
  text-overflow: ellipsis; }
#sp-events div.past { color: #222; } #sp-events div.future { color: #aaa; }
#sp-events div.now { background: #ffe680; }
"""

PANEL_HTML = """
<div id="silsim-panel">
  <h1 id="sp-title"></h1>
  <div id="sp-ctl"><button id="sp-play">pause</button>
    <input id="sp-slider" type="range" min="0" max="1" step="0.01" value="0">
    <span id="sp-time"></span></div>
  <div id="sp-cam"><img id="sp-frame" alt=""><span id="sp-noframe">no endoscope frames
    recorded</span></div>
  <div id="sp-cap">endoscope <span id="sp-frame-t"></span></div>
  <table id="sp-status"><thead><tr><th></th><th>true</th><th>shown</th><th>band</th>
    <th>haptic</th><th>warning</th></tr></thead><tbody></tbody></table>
  <canvas class="sp-plot" id="sp-plot-left" width="840" height="260"></canvas>
  <canvas class="sp-plot" id="sp-plot-right" width="840" height="260"></canvas>
  <div id="sp-legend">black: true force &middot; dots: force shown (band colour, grey when
    withheld) with &plusmn;sigma &middot; magenta: haptic command (right axis) &middot;
    orange strip: warning &middot; dashed: events &middot; click to seek</div>
  <div id="sp-events"></div>
</div>
"""

PANEL_JS = r"""
(function () {
  const R = SILSIM_RUN, A = viewer.animator;
  const $ = (id) => document.getElementById(id);
  const params = new URLSearchParams(location.hash.slice(1));
  const withPanel = params.get("panel") !== "0";
  document.body.classList.add(withPanel ? "sp-with-panel" : "sp-no-panel");
  if (withPanel) viewer.gui.domElement.style.right = "440px";
  viewer.set_3d_pane_size();
  for (const name of (params.get("hide") || "").split(",").filter(Boolean)) {
    viewer.scene_tree.find(["meshcat", name]).object.visible = false;
  }
  viewer.set_dirty();
  $("sp-title").textContent = R.title;
  const slider = $("sp-slider");
  slider.max = R.duration;
  const RGB = R.colours;
  const rgb = (c) => "rgb(" + c.map((x) => Math.round(255 * x)).join(",") + ")";
  const idxAt = (arr, t) => {  // last index with arr[i] <= t (arr sorted), -1 if none
    let lo = 0, hi = arr.length - 1, ans = -1;
    while (lo <= hi) {
      const m = (lo + hi) >> 1;
      if (arr[m] <= t + 1e-9) { ans = m; lo = m + 1; } else hi = m - 1;
    }
    return ans;
  };
  const colourOf = (side, i) => {
    const s = R.ticks[side], b = R.bands[s.band[i]];
    if (b === "red") return "red";
    if (s.withheld[i] || b === "unknown") return "grey";
    return b;
  };
  const fmt = (x, d) => (x === null || x === undefined) ? "-" : x.toFixed(d);

  // status table
  const tbody = $("sp-status").querySelector("tbody");
  const rows = {};
  for (const side of ["left", "right"]) {
    const tr = document.createElement("tr");
    tr.innerHTML = "<th>" + side + "</th><td></td><td></td><td></td><td></td><td></td>";
    tbody.appendChild(tr); rows[side] = tr.children;
  }
  // events
  const evBox = $("sp-events"), evDivs = [];
  R.events.forEach(([t, text]) => {
    const d = document.createElement("div");
    d.textContent = t.toFixed(2) + " s  " + text; d.title = text;
    d.onclick = () => seek(t); evBox.appendChild(d); evDivs.push([t, d]);
  });
  if (!R.events.length) evBox.textContent = "no clamp or collision events";

  const bg = {};
  function background(side, W, H, L, pw, Tp, ph, X, Y, fmax) {
    const c = document.createElement("canvas"); c.width = W; c.height = H;
    const g = c.getContext("2d"), s = R.ticks[side], T = R.ticks.t;
    g.fillStyle = "#fff"; g.fillRect(L, Tp, pw, ph);
    const zone = (lo, hi, col) => { g.fillStyle = col; g.fillRect(L, Y(hi), pw, Y(lo) - Y(hi)); };
    zone(0, R.green_max_n, "rgba(30,180,60,0.08)");
    zone(R.green_max_n, R.red_min_n, "rgba(250,200,10,0.12)");
    zone(R.red_min_n, fmax, "rgba(230,10,10,0.10)");
    g.font = "20px sans-serif"; g.fillStyle = "#333";
    g.fillText(side + " [N]", 4, 20);
    for (let f = 0; f <= R.full_scale_n; f += 1) {
      g.fillStyle = "#666"; g.fillText(f.toFixed(0), L - 22, Y(f) + 7);
      g.strokeStyle = "#eee"; g.beginPath(); g.moveTo(L, Y(f)); g.lineTo(L + pw, Y(f)); g.stroke();
    }
    const decade = Math.floor(Math.log10(Math.max(R.duration, 1e-3) / 2));
    const step = Math.max(0.1, Math.pow(10, decade));
    for (let k = 0; k * step <= R.duration + 1e-9; k++) {
      const x = k * step;
      g.fillStyle = "#666"; g.fillText(x.toFixed(step < 1 ? 1 : 0), X(x) - 8, H - 8);
    }
    g.fillStyle = "rgba(255,140,0,0.85)";  // warning spans
    for (let i = 0; i < T.length; i++) if (s.warn[i]) {
      const x1 = X(T[i]), x2 = X(i + 1 < T.length ? T[i + 1] : T[i]);
      g.fillRect(x1, Tp - 8, Math.max(x2 - x1, 1), 6);
    }
    g.fillStyle = "rgba(120,120,140,0.22)";  // sigma around the force shown
    for (let i = 0; i < T.length; i++) if (s.est[i] !== null && s.sigma[i] !== null) {
      const y1 = Y(s.est[i] + s.sigma[i]), y2 = Y(s.est[i] - s.sigma[i]);
      g.fillRect(X(T[i]) - 1, y1, 2, y2 - y1);
    }
    const line = (vals, col, w) => {
      g.strokeStyle = col; g.lineWidth = w; g.beginPath(); let pen = false;
      for (let i = 0; i < T.length; i++) {
        if (vals[i] === null) { pen = false; continue; }
        const y = Y(Math.abs(vals[i]));
        if (pen) g.lineTo(X(T[i]), y); else { g.moveTo(X(T[i]), y); pen = true; }
      }
      g.stroke();
    };
    line(s.true, "#111", 2);
    const hs = R.haptic_full_scale_n;  // the haptic command on its own axis (right)
    line(s.cmd.map((v) => v === null ? null : Math.abs(v) * fmax / hs), "#c000c0", 1.5);
    g.fillStyle = "#c000c0";
    for (const f of [0, hs / 2, hs]) g.fillText(f.toFixed(0), L + pw + 4, Y(f * fmax / hs) + 7);
    for (let i = 0; i < T.length; i++) if (s.est[i] !== null) {
      g.fillStyle = rgb(RGB[colourOf(side, i)]); g.fillRect(X(T[i]) - 2, Y(s.est[i]) - 2, 4, 4);
    }
    g.strokeStyle = "rgba(200,150,0,0.9)"; g.setLineDash([6, 4]); g.lineWidth = 1.5;
    for (const [te] of R.events) {
      g.beginPath(); g.moveTo(X(te), Tp); g.lineTo(X(te), Tp + ph); g.stroke();
    }
    g.setLineDash([]); g.strokeStyle = "#999"; g.lineWidth = 1; g.strokeRect(L, Tp, pw, ph);
    return c;
  }
  function plot(side, t) {
    const c = $("sp-plot-" + side), g = c.getContext("2d"), W = c.width, H = c.height;
    const fmax = R.full_scale_n * 1.1, L = 60, Tp = 26, pw = W - L - 44, ph = H - Tp - 34;
    const X = (x) => L + pw * x / Math.max(R.duration, 1e-9);
    const Y = (f) => Tp + ph * (1 - Math.min(Math.max(f, 0), fmax) / fmax);
    if (!bg[side]) {
      bg[side] = background(side, W, H, L, pw, Tp, ph, X, Y, fmax);
      c.onclick = (ev) => {
        const r = c.getBoundingClientRect(), px = (ev.clientX - r.left) * W / r.width;
        seek((px - L) / pw * R.duration);
      };
    }
    g.clearRect(0, 0, W, H); g.drawImage(bg[side], 0, 0);
    g.strokeStyle = "#0060ff"; g.lineWidth = 2;
    g.beginPath(); g.moveTo(X(t), Tp - 10); g.lineTo(X(t), Tp + ph); g.stroke();
  }

  let shown = null;
  function draw(t) {
    $("sp-time").textContent = t.toFixed(2) + " s";
    slider.value = t;
    const i = idxAt(R.ticks.t, t);
    const at = Math.max(i, 0);
    for (const side of ["left", "right"]) {
      const s = R.ticks[side], cells = rows[side], col = colourOf(side, at);
      cells[1].textContent = fmt(s.true[at], 2) + " N";
      cells[2].textContent = s.withheld[at] ? "withheld"
        : fmt(s.est[at], 2) + " \u00b1 " + fmt(s.sigma[at], 2) + " N";
      cells[3].innerHTML = '<span class="sp-chip" style="background:' + rgb(RGB[col])
        + '"></span>' + R.bands[s.band[at]];
      cells[4].textContent = fmt(s.cmd[at], 2) + " N";
      cells[5].textContent = s.warn[at] ? "ON" : "off";
      cells[5].style.color = s.warn[at] ? "#d06000" : "#888";
      plot(side, t);
    }
    const f = idxAt(R.frames.t, t);
    if (f !== shown) {
      shown = f;
      const img = $("sp-frame");
      const none = $("sp-noframe");
      if (f >= 0) {
        img.src = "data:image/jpeg;base64," + R.frames.jpeg[f];
        img.style.display = ""; none.style.display = "none";
        $("sp-frame-t").textContent = "t = " + R.frames.t[f].toFixed(2) + " s";
      } else {
        img.style.display = "none"; none.style.display = "";
        none.textContent = R.frames.t.length ? "(no frame yet)" : "no endoscope frames recorded";
      }
    }
    for (const [te, d] of evDivs) {
      d.className = (te <= t) ? ((t - te <= R.event_show_s) ? "now" : "past") : "future";
    }
  }

  const clock = () => A.actions.reduce((m, a) => Math.max(m, a.time), 0);
  function seek(t) {
    t = Math.min(Math.max(t, 0), R.duration);
    A.pause(); A.seek(t); A.display_progress(t); $("sp-play").textContent = "play"; draw(t);
  }
  $("sp-play").onclick = () => {
    if (A.playing) { A.pause(); $("sp-play").textContent = "play"; }
    else {
      if (clock() >= R.duration - 1e-6) A.seek(0);
      A.play(); $("sp-play").textContent = "pause";
    }
  };
  slider.oninput = () => seek(parseFloat(slider.value));
  let last = -1;
  function tick() {
    const t = clock();
    if (t !== last) { last = t; draw(t); }
    if (!A.playing) $("sp-play").textContent = "play";
    requestAnimationFrame(tick);
  }
  if (params.has("t")) seek(parseFloat(params.get("t")));
  else if (params.get("play") === "0") seek(0);
  draw(clock());
  requestAnimationFrame(tick);
  document.title = R.title + " (ready)";
})();
"""
