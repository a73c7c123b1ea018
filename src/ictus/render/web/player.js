/* ictus web player: plays the music and conducts it (paper Fig. 12).
 *
 * Plain JavaScript, no framework, no network. The performances come from <script> files that push
 * schema "ictus.performance" documents onto window.ICTUS_DATA (docs/player.md), so the page also works
 * from file://. Everything drawn follows the audio element's clock: each animation frame reads
 * audio.currentTime and draws the gesture at that instant, so pausing, seeking and playbackRate move
 * the music and the gesture together.
 */
(function () {
  "use strict";

  var TRAIL_S = 0.8;        // length of the fading trail (s of music)
  var FLASH_S = 0.35;       // how long a beat number flashes (s of music)
  var WINDOW_S = 2.5;       // half-width of the position/velocity window (s)
  var SEEK_S = 5;           // arrow-key seek step (s)
  var SPEED_MIN = 0.5, SPEED_MAX = 1.5, SPEED_STEP = 0.05;

  var $ = function (id) { return document.getElementById(id); };
  var audio = $("audio");
  var el = {
    gesture: $("gesture"), tempo: $("tempo"), pos: $("pos"), vel: $("vel"), progress: $("progress"),
    play: $("play"), loop: $("loop"), speed: $("speed"), speedOut: $("speed-out"), model: $("model"),
    modelBox: $("model-box"), time: $("time"), duration: $("duration"), status: $("status"),
    counter: $("counter"), prevBeat: $("prev-beat"), nextBeat: $("next-beat"), loudUnit: $("loud-unit")
  };
  var state = {
    perfs: [], perf: null, loop: null, dirty: true, frames: 0, waiters: [], colors: {},
    drawn: { t: NaN, px: NaN, py: NaN, x: NaN, y: NaN, beat: -1, flashing: false },
    layout: null, lastCounterBeat: -2, lastCounterOn: null, drawMs: 0, audioError: null
  };

  // ---------------------------------------------------------------------------------------------- data
  function column(rows, k) {
    var out = new Float64Array(rows.length);
    for (var i = 0; i < rows.length; i++) out[i] = rows[i][k];
    return out;
  }

  function range(arrays, pad) {
    var lo = Infinity, hi = -Infinity;
    arrays.forEach(function (a) {
      for (var i = 0; i < a.length; i++) { if (a[i] < lo) lo = a[i]; if (a[i] > hi) hi = a[i]; }
    });
    if (!isFinite(lo)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; }
    var m = (hi - lo) * (pad || 0);
    return [lo - m, hi + m];
  }

  function prepare(doc) {
    var p = {
      doc: doc, model: String(doc.model), duration: +doc.duration,
      t: Float64Array.from(doc.t), px: column(doc.position, 0), py: column(doc.position, 1),
      vx: column(doc.velocity, 0), vy: column(doc.velocity, 1),
      bt: Float64Array.from(doc.beats.t), bib: Int32Array.from(doc.beats.beat_in_bar),
      meter: doc.beats.meter || 4,
      tt: Float64Array.from(doc.tempo.t), bpm: Float64Array.from(doc.tempo.bpm),
      lt: Float64Array.from(doc.loudness.t), lv: Float64Array.from(doc.loudness.value),
      ox: column(doc.outline || [], 0), oy: column(doc.outline || [], 1),
      gx: column(doc.goal_points || [], 0), gy: column(doc.goal_points || [], 1),
      unit: (doc.loudness && doc.loudness.unit) || "gain"
    };
    // the pattern of each meter section (its own outline and goal points when the document has them)
    p.patterns = (doc.patterns || []).map(function (s) {
      return {
        start: +s.start_s, label: String(s.time_signature), model: String(s.model || ""),
        ox: column(s.outline || [], 0), oy: column(s.outline || [], 1),
        gx: column(s.goal_points || [], 0), gy: column(s.goal_points || [], 1)
      };
    });
    p.patternStarts = Float64Array.from(p.patterns.map(function (s) { return s.start; }));
    p.xr = range([p.px, p.ox].concat(p.patterns.map(function (s) { return s.ox; })), 0);
    p.yr = range([p.py, p.oy].concat(p.patterns.map(function (s) { return s.oy; })), 0);
    p.posr = range([p.px, p.py], 0.08); p.velr = range([p.vx, p.vy], 0.08);
    p.bpmr = range([p.bpm], 0.15); p.loudr = range([p.lv], 0.05);
    if (p.unit === "gain") p.loudr[0] = Math.min(0, p.loudr[0]);
    p.downbeats = [];
    for (var i = 0; i < p.bt.length; i++) if (p.bib[i] === 1) p.downbeats.push(p.bt[i]);
    return p;
  }

  // index of the last element <= x in a sorted array, -1 if none
  function lastLE(arr, x) {
    var lo = 0, hi = arr.length - 1, ans = -1;
    while (lo <= hi) {
      var mid = (lo + hi) >> 1;
      if (arr[mid] <= x) { ans = mid; lo = mid + 1; } else hi = mid - 1;
    }
    return ans;
  }

  // linear interpolation of v(t) at time x, clamped at the ends (numpy.interp)
  function interp(t, v, x) {
    var n = t.length;
    if (!n) return NaN;
    if (x <= t[0]) return v[0];
    if (x >= t[n - 1]) return v[n - 1];
    var i = lastLE(t, x);
    var w = (x - t[i]) / (t[i + 1] - t[i]);
    return v[i] + w * (v[i + 1] - v[i]);
  }

  function duration() {
    var d = audio.duration;
    return isFinite(d) && d > 0 ? d : state.perf ? state.perf.duration : 0;
  }

  function fmt(s) {
    s = isFinite(s) ? Math.round(Math.max(0, s) * 10) / 10 : 0;  // round first: 59.96 s is 1:00.0
    var m = Math.floor(s / 60), r = s - 60 * m;
    return m + ":" + (r < 10 ? "0" : "") + r.toFixed(1);
  }

  // ---------------------------------------------------------------------------------------------- canvas
  function readColors() {
    var cs = getComputedStyle(document.documentElement);
    ["ink", "muted", "line", "accent", "x", "y", "tempo", "loud", "outline", "panel", "bg"].forEach(function (k) {
      state.colors[k] = cs.getPropertyValue("--" + k).trim() || "#888";
    });
  }

  // size the backing store to the element's CSS box × devicePixelRatio; return a context in CSS pixels
  function ctx2d(canvas) {
    var dpr = window.devicePixelRatio || 1;
    var w = Math.max(1, canvas.clientWidth), h = Math.max(1, canvas.clientHeight);
    var bw = Math.round(w * dpr), bh = Math.round(h * dpr);
    if (canvas.width !== bw || canvas.height !== bh) { canvas.width = bw; canvas.height = bh; }
    var c = canvas.getContext("2d");
    c.setTransform(dpr, 0, 0, dpr, 0, 0);
    c.clearRect(0, 0, w, h);
    return { c: c, w: w, h: h };
  }

  // data (metres) → CSS pixels of the gesture canvas: equal scales on x and y, y up
  function gestureLayout(w, h, p) {
    var m = Math.max(26, Math.min(w, h) * 0.08);
    var dx = p.xr[1] - p.xr[0], dy = p.yr[1] - p.yr[0];
    var s = Math.min((w - 2 * m) / dx, (h - 2 * m) / dy);
    return {
      s: s, cx: w / 2, cy: h / 2, mx: (p.xr[0] + p.xr[1]) / 2, my: (p.yr[0] + p.yr[1]) / 2,
      toPx: function (x, y) { return [this.cx + (x - this.mx) * this.s, this.cy - (y - this.my) * this.s]; },
      toData: function (px, py) { return [this.mx + (px - this.cx) / this.s, this.my - (py - this.cy) / this.s]; }
    };
  }

  function niceStep(span, target) {
    var raw = span / Math.max(1, target), mag = Math.pow(10, Math.floor(Math.log10(raw)));
    var n = raw / mag;
    return (n < 1.5 ? 1 : n < 3.5 ? 2 : n < 7.5 ? 5 : 10) * mag;
  }

  function drawGesture(now) {
    var p = state.perf, col = state.colors, g = ctx2d(el.gesture), c = g.c;
    var L = gestureLayout(g.w, g.h, p);
    state.layout = L;
    var i, q;

    // scale bar (10 cm or whatever fits)
    var step = niceStep((p.xr[1] - p.xr[0]), 4), len = step * L.s;
    c.strokeStyle = col.muted; c.fillStyle = col.muted; c.lineWidth = 2;
    c.beginPath(); c.moveTo(14, g.h - 14); c.lineTo(14 + len, g.h - 14); c.stroke();
    c.font = "11px system-ui, sans-serif"; c.textBaseline = "bottom"; c.textAlign = "left";
    c.fillText((step * 100 >= 1 ? +(step * 100).toPrecision(2) + " cm" : +(step * 1000).toPrecision(2) + " mm"), 14, g.h - 18);

    // the pattern in use: its outline (one bar of the gesture) and goal points, else the document's
    var pat = patternAt(p, now);
    var ox = pat && pat.ox.length > 1 ? pat.ox : p.ox, oy = pat && pat.ox.length > 1 ? pat.oy : p.oy;
    var gx = pat && pat.gx.length ? pat.gx : p.gx, gy = pat && pat.gx.length ? pat.gy : p.gy;
    if (ox.length > 1) {
      c.strokeStyle = col.outline; c.lineWidth = 6; c.lineJoin = "round"; c.lineCap = "round"; c.globalAlpha = 0.55;
      c.beginPath();
      for (i = 0; i < ox.length; i++) { q = L.toPx(ox[i], oy[i]); if (i) c.lineTo(q[0], q[1]); else c.moveTo(q[0], q[1]); }
      c.stroke(); c.globalAlpha = 1;
    }
    if (pat) {  // the meter and pattern being beaten (top left)
      c.fillStyle = col.ink; c.textAlign = "left"; c.textBaseline = "top";
      c.font = "bold 16px system-ui, sans-serif";
      c.fillText(pat.label + (pat.model ? " · " + pat.model : ""), 14, 12);
    }

    var bi = lastLE(p.bt, now), age = bi >= 0 ? now - p.bt[bi] : Infinity;
    var flashing = age < FLASH_S, beatNo = bi >= 0 ? p.bib[bi] : 0;

    // goal points with their beat numbers; the current one flashes
    c.textAlign = "center"; c.textBaseline = "middle";
    for (i = 0; i < gx.length; i++) {
      q = L.toPx(gx[i], gy[i]);
      var on = flashing && beatNo === i + 1, k = on ? 1 - age / FLASH_S : 0;
      c.fillStyle = on ? col.accent : col.panel; c.strokeStyle = on ? col.accent : col.muted; c.lineWidth = 2;
      c.beginPath(); c.arc(q[0], q[1], 11 + 6 * k, 0, 2 * Math.PI); c.fill(); c.stroke();
      c.fillStyle = on ? "#fff" : col.muted; c.font = "bold " + Math.round(12 + 6 * k) + "px system-ui, sans-serif";
      c.fillText(String(i + 1), q[0], q[1] + 0.5);
    }

    // fading trail over the last TRAIL_S seconds of the trajectory (from the data, so it is right after a seek)
    var j0 = Math.max(0, lastLE(p.t, now - TRAIL_S)), j1 = lastLE(p.t, now);
    var hx = interp(p.t, p.px, now), hy = interp(p.t, p.py, now);
    c.lineCap = "butt"; c.lineJoin = "round"; c.strokeStyle = col.accent;
    var prev = null;
    for (i = j0; i <= j1 + 1; i++) {
      var tx, ty, ti;
      if (i > j1) { tx = hx; ty = hy; ti = now; } else { tx = p.px[i]; ty = p.py[i]; ti = p.t[i]; }
      q = L.toPx(tx, ty);
      if (prev) {
        var a = 1 - (now - ti) / TRAIL_S;
        if (a > 0) {
          c.globalAlpha = Math.pow(a, 1.6) * 0.9; c.lineWidth = 1 + 6 * a;
          c.beginPath(); c.moveTo(prev[0], prev[1]); c.lineTo(q[0], q[1]); c.stroke();
        }
      }
      prev = q;
    }
    c.globalAlpha = 1;

    // the hand; a ring expands from it on each beat
    var hp = L.toPx(hx, hy);
    if (flashing) {
      c.strokeStyle = col.accent; c.globalAlpha = 1 - age / FLASH_S; c.lineWidth = 3;
      c.beginPath(); c.arc(hp[0], hp[1], 12 + 40 * age / FLASH_S, 0, 2 * Math.PI); c.stroke(); c.globalAlpha = 1;
    }
    c.fillStyle = col.accent; c.strokeStyle = "#fff"; c.lineWidth = 3;
    c.beginPath(); c.arc(hp[0], hp[1], 10, 0, 2 * Math.PI); c.fill(); c.stroke();

    // the big flashing beat number (top right)
    if (bi >= 0) {
      c.textAlign = "right"; c.textBaseline = "top";
      c.font = "bold " + Math.round(Math.min(64, g.h * 0.14)) + "px system-ui, sans-serif";
      c.fillStyle = flashing ? col.accent : col.line;
      c.globalAlpha = flashing ? 0.35 + 0.65 * (1 - age / FLASH_S) : 1;
      c.fillText(String(beatNo), g.w - 14, 10); c.globalAlpha = 1;
    }

    // what was drawn, read back through the inverse transform (test hook)
    var back = L.toData(hp[0], hp[1]);
    state.drawn = { t: now, wall: performance.now(), px: hp[0], py: hp[1], x: back[0], y: back[1], beat: bi,
      beatInBar: beatNo, flashing: flashing, pattern: pat ? pat.label : null, goals: gx.length };
    updateCounter(bi, beatNo, flashing, gx.length || p.meter);
  }

  // the pattern (meter section) in use at time `now`, null if the document lists none
  function patternAt(p, now) {
    if (!p.patterns.length) return null;
    return p.patterns[Math.max(0, lastLE(p.patternStarts, now))];
  }

  function updateCounter(bi, beatNo, flashing, meter) {
    if (el.counter.children.length !== meter) {
      el.counter.textContent = "";
      for (var k = 1; k <= meter; k++) { var li = document.createElement("li"); li.textContent = k; el.counter.appendChild(li); }
      state.lastCounterBeat = -2;
    }
    if (bi === state.lastCounterBeat && flashing === state.lastCounterOn) return;
    state.lastCounterBeat = bi; state.lastCounterOn = flashing;
    Array.prototype.forEach.call(el.counter.children, function (li, k) {
      li.classList.toggle("current", k + 1 === beatNo);
      li.classList.toggle("on", flashing && k + 1 === beatNo);
    });
  }

  // one time-series chart: series over [t0, t1], y range, beat lines, a cursor at `now`
  function drawChart(canvas, o) {
    var g = ctx2d(canvas), c = g.c, col = state.colors;
    var padL = 40, padR = o.right ? 40 : 10, padT = 8, padB = 18;
    var W = g.w - padL - padR, H = g.h - padT - padB;
    if (W < 10 || H < 10) return;
    var X = function (t) { return padL + (t - o.t0) / (o.t1 - o.t0) * W; };
    c.font = "10px system-ui, sans-serif"; c.lineWidth = 1;

    // time grid
    var ts = niceStep(o.t1 - o.t0, Math.max(2, W / 70));
    c.fillStyle = col.muted; c.textAlign = "center"; c.textBaseline = "top"; c.strokeStyle = col.line;
    for (var tg = Math.ceil(o.t0 / ts) * ts; tg <= o.t1; tg += ts) {
      c.beginPath(); c.moveTo(X(tg), padT); c.lineTo(X(tg), padT + H); c.stroke();
      c.fillText(+tg.toFixed(2) + " s", X(tg), padT + H + 3);
    }
    // beats in the window (downbeats stronger)
    if (o.beats) {
      var p = state.perf, b0 = Math.max(0, lastLE(p.bt, o.t0)), b1 = lastLE(p.bt, o.t1);
      for (var b = b0; b <= b1; b++) {
        if (p.bt[b] < o.t0) continue;
        var down = p.bib[b] === 1;
        c.strokeStyle = col.muted; c.globalAlpha = down ? 0.55 : 0.22; c.lineWidth = down ? 1.5 : 1;
        c.beginPath(); c.moveTo(X(p.bt[b]), padT); c.lineTo(X(p.bt[b]), padT + H); c.stroke();
        c.globalAlpha = 1; c.fillStyle = col.muted; c.textBaseline = "top";
        c.fillText(String(p.bib[b]), X(p.bt[b]) + 6, padT + 1);
      }
    }
    o.series.forEach(function (s, si) {
      var r = s.range, Y = function (v) { return padT + H - (v - r[0]) / (r[1] - r[0]) * H; };
      if (!si || s.axis) {  // y labels: the first series on the left, a second axis on the right
        var ys = niceStep(r[1] - r[0], Math.max(2, H / 28));
        c.fillStyle = s.axis === "right" ? s.color : col.muted; c.textBaseline = "middle";
        c.textAlign = s.axis === "right" ? "left" : "right";
        for (var yg = Math.ceil(r[0] / ys) * ys; yg <= r[1]; yg += ys) {
          var yy = Y(yg), lab = +yg.toPrecision(3);
          if (s.axis !== "right") {
            c.strokeStyle = col.line; c.lineWidth = 1; c.beginPath(); c.moveTo(padL, yy); c.lineTo(padL + W, yy); c.stroke();
          }
          c.fillText(String(Math.abs(lab) < 1e-12 ? 0 : lab), s.axis === "right" ? padL + W + 4 : padL - 4, yy);
        }
      }
      var i0 = Math.max(0, lastLE(s.t, o.t0)), i1 = Math.min(s.t.length - 1, lastLE(s.t, o.t1) + 1);
      if (i1 < i0) return;
      var stride = Math.max(1, Math.floor((i1 - i0) / (2 * W)));
      c.save(); c.beginPath(); c.rect(padL, padT, W, H); c.clip();
      c.beginPath();
      for (var i = i0; i <= i1; i += stride) { var x = X(s.t[i]), y = Y(s.v[i]); if (i === i0) c.moveTo(x, y); else c.lineTo(x, y); }
      if (s.fill) {
        c.lineTo(X(s.t[i1]), padT + H); c.lineTo(X(s.t[i0]), padT + H); c.closePath();
        c.fillStyle = s.color; c.globalAlpha = 0.16; c.fill(); c.globalAlpha = 1;
      } else {
        c.strokeStyle = s.color; c.lineWidth = s.width || 2; c.lineJoin = "round"; c.stroke();
      }
      c.restore();
    });
    // cursor
    var cx = X(o.now);
    c.strokeStyle = col.accent; c.lineWidth = 2;
    c.beginPath(); c.moveTo(cx, padT); c.lineTo(cx, padT + H); c.stroke();
    o.series.forEach(function (s) {
      if (s.fill || o.now < s.t[0] - 1e-9) return;
      var r = s.range, v = interp(s.t, s.v, o.now), yy = padT + H - (v - r[0]) / (r[1] - r[0]) * H;
      c.fillStyle = s.color; c.beginPath(); c.arc(cx, yy, 3.5, 0, 2 * Math.PI); c.fill();
    });
  }

  function drawCharts(now) {
    var p = state.perf, col = state.colors, d = duration();
    drawChart(el.tempo, {
      t0: 0, t1: Math.max(d, 1e-3), now: now, right: true, series: [
        { t: p.tt, v: p.bpm, range: p.bpmr, color: col.tempo, width: 2 },
        { t: p.lt, v: p.lv, range: p.loudr, color: col.loud, fill: true, axis: "right" },
        { t: p.lt, v: p.lv, range: p.loudr, color: col.loud, width: 1.2 }
      ]
    });
    var t0 = now - WINDOW_S, t1 = now + WINDOW_S;
    drawChart(el.pos, { t0: t0, t1: t1, now: now, beats: true, series: [
      { t: p.t, v: p.px, range: p.posr, color: col.x }, { t: p.t, v: p.py, range: p.posr, color: col.y }] });
    drawChart(el.vel, { t0: t0, t1: t1, now: now, beats: true, series: [
      { t: p.t, v: p.vx, range: p.velr, color: col.x }, { t: p.t, v: p.vy, range: p.velr, color: col.y }] });
  }

  function drawProgress(now) {
    var p = state.perf, col = state.colors, g = ctx2d(el.progress), c = g.c, d = duration();
    var padX = 8, W = g.w - 2 * padX, yMid = g.h / 2;
    var X = function (t) { return padX + (d > 0 ? t / d : 0) * W; };
    c.fillStyle = col.line; c.fillRect(padX, yMid - 4, W, 8);
    if (state.loop) {
      c.fillStyle = col.accent; c.globalAlpha = 0.18;
      c.fillRect(X(state.loop.start), 2, X(state.loop.end) - X(state.loop.start), g.h - 4); c.globalAlpha = 1;
    }
    c.fillStyle = col.accent; c.globalAlpha = 0.7; c.fillRect(padX, yMid - 4, X(now) - padX, 8); c.globalAlpha = 1;
    // beat ticks: every beat short, downbeats long (Fig. 12's time progress bar)
    c.strokeStyle = col.muted;
    var minGap = W / Math.max(1, p.bt.length), showAll = minGap >= 3;
    for (var i = 0; i < p.bt.length; i++) {
      var down = p.bib[i] === 1;
      if (!down && !showAll) continue;
      var x = X(p.bt[i]);
      c.lineWidth = down ? 1.5 : 1; c.globalAlpha = down ? 0.9 : 0.5;
      c.beginPath(); c.moveTo(x, down ? 4 : yMid - 8); c.lineTo(x, down ? g.h - 4 : yMid + 8); c.stroke();
    }
    c.globalAlpha = 1;
    var hx = X(now);
    c.fillStyle = col.accent; c.strokeStyle = col.panel; c.lineWidth = 2;
    c.beginPath(); c.arc(hx, yMid, 7, 0, 2 * Math.PI); c.fill(); c.stroke();
    el.progress.setAttribute("aria-valuemax", d.toFixed(1));
    el.progress.setAttribute("aria-valuenow", now.toFixed(1));
    el.progress.setAttribute("aria-valuetext", fmt(now) + " of " + fmt(d));
  }

  function drawText(now) {
    var p = state.perf, bi = lastLE(p.bt, now);
    el.time.textContent = fmt(now);
    el.duration.textContent = fmt(duration());
    if (state.audioError) return;
    var bar = 0;
    for (var k = 0; k < p.downbeats.length && p.downbeats[k] <= now; k++) bar = k + 1;
    var bpm = p.tt.length ? interp(p.tt, p.bpm, now) : NaN;
    var pat = patternAt(p, now);
    el.status.textContent = "bar " + Math.max(bar, 1) + " · beat " + (bi >= 0 ? p.bib[bi] : "–") + " · " +
      (isFinite(bpm) ? Math.round(bpm) : "–") + " BPM" + (pat ? " · " + pat.label : "");
  }

  // ---------------------------------------------------------------------------------------------- clock
  function frame() {
    var now = audio.currentTime || 0;
    if (state.perf) {
      if (state.loop && !audio.paused && now >= state.loop.end) {
        audio.currentTime = state.loop.start; now = state.loop.start;
      }
      var changed = state.dirty || now !== state.drawn.t || !audio.paused ||
        (state.drawn.flashing && now - state.perf.bt[Math.max(0, state.drawn.beat)] < FLASH_S + 0.05);
      if (changed) {
        state.dirty = false;
        var t0 = performance.now();
        drawGesture(now); drawCharts(now); drawProgress(now); drawText(now);
        var ms = performance.now() - t0;
        state.drawMs = state.frames ? 0.95 * state.drawMs + 0.05 * ms : ms;  // smoothed cost of one frame
        state.frames++;
      }
    }
    var waiters = state.waiters; state.waiters = [];
    waiters.forEach(function (r) { r(state.drawn.t); });
    requestAnimationFrame(frame);
  }

  // ---------------------------------------------------------------------------------------------- controls
  function seek(t) {
    var d = duration();
    t = Math.max(0, Math.min(d > 0 ? d - 1e-3 : 0, t));
    if (state.loop && (t < state.loop.start - 1e-6 || t > state.loop.end)) setLoop(false);
    audio.currentTime = t;
    state.dirty = true;
  }

  function togglePlay() {
    if (audio.paused) {
      var pr = audio.play();
      if (pr && pr.catch) pr.catch(function (e) { el.status.textContent = "cannot play the audio: " + e.message; });
    } else audio.pause();
  }

  function syncPlayButton() {
    var playing = !audio.paused;
    el.play.innerHTML = playing ? "&#10074;&#10074;" : "&#9654;";
    el.play.setAttribute("aria-label", playing ? "Pause" : "Play");
    state.dirty = true;
  }

  function setSpeed(v) {
    v = Math.max(SPEED_MIN, Math.min(SPEED_MAX, Math.round(v / SPEED_STEP) * SPEED_STEP));
    audio.playbackRate = v; audio.defaultPlaybackRate = v;
    if ("preservesPitch" in audio) audio.preservesPitch = true;
    el.speed.value = String(v); el.speedOut.textContent = v.toFixed(2) + "×";
  }

  function setLoop(on) {
    var p = state.perf;
    if (on && p) {
      var now = audio.currentTime || 0, k = lastLE(p.downbeats, now);
      var start = k >= 0 ? p.downbeats[k] : 0;
      var end = k + 1 < p.downbeats.length ? p.downbeats[k + 1] : duration();
      if (k < 0 && p.downbeats.length) end = p.downbeats[0];
      state.loop = end > start ? { start: start, end: end } : null;
    } else state.loop = null;
    el.loop.setAttribute("aria-pressed", state.loop ? "true" : "false");
    state.dirty = true;
  }

  function stepBeat(dir) {
    var p = state.perf, now = audio.currentTime || 0, i = lastLE(p.bt, now + 1e-6);
    var target = dir > 0 ? p.bt[i + 1] : (i >= 0 && now - p.bt[i] > 0.15 ? p.bt[i] : p.bt[i - 1]);
    seek(target === undefined ? (dir > 0 ? duration() : 0) : target);
  }

  function setModel(i) {
    if (!state.perfs.length) return;
    i = ((i % state.perfs.length) + state.perfs.length) % state.perfs.length;
    state.perf = state.perfs[i];
    el.model.value = String(i);
    el.loudUnit.textContent = state.perf.unit;
    if (state.loop) setLoop(true);
    state.dirty = true;
  }

  function progressSeek(ev) {
    var r = el.progress.getBoundingClientRect(), padX = 8;
    var f = (ev.clientX - r.left - padX) / Math.max(1, r.width - 2 * padX);
    seek(Math.max(0, Math.min(1, f)) * duration());
  }

  function onKey(ev) {
    if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
    var tag = ev.target && ev.target.tagName, kind = ev.target && ev.target.type;
    var inField = tag === "SELECT" || (tag === "INPUT" && kind === "range");
    var k = ev.key, handled = true;
    if (k === " " || k === "Spacebar" || k === "k") togglePlay();
    else if ((k === "ArrowLeft" || k === "ArrowRight") && !inField) {
      var dir = k === "ArrowRight" ? 1 : -1;
      if (ev.shiftKey) stepBeat(dir); else seek((audio.currentTime || 0) + dir * SEEK_S);
    } else if (k === "Home") seek(0);
    else if (k === "End") seek(duration());
    else if (k === "l" || k === "L") setLoop(!state.loop);
    else if (k === "[" || k === "-") setSpeed(audio.playbackRate - SPEED_STEP);
    else if (k === "]" || k === "+" || k === "=") setSpeed(audio.playbackRate + SPEED_STEP);
    else if ((k === "m" || k === "M") && tag !== "SELECT") setModel(+el.model.value + 1);
    else handled = false;
    if (handled) ev.preventDefault();
  }

  function init() {
    readColors();
    var docs = (window.ICTUS_DATA || []).filter(function (d) { return d && d.schema === "ictus.performance"; });
    state.perfs = docs.map(prepare);
    if (!state.perfs.length) {
      el.status.textContent = "no performance data found next to this page (trajectory-*.js)";
      return;
    }
    state.perfs.forEach(function (p, i) {
      var o = document.createElement("option"); o.value = String(i); o.textContent = p.model; el.model.appendChild(o);
    });
    el.modelBox.hidden = state.perfs.length < 2;
    setModel(0);
    setSpeed(1);

    el.play.addEventListener("click", togglePlay);
    el.loop.addEventListener("click", function () { setLoop(!state.loop); });
    el.prevBeat.addEventListener("click", function () { stepBeat(-1); });
    el.nextBeat.addEventListener("click", function () { stepBeat(1); });
    el.speed.addEventListener("input", function () { setSpeed(+el.speed.value); });
    el.model.addEventListener("change", function () { setModel(+el.model.value); });
    el.progress.addEventListener("pointerdown", function (ev) {
      el.progress.setPointerCapture(ev.pointerId); state.dragging = true; progressSeek(ev);
    });
    el.progress.addEventListener("pointermove", function (ev) { if (state.dragging) progressSeek(ev); });
    el.progress.addEventListener("pointerup", function () { state.dragging = false; });
    el.progress.addEventListener("pointercancel", function () { state.dragging = false; });
    ["play", "pause", "ended"].forEach(function (n) { audio.addEventListener(n, syncPlayButton); });
    audio.addEventListener("ended", function () {  // a loop over the last bar goes round too
      if (state.loop) { audio.currentTime = state.loop.start; togglePlay(); }
    });
    ["seeked", "loadedmetadata", "durationchange", "ratechange"].forEach(function (n) {
      audio.addEventListener(n, function () { state.dirty = true; });
    });
    var audioFailed = function () {
      state.audioError = "cannot load the audio (" + audio.getAttribute("src") + ")";
      el.status.textContent = state.audioError;
    };
    audio.addEventListener("error", audioFailed);
    if (audio.error) audioFailed();  // it may have failed before this script ran
    document.addEventListener("keydown", onKey);
    window.addEventListener("resize", function () { state.dirty = true; });
    if (window.matchMedia) {
      var mq = window.matchMedia("(prefers-color-scheme: dark)");
      if (mq.addEventListener) mq.addEventListener("change", function () { readColors(); state.dirty = true; });
    }
    if (window.ResizeObserver) new ResizeObserver(function () { state.dirty = true; }).observe(document.body);
    requestAnimationFrame(frame);
  }

  // ---------------------------------------------------------------------------------------------- test hook
  window.ictusTest = {
    ready: function () { return state.frames > 0; },
    /** hand position in data units (m) as drawn in the last frame, read back from its pixel position */
    handPosition: function () { return { x: state.drawn.x, y: state.drawn.y }; },
    handPixel: function () { return { x: state.drawn.px, y: state.drawn.py }; },
    /** audio time (s) the last frame was drawn for */
    drawnTime: function () { return state.drawn.t; },
    /** page clock (performance.now(), ms) when the last frame was drawn */
    drawnWall: function () { return state.drawn.wall; },
    time: function () { return audio.currentTime; },
    model: function () { return state.perf ? state.perf.model : null; },
    models: function () { return state.perfs.map(function (p) { return p.model; }); },
    beat: function () { return { index: state.drawn.beat, beatInBar: state.drawn.beatInBar, flashing: state.drawn.flashing }; },
    /** time signature of the pattern drawn in the last frame (null without patterns) and its goal points */
    pattern: function () { return { label: state.drawn.pattern, goals: state.drawn.goals }; },
    loop: function () { return state.loop; },
    frames: function () { return state.frames; },
    /** smoothed time (ms) the page spends drawing one frame */
    drawMs: function () { return state.drawMs; },
    /** resolves with the drawn time after the next frame has been drawn */
    nextFrame: function () { state.dirty = true; return new Promise(function (r) { state.waiters.push(r); }); },
    expected: function (t) { var p = state.perf; return { x: interp(p.t, p.px, t), y: interp(p.t, p.py, t) }; }
  };

  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", init); else init();
})();
