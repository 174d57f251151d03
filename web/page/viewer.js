// amrvr's browser thin client (issue 19). The server owns the view: this page sends what the user
// does (drags, wheel, keys, controls) as JSON events and draws the frames that come back. The
// camera mathematics is the native viewer's, on the server (web/client_view.hpp), so the page
// orbits exactly as `amrvr view` does. window.amrvr exposes the page's state for tests.
'use strict';

(() => {
  const canvas = document.getElementById('view');
  const ctx = canvas.getContext('2d', { alpha: false });
  const $ = (id) => document.getElementById(id);
  const params = new URLSearchParams(location.search);
  const size = (params.get('size') || '').match(/^(\d+)x(\d+)$/);
  if (size) {
    canvas.width = Number(size[1]);
    canvas.height = Number(size[2]);
  }
  // The token travels in the URL's fragment, which browsers never send to a server.
  const token = new URLSearchParams(location.hash.slice(1)).get('token') || '';

  const state = {
    connected: false,
    connects: 0,
    hello: null,
    view: null,       // the view of the last frame drawn (camera, tf, mode, level)
    frames: [],       // the last 200 frame headers, with the page's own timings
    errors: [],       // error messages from the server
    drawn: 0,
    lastDrawnId: -1,
  };
  window.amrvr = state;

  let socket = null;
  let nextId = 1;
  const sentAt = new Map();   // event id → performance.now() when sent
  const inputAt = new Map();  // event id → time of the oldest input folded into it
  let pending = null;         // an event being gathered for the next animation frame
  let pendingInput = 0;
  let restTimer = 0;
  let retry = 0;

  function send(event) {
    if (!socket || socket.readyState !== WebSocket.OPEN) return 0;
    const id = nextId++;
    event.id = id;
    sentAt.set(id, performance.now());
    if (pendingInput) inputAt.set(id, pendingInput);
    pendingInput = 0;
    socket.send(JSON.stringify(event));
    if (sentAt.size > 1000) {
      const old = id - 1000;
      for (const k of sentAt.keys()) if (k < old) { sentAt.delete(k); inputAt.delete(k); }
    }
    return id;
  }
  state.send = send;
  state.sendRaw = (text) => socket && socket.readyState === WebSocket.OPEN && socket.send(text);

  // Motion is gathered per animation frame: the server applies every event, renders the newest.
  function motion(update) {
    if (!pending) {
      pending = {};
      requestAnimationFrame(flush);
    }
    if (!pendingInput) pendingInput = performance.now();
    for (const [k, v] of Object.entries(update)) {
      if ((k === 'orbit' || k === 'pan') && pending[k]) {
        pending[k] = [pending[k][0] + v[0], pending[k][1] + v[1]];
      } else if (k === 'zoom' && pending.zoom) {
        pending.zoom += v;
      } else {
        pending[k] = v;
      }
    }
    clearTimeout(restTimer);
    restTimer = setTimeout(rest, 200);
  }
  function flush() {
    const e = pending;
    pending = null;
    if (!e) return;
    e.moving = true;
    send(e);
  }
  // At rest the server draws the full-resolution lossless frame.
  function rest() {
    if (drag) { restTimer = setTimeout(rest, 200); return; }
    flush();
    send({ moving: false });
  }
  state.rest = rest;
  state.motion = motion;

  // Mouse and touch through pointer events: one pointer orbits (right button or shift: pans,
  // middle: zooms), two pointers pinch to zoom and drag to pan.
  const pointers = new Map();
  let drag = null;
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    canvas.focus();
    canvas.setPointerCapture(e.pointerId);
    pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
    if (pointers.size === 1) {
      drag = e.button === 2 || (e.button === 0 && e.shiftKey) ? 'pan' : e.button === 1 ? 'zoom' : 'orbit';
    } else {
      drag = 'pinch';
    }
    e.preventDefault();
  });
  canvas.addEventListener('pointermove', (e) => {
    const p = pointers.get(e.pointerId);
    if (!p || !drag) return;
    // Canvas pixels, not CSS pixels: the server's viewport is the canvas.
    const r = canvas.getBoundingClientRect();
    const sx = canvas.width / r.width, sy = canvas.height / r.height;
    const dx = (e.clientX - p.x) * sx, dy = (e.clientY - p.y) * sy;
    if (drag === 'pinch' && pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      const before = Math.hypot(a.x - b.x, a.y - b.y);
      p.x = e.clientX; p.y = e.clientY;
      const after = Math.hypot(a.x - b.x, a.y - b.y);
      if (before > 0 && after > 0) motion({ zoom: Math.log(after / before) / -Math.log(0.9) });
      motion({ pan: [dx / 2, dy / 2] });
      return;
    }
    p.x = e.clientX; p.y = e.clientY;
    if (drag === 'orbit') motion({ orbit: [dx, dy] });
    else if (drag === 'pan') motion({ pan: [dx, dy] });
    else if (drag === 'zoom') motion({ zoom: -dy / 20 });
  });
  const release = (e) => {
    pointers.delete(e.pointerId);
    if (pointers.size === 0) drag = null;
    else if (pointers.size === 1) drag = 'orbit';
  };
  canvas.addEventListener('pointerup', release);
  canvas.addEventListener('pointercancel', release);
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    const steps = e.deltaMode === 0 ? -e.deltaY / 100 : -e.deltaY / 3;
    motion({ zoom: steps });
  }, { passive: false });

  // The native viewer's keys, by their input-script names (view/key_map.hpp).
  const keyNames = {
    ArrowUp: 'up', ArrowDown: 'down', ArrowLeft: 'left', ArrowRight: 'right', PageUp: 'pageup',
    PageDown: 'pagedown', '+': 'plus', '-': 'minus', '[': 'leftbracket', ']': 'rightbracket',
  };
  canvas.addEventListener('keydown', (e) => {
    let name = keyNames[e.key];
    if (!name && /^[a-zA-Z0-9]$/.test(e.key)) name = e.key.toLowerCase();
    if (!name || e.ctrlKey || e.metaKey || e.altKey) return;
    e.preventDefault();
    motion({ key: name, shift: e.shiftKey });
  });

  // Controls.
  const tfPreset = $('tf-preset'), tfAuto = $('tf-auto'), tfLo = $('tf-lo'), tfHi = $('tf-hi');
  const tfOpacity = $('tf-opacity'), mode = $('mode'), level = $('level');
  function sendTf() {
    const tf = { preset: tfPreset.value, opacity: Number(tfOpacity.value) };
    if (tfAuto.checked) tf.range = null;
    else if (tfLo.value !== '' && tfHi.value !== '') tf.range = [Number(tfLo.value), Number(tfHi.value)];
    $('tf-opacity-value').textContent = Number(tfOpacity.value).toFixed(2);
    send({ tf, moving: false });
  }
  tfPreset.addEventListener('change', sendTf);
  tfOpacity.addEventListener('input', sendTf);
  tfAuto.addEventListener('change', () => { tfLo.disabled = tfHi.disabled = tfAuto.checked; sendTf(); });
  tfLo.addEventListener('change', sendTf);
  tfHi.addEventListener('change', sendTf);
  mode.addEventListener('change', () => send({ mode: mode.value, moving: false }));
  level.addEventListener('change', () => send({ max_level: Number(level.value), moving: false }));

  function fillSelect(select, items) {
    select.replaceChildren(...items.map(([value, text]) => {
      const o = document.createElement('option');
      o.value = value; o.textContent = text;
      return o;
    }));
  }
  function showView(v) {
    if (document.activeElement !== tfPreset) tfPreset.value = v.tf.preset;
    if (document.activeElement !== tfOpacity) {
      tfOpacity.value = v.tf.opacity;
      $('tf-opacity-value').textContent = Number(v.tf.opacity).toFixed(2);
    }
    mode.value = v.mode;
    level.value = String(v.max_level);
    const cb = v.colour_bar;
    $('cb-field').textContent = cb.field;
    $('cb-lo').textContent = Number(cb.range[0]).toPrecision(4);
    $('cb-hi').textContent = Number(cb.range[1]).toPrecision(4);
    const c = $('cb').getContext('2d');
    const n = cb.colours.length / 6;
    for (let i = 0; i < n; i++) {
      c.fillStyle = '#' + cb.colours.substr(6 * i, 6);
      c.fillRect(Math.floor((i * 256) / n), 0, Math.ceil(256 / n), 16);
    }
  }
  function onHello(h) {
    state.hello = h;
    $('title').textContent = h.dataset;
    document.title = 'amrvr: ' + h.dataset;
    const presets = h.presets.map((p) => [p, p]);
    if (h.scene_tf) presets.unshift(['scene', "the scene's own"]);
    if (h.view.tf.preset === '') presets.unshift(['', 'none (raw field)']);
    fillSelect(tfPreset, presets);
    fillSelect(mode, h.modes.map((m) => [m, m]));
    const levels = [['-1', 'all']];
    for (let l = 0; l <= h.finest_level; l++) levels.push([String(l), String(l)]);
    fillSelect(level, levels);
    $('step').max = String(h.time_steps - 1);
    $('step').disabled = h.time_steps <= 1;
    showView(h.view);
    // A new connection (first or after a restart) gets this page's size and, after a restart,
    // the view it had, so a reconnect looks like nothing happened.
    const e = { size: [canvas.width, canvas.height], moving: false };
    if (state.view) {
      e.camera = state.view.camera;
      e.tf = state.view.tf;
      e.mode = state.view.mode;
      e.max_level = state.view.max_level;
    }
    send(e);
  }

  // HUD.
  const fpsWindow = [];
  function hud(h, rtt, latency) {
    const now = performance.now();
    fpsWindow.push(now);
    while (fpsWindow.length && now - fpsWindow[0] > 1000) fpsWindow.shift();
    $('hud-render').textContent = h.render_ms.toFixed(1) + ' ms';
    $('hud-rtt').textContent = rtt === null ? '–' : rtt.toFixed(1) + ' ms';
    $('hud-bytes').textContent = h.bytes.toLocaleString('en');
    $('hud-fps').textContent = String(fpsWindow.length);
    $('hud-frame').textContent = `${h.encoding} ${h.width}×${h.height}` +
      (latency === null ? '' : `, input→frame ${latency.toFixed(1)} ms`);
  }

  let drawing = Promise.resolve();
  function onFrame(buffer) {
    const received = performance.now();
    const n = new DataView(buffer).getUint32(0, true);
    const h = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 4, n)));
    const image = new Blob([new Uint8Array(buffer, 4 + n)], { type: h.encoding === 'png' ? 'image/png' : 'image/jpeg' });
    // Frames are drawn in order; one older than the one drawn is dropped.
    drawing = drawing.then(async () => {
      if (h.id < state.lastDrawnId) return;
      const bitmap = await createImageBitmap(image, { colorSpaceConversion: 'none', premultiplyAlpha: 'none' });
      ctx.imageSmoothingEnabled = h.width !== canvas.width;
      ctx.drawImage(bitmap, 0, 0, canvas.width, canvas.height);
      bitmap.close();
      const shown = performance.now();
      const sent = sentAt.get(h.id), input = inputAt.get(h.id);
      h.round_trip_ms = sent === undefined ? null : received - sent;
      h.input_to_frame_ms = input === undefined ? null : shown - input;
      h.shown_at = shown;
      state.lastDrawnId = h.id;
      state.view = h.view;
      state.drawn += 1;
      state.frames.push(h);
      if (state.frames.length > 200) state.frames.shift();
      showView(h.view);
      hud(h, h.round_trip_ms, h.input_to_frame_ms);
    }).catch((err) => { state.errors.push('page: ' + err); });
  }

  function connect() {
    const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
    const url = `${scheme}//${location.host}/ws` + (token ? '?token=' + encodeURIComponent(token) : '');
    socket = new WebSocket(url);
    socket.binaryType = 'arraybuffer';
    socket.onopen = () => {
      retry = 0;
      state.connected = true;
      state.connects += 1;
      $('status').textContent = 'connected';
    };
    socket.onmessage = (m) => {
      if (typeof m.data !== 'string') { onFrame(m.data); return; }
      const msg = JSON.parse(m.data);
      if (msg.type === 'hello') onHello(msg);
      else if (msg.type === 'error') {
        state.errors.push(msg.message);
        $('error').textContent = msg.message;
      }
    };
    socket.onclose = () => {
      state.connected = false;
      // Back off: 0.25 s, 0.5 s, 1 s … up to 5 s between tries.
      const delay = Math.min(5000, 250 * 2 ** retry);
      retry += 1;
      $('status').textContent = `disconnected; reconnecting in ${(delay / 1000).toFixed(2)} s`;
      setTimeout(connect, delay);
    };
  }
  connect();
})();
