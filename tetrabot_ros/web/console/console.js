// tetrabot_ros operator console: plain JavaScript, no build step, no external files.
// State arrives as JSON text on one WebSocket; images as binary frames:
// byte 0 the stream (0 camera, 1 depth), bytes 1-8 the image stamp (float64 LE, s), then JPEG.
// Page -> node: {"type": "stick", "x", "y", "deadman"} at 20 Hz while driving and
// {"type": "button", "name"}; the node validates both (README, "Operator console").
'use strict';
(function () {
  const SEND_HZ = 20;
  const STREAMS = ['camera', 'depth'];
  const token = new URLSearchParams(location.search).get('token');
  const stats = {frames: {camera: 0, depth: 0}, latencyMs: [], states: 0, connected: false,
                 sent: 0, gamepad: {id: null, armed: false}};
  const ui = {state: null, driving: false};
  window.tetrabotConsole = {stats: stats, ui: ui};
  const $ = (id) => document.getElementById(id);
  let ws = null;

  // --- connection ----------------------------------------------------------------
  function connect() {
    const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
    const query = token ? '?token=' + encodeURIComponent(token) : '';
    ws = new WebSocket(scheme + '//' + location.host + '/ws' + query);
    ws.binaryType = 'arraybuffer';
    ws.onopen = () => { stats.connected = true; badge('link', 'connected', 'ok'); };
    ws.onclose = () => {
      stats.connected = false;
      release();                       // nothing more is sent; the mapper's joy_timeout stops
      badge('link', 'disconnected', 'bad');
      setTimeout(connect, 1000);
    };
    ws.onmessage = (event) => {
      if (typeof event.data === 'string') { showState(JSON.parse(event.data)); }
      else { showFrame(event.data); }
    };
  }
  function send(message) {
    if (ws && ws.readyState === WebSocket.OPEN) { ws.send(JSON.stringify(message)); stats.sent++; }
  }
  function badge(id, text, cls) { const el = $(id); el.textContent = text; el.className = 'badge ' + (cls || ''); }

  // --- images --------------------------------------------------------------------
  const fps = {camera: [], depth: []};
  function showFrame(buffer) {
    const kind = STREAMS[new Uint8Array(buffer, 0, 1)[0]];
    if (!kind) { return; }
    const stamp = new DataView(buffer, 1, 8).getFloat64(0, true);
    const blob = new Blob([new Uint8Array(buffer, 9)], {type: 'image/jpeg'});
    createImageBitmap(blob).then((bitmap) => {
      const canvas = $(kind);
      if (canvas.width !== bitmap.width || canvas.height !== bitmap.height) {
        canvas.width = bitmap.width; canvas.height = bitmap.height;
      }
      canvas.getContext('2d').drawImage(bitmap, 0, 0);
      bitmap.close();
      requestAnimationFrame(() => {           // painted: publish-to-paint latency
        const now = Date.now();
        stats.frames[kind]++;
        if (kind === 'camera') {
          stats.latencyMs.push(now - stamp * 1000);
          if (stats.latencyMs.length > 2000) { stats.latencyMs.shift(); }
        }
        const times = fps[kind];
        times.push(now);
        while (times.length && now - times[0] > 1000) { times.shift(); }
        $(kind + '-fps').textContent = times.length + ' fps';
      });
    }).catch(() => {});
  }

  // --- state ---------------------------------------------------------------------
  const bars = [];
  function buildBars() {
    const box = $('pressures');
    for (let i = 0; i < 12; i++) {
      const bar = document.createElement('div');
      bar.className = 'pbar';
      bar.id = 'pressure-' + i;
      bar.innerHTML = '<div class="cmd"></div><div class="meas"></div>' +
        '<div class="lim lo"></div><div class="lim hi"></div>' +
        '<div class="lbl">' + (Math.floor(i / 3) + 1) + '.' + (i % 3 + 1) + '</div>';
      box.appendChild(bar);
      bars.push(bar);
    }
  }
  function fmt(v, digits) { return v === null || v === undefined ? '-' : Number(v).toFixed(digits); }
  function showState(s) {
    stats.states++;
    ui.state = s;
    ui.driving = s.driving;
    badge('role', s.driving ? 'driving' : 'viewing (' + s.clients + ' pages)', s.driving ? 'ok' : '');
    $('take-control').disabled = s.driving;
    $('notice').textContent = s.notice || '';
    const g = s.gait;
    $('mode').textContent = g ? g.mode : '-';
    $('orientation').textContent = g ? String(g.orientation) : '-';
    $('rho').textContent = g ? Object.entries(g.rho).map(
      ([role, r]) => role + ' ' + fmt(r * 1000, 0)).join(', ') : '-';
    $('remapping').textContent = g ? (g.remapping ? 'yes' : 'no') : '-';
    $('self-correcting').textContent = g ? (g.self_correcting ? 'yes' : 'no') : '-';
    $('saturated').textContent = g ? String(g.saturated) : '-';
    $('limited').textContent = g ? String(g.limited) : '-';
    const o = s.orientation;
    $('top-limb').textContent = o ? String(o.top_limb) : '-';
    $('front-limb').textContent = o ? String(o.front_limb) : '-';
    const ob = s.obstacle;
    $('range').textContent = ob ? (ob.range_m === null ? 'none' : fmt(ob.range_m, 2) + ' m') +
      ' (' + fmt(ob.age_s, 1) + ' s ago)' : '-';
    const d = s.diagnostics;
    const diag = $('diagnostics');
    diag.className = 'diag ' + (d ? d.level : 'STALE');
    diag.textContent = d ? d.level + ': ' + d.message : 'STALE';
    const p = s.pressures;
    const top = p.limits_bar ? p.limits_bar[1] * 1.15 : 3.5;
    const pct = (bar) => Math.max(0, Math.min(100, 100 * bar / top)) + '%';
    bars.forEach((bar, i) => {
      const c = p.commanded_bar ? p.commanded_bar[i] : null;
      const m = p.measured_bar ? p.measured_bar[i] : null;
      bar.querySelector('.cmd').style.height = c === null ? '0' : pct(c);
      bar.querySelector('.meas').style.bottom = m === null ? '-10px' : pct(m);
      bar.dataset.commanded = c === null ? '' : c.toFixed(3);
      bar.dataset.measured = m === null ? '' : m.toFixed(3);
      if (p.limits_bar) {
        bar.querySelector('.lo').style.bottom = pct(p.limits_bar[0]);
        bar.querySelector('.hi').style.bottom = pct(p.limits_bar[1]);
      }
      bar.title = 'limb ' + (Math.floor(i / 3) + 1) + ' muscle ' + (i % 3 + 1) +
        ': commanded ' + fmt(c, 2) + ' bar, measured ' + fmt(m, 2) + ' bar';
    });
  }

  // --- the stick: virtual joystick and Gamepad API ---------------------------------
  const stick = {x: 0, y: 0, held: false, source: null};
  function sendStick() { send({type: 'stick', x: stick.x, y: stick.y, deadman: stick.held}); }
  function release() {             // also disarms the gamepad until its deadman is let go
    const was = stick.held;
    stick.x = 0; stick.y = 0; stick.held = false; stick.source = null;
    stats.gamepad.armed = false;
    $('joystick').classList.remove('held');
    placeKnob();
    if (was) { sendStick(); }
  }
  function placeKnob() {
    const pad = $('joystick');
    const r = pad.clientWidth / 2;
    const knob = $('knob');
    knob.style.left = (r + stick.x * r - knob.clientWidth / 2) + 'px';
    knob.style.top = (r - stick.y * r - knob.clientHeight / 2) + 'px';
  }
  function fromPointer(event) {
    const box = $('joystick').getBoundingClientRect();
    const r = box.width / 2;
    let x = (event.clientX - box.left - r) / r;
    let y = -(event.clientY - box.top - r) / r;
    const n = Math.hypot(x, y);
    if (n > 1) { x /= n; y /= n; }
    stick.x = x; stick.y = y;
    placeKnob();
  }
  let lastSent = 0;
  function setupJoystick() {
    const pad = $('joystick');
    pad.addEventListener('pointerdown', (event) => {
      pad.setPointerCapture(event.pointerId);
      stick.held = true; stick.source = 'pointer';
      pad.classList.add('held');
      fromPointer(event);
      sendStick(); lastSent = performance.now();
    });
    // a move is sent at once, or as soon as 1/(2 SEND_HZ) has passed since the last send
    // (the trailing edge), not at the next 20 Hz tick: at most 40 moves/s, low latency
    let trailing = null;
    const gap = 1000 / (2 * SEND_HZ);
    pad.addEventListener('pointermove', (event) => {
      if (stick.source !== 'pointer') { return; }
      fromPointer(event);
      const wait = lastSent + gap - performance.now();
      if (wait <= 0) { sendStick(); lastSent = performance.now(); return; }
      if (trailing === null) {
        trailing = setTimeout(() => {
          trailing = null;
          if (stick.source === 'pointer') { sendStick(); lastSent = performance.now(); }
        }, wait);
      }
    });
    for (const name of ['pointerup', 'pointercancel', 'lostpointercapture']) {
      pad.addEventListener(name, () => { if (stick.source === 'pointer') { release(); } });
    }
    window.addEventListener('focus', () => { focused = true; });
    window.addEventListener('blur', () => { focused = false; release(); });
    document.addEventListener('visibilitychange', () => { if (document.hidden) { release(); } });
    window.addEventListener('pagehide', release);
    setInterval(() => {                          // the 20 Hz stream while the deadman is held
      pollGamepad();
      if (stick.held) { sendStick(); lastSent = performance.now(); }
    }, 1000 / SEND_HZ);
  }
  // Standard gamepad mapping: left stick axes 0/1 (up is -1), LB (4) held to drive, RB (5) e-stop.
  // The pad drives only while the page is connected, focused and visible, and after any
  // stop (release, blur, hiding, disconnection) only once LB has been let go and pressed anew.
  let padEstop = false;
  let focused = document.hasFocus();
  function pollGamepad() {
    const pads = navigator.getGamepads ? Array.from(navigator.getGamepads()).filter((p) => p) : [];
    const pad = pads[0];
    $('gamepad').textContent = 'gamepad: ' + (pad ? pad.id : 'none');
    stats.gamepad.id = pad ? pad.id : null;
    if (!pad) { if (stick.source === 'gamepad') { release(); } return; }
    const pressed = (i) => pad.buttons[i] && pad.buttons[i].pressed;
    if (pressed(5) && !padEstop) { estop(); }
    padEstop = pressed(5);
    const may = stats.gamepad.armed && focused && !document.hidden && stats.connected;
    if (pressed(4) && may && stick.source !== 'pointer') {
      const clamp = (v) => Math.max(-1, Math.min(1, v || 0));
      stick.x = clamp(pad.axes[0]); stick.y = clamp(-pad.axes[1]);
      stick.held = true; stick.source = 'gamepad';
      placeKnob();
    } else if (stick.source === 'gamepad') {
      release();
    }
    if (!pressed(4)) { stats.gamepad.armed = true; }      // let go: the next press drives
  }

  // --- buttons -------------------------------------------------------------------
  function estop() { release(); send({type: 'button', name: 'estop'}); }
  function setupButtons() {
    $('estop').addEventListener('click', estop);
    document.addEventListener('keydown', (event) => {
      if (event.code === 'Space') { event.preventDefault(); estop(); }
    });
    $('take-control').addEventListener('click', () => send({type: 'button', name: 'take_control'}));
    $('remap-next').addEventListener('click', () => send({type: 'button', name: 'remap_next'}));
    $('self-correct').addEventListener('click', () => send({type: 'button', name: 'self_correct'}));
    for (let k = 1; k <= 4; k++) {
      $('top-limb-' + k).addEventListener('click', () => send({type: 'button', name: 'top_limb_' + k}));
    }
    const reset = $('reset');
    let armed = null;
    reset.addEventListener('click', () => {   // two clicks: reset needs confirmation
      if (armed) {
        clearTimeout(armed); armed = null;
        reset.classList.remove('confirm'); reset.textContent = 'Reset';
        send({type: 'button', name: 'reset'});
        return;
      }
      reset.classList.add('confirm'); reset.textContent = 'Confirm reset';
      armed = setTimeout(() => {
        armed = null; reset.classList.remove('confirm'); reset.textContent = 'Reset';
      }, 3000);
    });
  }

  buildBars();
  setupJoystick();
  setupButtons();
  placeKnob();
  connect();
})();
