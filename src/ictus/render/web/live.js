/* ictus live page: draws what `ictus live --serve` streams over its WebSocket, in the off-line player's look
 * (player.css): the hand with a fading trail over the pattern's outline, flashing goal points and beat counter,
 * the tempo and the position/velocity curves of the last seconds. Plain JavaScript, no framework, no network
 * beyond the page's own server. */
(function () {
  "use strict";
  var TRAIL_S = 0.8, FLASH_S = 0.35, WINDOW_S = 5, TEMPO_S = 30, KEEP_S = 40;
  var $ = function (id) { return document.getElementById(id); };
  var el = { gesture: $("gesture"), tempo: $("tempo"), pos: $("pos"), vel: $("vel"), counter: $("counter"),
             status: $("status"), conn: $("conn"), time: $("time"), title: $("title") };
  var S = { hello: null, hand: [], beats: [], tempo: [], lastBeat: null, bpm: NaN, now: 0, frames: 0,
            drawn: { x: NaN, y: NaN }, messages: 0, ended: false, colors: {}, state: "" };

  function readColors() {
    var cs = getComputedStyle(document.documentElement);
    ["ink", "muted", "line", "accent", "x", "y", "tempo", "outline", "panel"].forEach(function (k) {
      S.colors[k] = cs.getPropertyValue("--" + k).trim() || "#888";
    });
  }
  function ctx2d(canvas) {
    var dpr = window.devicePixelRatio || 1, w = Math.max(1, canvas.clientWidth), h = Math.max(1, canvas.clientHeight);
    if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
      canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr);
    }
    var c = canvas.getContext("2d"); c.setTransform(dpr, 0, 0, dpr, 0, 0); c.clearRect(0, 0, w, h);
    return { c: c, w: w, h: h };
  }
  function range(vals, pad) {
    var lo = Infinity, hi = -Infinity;
    vals.forEach(function (v) { if (v < lo) lo = v; if (v > hi) hi = v; });
    if (!isFinite(lo)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; }
    var m = (hi - lo) * (pad || 0); return [lo - m, hi + m];
  }
  function fmt(s) { s = Math.max(0, s); var m = Math.floor(s / 60), r = s - 60 * m; return m + ":" + (r < 10 ? "0" : "") + r.toFixed(1); }

  function layout(w, h) {
    var pts = (S.hello && S.hello.outline.length ? S.hello.outline : [[-0.2, -0.2], [0.2, 0.2]]);
    var xr = range(pts.map(function (p) { return p[0]; }), 0.25), yr = range(pts.map(function (p) { return p[1]; }), 0.25);
    var m = Math.max(26, Math.min(w, h) * 0.08), s = Math.min((w - 2 * m) / (xr[1] - xr[0]), (h - 2 * m) / (yr[1] - yr[0]));
    var mx = (xr[0] + xr[1]) / 2, my = (yr[0] + yr[1]) / 2;
    return { toPx: function (x, y) { return [w / 2 + (x - mx) * s, h / 2 - (y - my) * s]; },
             toData: function (px, py) { return [mx + (px - w / 2) / s, my - (py - h / 2) / s]; } };
  }

  function drawGesture() {
    var g = ctx2d(el.gesture), c = g.c, col = S.colors, L = layout(g.w, g.h), i, q;
    var meter = S.hello ? S.hello.meter : 4, age = S.lastBeat ? S.now - S.lastBeat.t : Infinity;
    var flashing = age < FLASH_S, beatNo = S.lastBeat ? S.lastBeat.beat_in_bar : 0;
    if (S.hello && S.hello.outline.length > 1) {
      c.strokeStyle = col.outline; c.lineWidth = 6; c.lineJoin = "round"; c.globalAlpha = 0.55; c.beginPath();
      S.hello.outline.forEach(function (p, k) { q = L.toPx(p[0], p[1]); if (k) c.lineTo(q[0], q[1]); else c.moveTo(q[0], q[1]); });
      c.stroke(); c.globalAlpha = 1;
    }
    c.textAlign = "center"; c.textBaseline = "middle";
    ((S.hello && S.hello.goal_points) || []).forEach(function (p, k) {
      q = L.toPx(p[0], p[1]); var on = flashing && beatNo === k + 1, a = on ? 1 - age / FLASH_S : 0;
      c.fillStyle = on ? col.accent : col.panel; c.strokeStyle = on ? col.accent : col.muted; c.lineWidth = 2;
      c.beginPath(); c.arc(q[0], q[1], 11 + 6 * a, 0, 2 * Math.PI); c.fill(); c.stroke();
      c.fillStyle = on ? "#fff" : col.muted; c.font = "bold " + Math.round(12 + 6 * a) + "px system-ui, sans-serif";
      c.fillText(String(k + 1), q[0], q[1] + 0.5);
    });
    var prev = null;
    c.strokeStyle = col.accent; c.lineCap = "butt";
    for (i = 0; i < S.hand.length; i++) {
      var hnd = S.hand[i], a2 = 1 - (S.now - hnd.t) / TRAIL_S;
      q = L.toPx(hnd.x, hnd.y);
      if (prev && a2 > 0) { c.globalAlpha = Math.pow(a2, 1.6) * 0.9; c.lineWidth = 1 + 6 * a2; c.beginPath(); c.moveTo(prev[0], prev[1]); c.lineTo(q[0], q[1]); c.stroke(); }
      prev = q;
    }
    c.globalAlpha = 1;
    if (S.hand.length) {
      var last = S.hand[S.hand.length - 1], hp = L.toPx(last.x, last.y);
      if (flashing) { c.strokeStyle = col.accent; c.globalAlpha = 1 - age / FLASH_S; c.lineWidth = 3; c.beginPath(); c.arc(hp[0], hp[1], 12 + 40 * age / FLASH_S, 0, 2 * Math.PI); c.stroke(); c.globalAlpha = 1; }
      c.fillStyle = col.accent; c.strokeStyle = "#fff"; c.lineWidth = 3; c.beginPath(); c.arc(hp[0], hp[1], 10, 0, 2 * Math.PI); c.fill(); c.stroke();
      var back = L.toData(hp[0], hp[1]); S.drawn = { x: back[0], y: back[1], t: last.t };
    }
    if (S.lastBeat) {
      c.textAlign = "right"; c.textBaseline = "top"; c.font = "bold " + Math.round(Math.min(64, g.h * 0.14)) + "px system-ui, sans-serif";
      c.fillStyle = flashing ? col.accent : col.line; c.fillText(String(beatNo), g.w - 14, 10);
    }
    if (el.counter.children.length !== meter) {
      el.counter.textContent = "";
      for (var k = 1; k <= meter; k++) { var li = document.createElement("li"); li.textContent = k; el.counter.appendChild(li); }
    }
    Array.prototype.forEach.call(el.counter.children, function (li, k) {
      li.classList.toggle("current", k + 1 === beatNo); li.classList.toggle("on", flashing && k + 1 === beatNo);
    });
  }

  function drawSeries(canvas, series, t0, t1, withBeats) {
    var g = ctx2d(canvas), c = g.c, col = S.colors, padL = 40, padR = 10, padT = 8, padB = 18;
    var W = g.w - padL - padR, H = g.h - padT - padB; if (W < 10 || H < 10) return;
    var all = []; series.forEach(function (s) { s.v.forEach(function (v) { all.push(v); }); });
    var r = range(all, 0.08), X = function (t) { return padL + (t - t0) / (t1 - t0) * W; };
    var Y = function (v) { return padT + H - (v - r[0]) / (r[1] - r[0]) * H; };
    c.strokeStyle = col.line; c.lineWidth = 1; c.strokeRect(padL, padT, W, H);
    c.fillStyle = col.muted; c.font = "10px system-ui, sans-serif"; c.textAlign = "right"; c.textBaseline = "middle";
    c.fillText(+r[1].toPrecision(3), padL - 4, padT + 6); c.fillText(+r[0].toPrecision(3), padL - 4, padT + H - 6);
    if (withBeats) {
      S.beats.forEach(function (b) {
        if (b.t < t0 || b.t > t1) return;
        c.strokeStyle = col.muted; c.globalAlpha = b.beat_in_bar === 1 ? 0.55 : 0.22; c.beginPath(); c.moveTo(X(b.t), padT); c.lineTo(X(b.t), padT + H); c.stroke();
      });
      c.globalAlpha = 1;
    }
    series.forEach(function (s) {
      c.strokeStyle = s.color; c.lineWidth = 2; c.beginPath();
      for (var i = 0; i < s.t.length; i++) { var x = X(s.t[i]), y = Y(s.v[i]); if (i) c.lineTo(x, y); else c.moveTo(x, y); }
      c.stroke();
    });
  }

  function frame() {
    if (S.hello) {
      readColors();
      drawGesture();
      var t1 = Math.max(S.now, WINDOW_S), t0 = t1 - WINDOW_S, win = S.hand.filter(function (h) { return h.t >= t0; });
      var tt = win.map(function (h) { return h.t; });
      drawSeries(el.pos, [{ t: tt, v: win.map(function (h) { return h.x; }), color: S.colors.x }, { t: tt, v: win.map(function (h) { return h.y; }), color: S.colors.y }], t0, t1, true);
      drawSeries(el.vel, [{ t: tt, v: win.map(function (h) { return h.vx; }), color: S.colors.x }, { t: tt, v: win.map(function (h) { return h.vy; }), color: S.colors.y }], t0, t1, true);
      var tempo = S.tempo.filter(function (p) { return p.t >= S.now - TEMPO_S; });
      drawSeries(el.tempo, [{ t: tempo.map(function (p) { return p.t; }), v: tempo.map(function (p) { return p.bpm; }), color: S.colors.tempo }], Math.max(0, S.now - TEMPO_S), Math.max(S.now, 1), false);
      el.time.textContent = fmt(S.now);
      var bar = 0; S.beats.forEach(function (b) { if (b.beat_in_bar === 1) bar++; });
      el.status.textContent = "bar " + Math.max(bar, 1) + " · beat " + (S.lastBeat ? S.lastBeat.beat_in_bar : "–") + " · " +
        (isFinite(S.bpm) ? Math.round(S.bpm) : "–") + " BPM" + (S.state ? " · " + S.state : "");
      S.frames++;
    }
    requestAnimationFrame(frame);
  }

  function onMessage(ev) {
    var m = JSON.parse(ev.data); S.messages++;
    if (m.type === "hello") { S.hello = m; if (m.title) { el.title.textContent = m.title; document.title = m.title; } }
    else if (m.type === "hand") {
      S.hand.push(m); S.now = m.t;
      while (S.hand.length && S.hand[0].t < S.now - KEEP_S) S.hand.shift();
      if (S.hand.length > 4000) S.hand.splice(0, S.hand.length - 4000);
    } else if (m.type === "beat") { S.beats.push(m); S.lastBeat = m; if (S.beats.length > 512) S.beats.shift(); }
    else if (m.type === "tempo") { S.bpm = m.bpm; S.tempo.push({ t: S.now, bpm: m.bpm }); if (S.tempo.length > 2000) S.tempo.shift(); }
    else if (m.type === "state") S.state = m.name;
    else if (m.type === "end") { S.ended = true; el.conn.textContent = "the music has ended"; }
  }

  function connect() {
    var ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws");
    ws.onopen = function () { el.conn.textContent = "live"; };
    ws.onmessage = onMessage;
    ws.onclose = function () { if (!S.ended) el.conn.textContent = "disconnected"; };
    ws.onerror = function () { el.conn.textContent = "cannot connect to ictus live"; };
  }

  window.ictusLive = {
    ready: function () { return S.frames > 0; },
    handPosition: function () { return { x: S.drawn.x, y: S.drawn.y, t: S.drawn.t }; },
    lastHand: function () { var h = S.hand[S.hand.length - 1]; return h ? { x: h.x, y: h.y, t: h.t } : null; },
    beat: function () { return S.lastBeat; },
    beats: function () { return S.beats.length; },
    bpm: function () { return S.bpm; },
    messages: function () { return S.messages; },
    ended: function () { return S.ended; },
    counterText: function () { var on = el.counter.querySelector("li.current"); return on ? on.textContent : null; }
  };
  readColors();
  connect();
  requestAnimationFrame(frame);
})();
