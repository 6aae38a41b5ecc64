// The palpate operator console: talks to the API of `palpate serve` (same origin) and listens
// to its WebSocket /api/live. No library, no network beyond this server.
'use strict';

const $ = (id) => document.getElementById(id);
const clientId = sessionStorage.getItem('palpateClient') ||
  (crypto.randomUUID ? crypto.randomUUID() : String(Math.random()).slice(2));
sessionStorage.setItem('palpateClient', clientId);

const state = { scanId: null, runState: null, region: null, samples: [], forces: [], rig: {},
  selected: null, ended: {}, compare: [] };

async function api(method, path, body, contentType) {
  const headers = { 'X-Palpate-Client': clientId };
  if (body !== undefined) headers['Content-Type'] = contentType || 'application/json';
  const r = await fetch(path, { method, headers, body, credentials: 'same-origin' });
  const text = await r.text();
  let data = null;
  try { data = text ? JSON.parse(text) : null; } catch (e) { data = { error: text }; }
  if (!r.ok) {
    const err = new Error((data && data.error) || r.statusText);
    err.status = r.status; err.key = data && data.key; err.data = data;
    throw err;
  }
  return data;
}

function fmtTime(s) {
  if (s === null || s === undefined || !isFinite(s)) return '--:--';
  s = Math.round(s);
  const h = Math.floor(s / 3600), m = Math.floor(s / 60) % 60, sec = s % 60;
  return (h ? h + ':' + String(m).padStart(2, '0') : m) + ':' + String(sec).padStart(2, '0');
}

function message(text) { $('run-message').textContent = text || ''; }

function showAlarm(text) {
  $('alarm-text').textContent = text;
  $('alarm').hidden = false;
}
$('btn-ack').onclick = () => { $('alarm').hidden = true; };

// ---- rig panel
function renderRig(rig) {
  state.rig = rig;
  $('rig-state').textContent = rig.state || '-';
  const p = rig.position_mm;
  $('rig-position').textContent = p ? p.map((v) => v === null ? '?' : v.toFixed(2)).join(', ') + ' mm' : '-';
  const c = rig.configuration_deg;
  $('rig-configuration').textContent = c ? `theta_L ${c.theta_L.toFixed(1)}°, delta ${c.delta.toFixed(1)}°` : '-';
  const d = rig.devices;
  $('rig-devices').textContent = d ? `stage ${d.stage}, actuators ${d.actuators}, load cells ${d.loadcells}` +
    (rig.error ? ' — ' + rig.error : '') : (rig.error || 'none open');
  const idle = !rig.scan_id && rig.devices && ['idle', 'alarm', 'position lost'].includes(rig.state);
  document.querySelectorAll('[data-jog]').forEach((b) => { b.disabled = !idle || rig.state !== 'idle'; });
  $('btn-home').disabled = !idle;
  $('btn-unlock').disabled = !idle;
  if (rig.scan_id && state.scanId !== rig.scan_id) { state.scanId = rig.scan_id; }
  if (rig.jog) {  // a jog's answer: the force sensed where it ended
    state.forces.push({ t: performance.now() / 1000, f: rig.jog.tip_force_n });
    state.forceSource = 'jog';
    drawForces();
  }
  // The live socket has the last word on a scan's state: a poll answered just before it
  // ended must not bring it back.
  if (rig.scan_id && !state.ended[rig.scan_id]) setRunState(rig.state);
}

// The sensed normal force of each probe, as a strip chart of the last minute.
const kForceWindowS = 60;
function drawForces() {
  const cv = $('force-chart'), g = cv.getContext('2d');
  g.clearRect(0, 0, cv.width, cv.height);
  const now = performance.now() / 1000;
  state.forces = state.forces.filter((p) => p.t >= now - kForceWindowS);
  const f = state.forces;
  cv.dataset.points = String(f.length);
  g.strokeStyle = '#e5e7eb'; g.beginPath(); g.moveTo(2, cv.height - 4); g.lineTo(cv.width - 2, cv.height - 4); g.stroke();
  g.fillStyle = '#6b7280'; g.fillText(`last ${kForceWindowS} s`, cv.width - 60, cv.height - 6);
  if (!f.length) return;
  const max = Math.max(0.01, ...f.map((p) => Math.abs(p.f)));
  const X = (t) => 2 + (1 - (now - t) / kForceWindowS) * (cv.width - 4);
  const Y = (v) => cv.height - 4 - (Math.abs(v) / max) * (cv.height - 16);
  g.strokeStyle = '#2563eb'; g.fillStyle = '#2563eb'; g.beginPath();
  f.forEach((p, i) => { i ? g.lineTo(X(p.t), Y(p.f)) : g.moveTo(X(p.t), Y(p.f)); });
  g.stroke();
  f.forEach((p) => g.fillRect(X(p.t) - 1.5, Y(p.f) - 1.5, 3, 3));
  g.fillStyle = '#111'; g.fillText(max.toFixed(2) + ' N', 4, 10);
  $('rig-force').textContent = Math.abs(f[f.length - 1].f).toFixed(3) + ` N (${state.forceSource || 'last probe'})`;
}

async function pollRig() {
  try { renderRig(await api('GET', '/api/rig')); } catch (e) { /* the socket status shows it */ }
}

document.querySelectorAll('[data-jog]').forEach((b) => {
  b.onclick = async () => {
    const [axis, sign] = b.dataset.jog.split(',');
    const step = Number($('jog-step').value) * Number(sign);
    const body = { x_mm: 0, y_mm: 0, z_mm: 0, feed_mm_per_min: 600 };
    body[axis + '_mm'] = step;
    try { renderRig(await api('POST', '/api/rig/jog', JSON.stringify(body))); markControl(true); }
    catch (e) {
      // Stopped by the force limit: the answer still tells where the stage stands.
      if (e.data && e.data.jog) renderRig(e.data);
      controlError(e);
    }
  };
});
$('btn-home').onclick = async () => { try { renderRig(await api('POST', '/api/rig/home', '')); } catch (e) { controlError(e); } };
$('btn-unlock').onclick = async () => { try { renderRig(await api('POST', '/api/rig/unlock', '')); } catch (e) { controlError(e); } };
$('btn-estop').onclick = async () => {
  try { await api('POST', '/api/rig/estop', ''); showAlarm('Emergency stop: the stage lost its position; home it before the next scan.'); }
  catch (e) { showAlarm('Emergency stop failed: ' + e.message); }
};

function markControl(on) {
  $('control').textContent = on ? 'in control' : 'watching';
  $('control').className = 'badge ' + (on ? 'on' : '');
}
function controlError(e) {
  if (e.status === 409 && /another client/.test(e.message)) markControl(false);
  message(e.message + (e.key ? ` (${e.key})` : ''));
}

// ---- run panel
async function loadConfigFolder() {
  try {
    const d = await api('GET', '/api/configs');
    const pick = $('config-pick');
    for (const name of d.configs) {
      const o = document.createElement('option');
      o.value = name; o.textContent = name;
      pick.appendChild(o);
    }
    $('config-pick-row').hidden = !d.folder;
    if (d.folder) pick.title = d.folder;
  } catch (e) { message(e.message); }
}

$('config-pick').onchange = async (ev) => {
  const name = ev.target.value;
  if (!name) return;
  try {
    const d = await api('GET', '/api/configs/' + encodeURIComponent(name));
    $('config-text').value = d.text;
    message('');
  } catch (e) { message(e.message); }
};

$('config-file').onchange = async (ev) => {
  const f = ev.target.files[0];
  if (f) $('config-text').value = await f.text();
};

$('btn-plan').onclick = async () => {
  message('');
  try {
    const p = await api('POST', '/api/plan', $('config-text').value, 'application/toml');
    const b = p.bounding_box;
    $('plan').innerHTML = `<b>${p.points}</b> points (${p.nx} × ${p.ny} at ${p.step_mm} mm, ${p.strategy}),
      region x ${b.x_min_mm}..${b.x_max_mm} mm, y ${b.y_min_mm}..${b.y_max_mm} mm,
      estimated <b>${fmtTime(p.estimated_seconds)}</b> (${p.per_point_seconds.toFixed(2)} s per point)`;
    drawPlan(p);
  } catch (e) { $('plan').textContent = ''; message(e.message); }
};

function drawPlan(p) {
  const cv = $('plan-canvas'), g = cv.getContext('2d');
  cv.hidden = false;
  g.clearRect(0, 0, cv.width, cv.height);
  const t = p.stage_travel_mm, w = (t.max[0] - t.min[0]) || 1, h = (t.max[1] - t.min[1]) || 1;
  const s = Math.min((cv.width - 10) / w, (cv.height - 10) / h);
  const X = (x) => 5 + (x - t.min[0]) * s, Y = (y) => cv.height - 5 - (y - t.min[1]) * s;
  g.strokeStyle = '#9ca3af'; g.strokeRect(X(t.min[0]), Y(t.max[1]), w * s, h * s);
  const b = p.bounding_box;
  g.fillStyle = '#2563eb55'; g.strokeStyle = '#2563eb';
  g.fillRect(X(b.x_min_mm), Y(b.y_max_mm), Math.max(2, (b.x_max_mm - b.x_min_mm) * s), Math.max(2, (b.y_max_mm - b.y_min_mm) * s));
  g.fillStyle = '#111'; g.fillText('stage travel ' + w + ' × ' + h + ' mm', 8, 14);
}

$('btn-start').onclick = async () => {
  message('');
  try {
    const r = await api('POST', '/api/scans', $('config-text').value, 'application/toml');
    markControl(true);
    startLive(r.id);
  } catch (e) { controlError(e); }
};
$('btn-pause').onclick = () => control('pause');
$('btn-resume').onclick = () => control('resume');
$('btn-stop').onclick = () => control('stop');

async function control(action, id) {
  id = id || state.scanId;
  if (!id) return;
  message('');
  try {
    const r = await api('POST', `/api/scans/${id}/${action}`, '');
    markControl(true);
    if (action === 'resume' && r.id !== state.liveId) startLive(r.id);
  } catch (e) { controlError(e); }
}

// ---- live view
async function startLive(id) {
  state.scanId = id; state.liveId = id; state.samples = []; state.adaptive = false;
  $('live-std-figure').hidden = true;
  $('live-scan').textContent = 'scan ' + id;
  $('events').innerHTML = '';
  try {
    const d = await api('GET', `/api/scans/${id}`);
    const cfg = d.config_text;
    state.region = parseRegion(cfg);
    state.adaptive = d.scan.strategy === 'adaptive';
    if (state.adaptive && d.samples > 0) showStd(id, d.samples);
    $('events').innerHTML = '';  // the stored events, then the live ones
    (d.events || []).forEach((e) => addEvent(e));
  } catch (e) { state.region = null; }
  setRunState('running');
  drawLive();
  refreshHistory();
}

// origin_mm, size_mm and step_mm of [region], enough to draw the grid.
function parseRegion(text) {
  const sec = /\[region\]([\s\S]*?)(\n\[|$)/.exec(text || '');
  if (!sec) return null;
  const num = (k) => { const m = new RegExp(k + '\\s*=\\s*([-0-9.eE+]+)').exec(sec[1]); return m ? Number(m[1]) : null; };
  const arr = (k) => { const m = new RegExp(k + '\\s*=\\s*\\[([^\\]]*)\\]').exec(sec[1]); return m ? m[1].split(',').map(Number) : null; };
  const origin = arr('origin_mm'), size = arr('size_mm'), step = num('step_mm');
  return origin && size && step ? { origin, size, step } : null;
}

function colour(t) {  // viridis-like ramp
  const stops = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  t = Math.max(0, Math.min(1, t)) * (stops.length - 1);
  const i = Math.min(stops.length - 2, Math.floor(t)), f = t - i;
  const c = stops[i].map((v, k) => Math.round(v + (stops[i + 1][k] - v) * f));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}

function drawLive() {
  const cv = $('live-canvas'), g = cv.getContext('2d');
  g.clearRect(0, 0, cv.width, cv.height);
  const r = state.region;
  if (!r) return;
  const s = Math.min((cv.width - 40) / (r.size[0] || 1), (cv.height - 40) / (r.size[1] || 1));
  const X = (x) => 20 + (x - r.origin[0]) * s, Y = (y) => cv.height - 20 - (y - r.origin[1]) * s;
  g.strokeStyle = '#d1d5db';
  g.strokeRect(X(r.origin[0]), Y(r.origin[1] + r.size[1]), r.size[0] * s, r.size[1] * s);
  const ks = state.samples.filter((p) => p.flags === 0 && p.stiffness_n_per_mm !== null).map((p) => p.stiffness_n_per_mm);
  const lo = Math.min(...ks), hi = Math.max(...ks);
  const cell = Math.max(4, r.step * s * 0.9);
  for (const p of state.samples) {
    const x = X(p.x_mm), y = Y(p.y_mm);
    if (p.flags !== 0 || p.stiffness_n_per_mm === null) {
      g.strokeStyle = '#dc2626'; g.beginPath();
      g.moveTo(x - 4, y - 4); g.lineTo(x + 4, y + 4); g.moveTo(x + 4, y - 4); g.lineTo(x - 4, y + 4); g.stroke();
    } else {
      g.fillStyle = colour(hi > lo ? (p.stiffness_n_per_mm - lo) / (hi - lo) : 0.5);
      g.fillRect(x - cell / 2, y - cell / 2, cell, cell);
    }
  }
  if (ks.length) { g.fillStyle = '#111'; g.fillText(`k ${lo.toFixed(3)} .. ${hi.toFixed(3)} N/mm`, 4, 12); }
  cv.dataset.probes = String(state.samples.length);
  if (!state.adaptive || !state.samples.length) return;
  // The adaptive strategy's choices: the path through the probed points, each numbered.
  g.strokeStyle = '#11182780'; g.beginPath();
  state.samples.forEach((p, i) => { i ? g.lineTo(X(p.x_mm), Y(p.y_mm)) : g.moveTo(X(p.x_mm), Y(p.y_mm)); });
  g.stroke();
  g.font = '8px sans-serif'; g.fillStyle = '#111';
  state.samples.forEach((p, i) => g.fillText(String(i + 1), X(p.x_mm) + 2, Y(p.y_mm) - 2));
  g.font = '10px sans-serif';
}

// The posterior std of the adaptive scan's samples so far.
function showStd(id, samples) {
  $('live-std-figure').hidden = false;
  $('live-std').src = `/api/scans/${id}/std.png?n=${samples}`;
}

function setRunState(s) {
  state.runState = s;
  const b = $('run-state');
  b.textContent = s || '';
  b.className = 'badge ' + ({ running: 'on', paused: 'warn', complete: 'on', interrupted: 'warn', failed: 'bad' }[s] || '');
  const active = s === 'running' || s === 'paused';
  $('btn-pause').disabled = s !== 'running';
  $('btn-resume').disabled = s !== 'paused';
  $('btn-stop').disabled = !active;
  $('btn-start').disabled = active;
}

function addEvent(e, list) {
  const li = document.createElement('li');
  li.className = e.level;
  li.textContent = `${e.at ? e.at.slice(11, 19) + ' ' : ''}${e.level} ${e.kind}: ${e.message}`;
  const ol = list || $('events');
  ol.appendChild(li);
  ol.scrollTop = ol.scrollHeight;
}

function onLive(m) {
  if (m.scan_id && m.scan_id !== state.liveId && (m.type === 'sample' || m.type === 'progress')) {
    startLive(m.scan_id);  // a scan started by another client of this console
  }
  switch (m.type) {
    case 'sample':
      state.forceSource = 'last probe';
      for (const p of m.samples) {
        state.samples.push(p);
        if (p.normal_force_n !== null) state.forces.push({ t: performance.now() / 1000, f: p.normal_force_n });
      }
      if (m.samples.length) {
        const last = m.samples[m.samples.length - 1];
        $('rig-position').textContent = `${last.x_mm.toFixed(2)}, ${last.y_mm.toFixed(2)} mm (last probe)`;
      }
      drawLive(); drawForces();
      break;
    case 'progress': {
      const pct = m.planned ? (100 * m.done / m.planned) : 0;
      $('progress-bar').style.width = pct.toFixed(1) + '%';
      const unit = m.unit || 'points';  // a continuous scan counts lines
      $('progress-text').textContent = `${m.done} / ${m.planned} ${unit}, ${m.points_per_s.toFixed(2)} ${unit}/s, ` +
        `ETA ${fmtTime(m.eta_s)}, physical time ${fmtTime(m.physical_elapsed_s)}` +
        (typeof m.readings === 'number' ? `, ${m.readings} readings` : '');
      break;
    }
    case 'state':
      if (['complete', 'interrupted', 'failed'].includes(m.state)) state.ended[m.scan_id] = true;
      else delete state.ended[m.scan_id];
      if (m.scan_id === state.liveId) setRunState(m.state);
      if (['complete', 'interrupted', 'failed'].includes(m.state)) { refreshHistory(); pollRig(); }
      if (m.state === 'interrupted') message(`scan ${m.scan_id} interrupted: resume it from the history`);
      break;
    case 'rig': {
      // The forces a jog senses as it goes: the panel's force is live while the stage moves.
      const now = performance.now() / 1000;
      for (const r of m.readings) state.forces.push({ t: now, f: r.tip_force_n });
      const last = m.readings[m.readings.length - 1];
      if (last) {
        state.forceSource = last.moving ? 'jogging' : 'jog';
        $('rig-position').textContent = last.position_mm.map((v) => v.toFixed(2)).join(', ') + ' mm';
      }
      drawForces();
      break;
    }
    case 'alarm': showAlarm(`scan ${m.scan_id}: ${m.kind}: ${m.message}`); break;
    case 'event': m.events.forEach((e) => addEvent(e)); break;
    case 'map':
      if (m.samples > 0) $('live-map').src = `/api/scans/${m.scan_id}/map.png?n=${m.samples}`;
      if (m.samples > 0 && state.adaptive && m.scan_id === state.liveId) showStd(m.scan_id, m.samples);
      break;
  }
}

let socket = null;
function connect() {
  const url = (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + '/api/live';
  socket = new WebSocket(url);
  socket.onopen = () => { $('connection').textContent = 'connected'; $('connection').className = 'badge on'; };
  socket.onmessage = (ev) => { try { onLive(JSON.parse(ev.data)); } catch (e) { /* not ours */ } };
  socket.onclose = () => {
    $('connection').textContent = 'disconnected'; $('connection').className = 'badge bad';
    setTimeout(connect, 2000);
  };
}

// ---- history
// The stored count that a scan's map is drawn from: its samples, or a continuous scan's readings.
const storedOf = (s) => (s.strategy === 'continuous' ? s.readings : s.samples);

// A scan that another process runs (another rig, or a `palpate scan` beside the console): the
// console hears of it only through what it stores, so its progress is the rows counted.
function elsewhereCell(s) {
  const p = s.progress, div = document.createElement('div');
  div.className = 'elsewhere';
  div.dataset.done = String(p.done);
  const bar = document.createElement('div'), fill = document.createElement('div');
  bar.className = 'progress';
  fill.style.width = (p.planned ? (100 * p.done / p.planned) : 0).toFixed(1) + '%';
  bar.appendChild(fill);
  const text = document.createElement('span');
  text.className = 'elsewhere-text';
  text.textContent = `${p.done} / ${p.planned === null ? '?' : p.planned} ${p.unit}` +
    (p.unit === 'lines' ? `, ${p.readings} readings` : '') + ', running elsewhere';
  div.append(bar, text);
  return div;
}

function fillRigFilter(rigs) {
  const pick = $('history-rig'), chosen = pick.value;
  const shown = Array.from(pick.options).slice(1).map((o) => o.value);
  if (shown.join('\n') === rigs.join('\n')) return;
  pick.length = 1;
  for (const rig of rigs) {
    const o = document.createElement('option');
    o.value = rig; o.textContent = rig;
    pick.appendChild(o);
  }
  pick.value = rigs.includes(chosen) ? chosen : '';
}

// Every 5 s, and every second while a listed scan runs elsewhere (nothing else tells of it).
let historyTimer = null;
async function refreshHistory() {
  clearTimeout(historyTimer);
  historyTimer = setTimeout(refreshHistory, 5000);
  const rig = $('history-rig').value;
  let d;
  try { d = await api('GET', '/api/scans' + (rig ? '?rig=' + encodeURIComponent(rig) : '')); } catch (e) { return; }
  if (rig !== $('history-rig').value) return;  // the filter changed meanwhile: its own answer follows
  fillRigFilter(d.rigs || []);
  const tb = $('history-table').querySelector('tbody');
  tb.innerHTML = '';
  let elsewhere = false;
  for (const s of d.scans) {
    const tr = document.createElement('tr');
    tr.dataset.id = s.id;
    tr.dataset.rig = s.rig || '';
    if (state.selected === s.id) tr.className = 'selected';
    [s.id, s.status, s.rig || '-', s.sample, s.operator, s.started_at.replace('T', ' ').slice(0, 19),
      s.strategy === 'continuous' ? `${s.readings} readings` : `${s.samples}/${s.planned_points}`, s.strategy].forEach((v) => {
      const td = document.createElement('td'); td.textContent = v; tr.appendChild(td);
    });
    if (s.running_elsewhere && s.progress) {
      elsewhere = true;
      const points = tr.children[6];
      points.textContent = '';
      points.appendChild(elsewhereCell(s));
    }
    const pick = document.createElement('input');
    pick.type = 'checkbox'; pick.className = 'compare-pick'; pick.dataset.id = s.id;
    pick.checked = state.compare.includes(s.id);
    pick.onclick = (ev) => { ev.stopPropagation(); toggleCompare(s.id, pick.checked); };
    const td = document.createElement('td'); td.appendChild(pick); tr.insertBefore(td, tr.firstChild);
    tr.onclick = () => showScan(s.id);
    tb.appendChild(tr);
    // The scan in the detail view, grown or ended since it was drawn: drawn again, its map
    // as far as it goes.
    const det = state.detail;
    if (det && det.id === s.id && (det.stored !== storedOf(s) || det.status !== s.status)) showScan(s.id);
  }
  $('btn-compare').disabled = state.compare.length !== 2;
  if (d.running_here && !state.liveId) startLive(d.running_here);
  if (elsewhere) { clearTimeout(historyTimer); historyTimer = setTimeout(refreshHistory, 1000); }
}
$('history-rig').onchange = refreshHistory;
$('btn-refresh').onclick = refreshHistory;

// ---- two scans' maps side by side, at the colour range covering both
function toggleCompare(id, on) {
  state.compare = state.compare.filter((x) => x !== id);
  if (on) state.compare.push(id);
  while (state.compare.length > 2) state.compare.shift();  // the two ticked last
  document.querySelectorAll('.compare-pick').forEach((c) => { c.checked = state.compare.includes(Number(c.dataset.id)); });
  $('btn-compare').disabled = state.compare.length !== 2;
}

$('btn-compare').onclick = async () => {
  const [a, b] = state.compare;
  let d;
  try { d = await api('GET', `/api/compare?a=${a}&b=${b}`); } catch (e) { message(e.message); return; }
  const lo = d.common.value_min_n_per_mm, hi = d.common.value_max_n_per_mm;
  $('compare-view').hidden = false;
  $('compare-title').textContent = `Scans ${a} and ${b} at one colour scale`;
  const range = $('compare-range');
  range.dataset.min = String(lo); range.dataset.max = String(hi);
  range.textContent = `stiffness ${lo.toFixed(3)} .. ${hi.toFixed(3)} N/mm, common to both maps`;
  const cv = $('compare-legend'), g = cv.getContext('2d');
  for (let x = 0; x < cv.width; ++x) { g.fillStyle = colour(x / (cv.width - 1)); g.fillRect(x, 0, 1, cv.height); }
  for (const which of ['a', 'b']) {
    const s = d[which];
    $('compare-' + which).src = s.map;
    $('compare-' + which + '-caption').textContent =
      `scan ${s.id}: ${s.samples} samples, its own range ${s.value_min_n_per_mm.toFixed(3)} .. ${s.value_max_n_per_mm.toFixed(3)} N/mm`;
  }
};

async function showScan(id) {
  state.selected = id;
  document.querySelectorAll('#history-table tbody tr').forEach((tr) => {
    tr.className = Number(tr.dataset.id) === id ? 'selected' : '';
  });
  const d = await api('GET', `/api/scans/${id}`);
  const s = d.scan;
  $('scan-detail').hidden = false;
  const continuous = s.strategy === 'continuous';  // lines of readings, no probed points
  const counts = continuous ? `${d.lines} lines, ${d.readings} readings` : `${d.samples} of ${s.planned_points} points`;
  $('detail-title').textContent = `Scan ${s.id}: ${s.sample || '(no sample name)'}, ${s.status}, ${counts}`;
  $('dl-csv').href = `/api/scans/${id}/samples?format=csv`;
  $('dl-json').href = `/api/scans/${id}/samples?format=json`;
  const stored = continuous ? d.readings : d.samples;
  if (!state.detail || state.detail.id !== id) $('curve-view').hidden = true;
  const kind = d.modulus && state.detail && state.detail.kind === 'modulus' ? 'modulus' : 'stiffness';
  state.detail = { id, stored, kind, area: d.map_area, modulus: d.modulus, status: s.status };
  $('map-kind-modulus').disabled = !d.modulus;
  $('map-kind-modulus').parentElement.title = d.modulus
    ? `Young's modulus ${d.modulus.min_kpa.toFixed(1)} .. ${d.modulus.max_kpa.toFixed(1)} kPa over the measured points`
    : 'no modulus map: no point of this scan has a fitted Young\'s modulus (probe.method = "curve")';
  showDetailMap(kind);
  const pb = $('peaks-table').querySelector('tbody');
  pb.innerHTML = '';
  const stiff = (d.maps || []).filter((m) => m.kind === 'stiffness').pop();
  for (const p of (stiff ? stiff.peaks : [])) {
    const tr = document.createElement('tr');
    [p.rank, p.x_mm.toFixed(2), p.y_mm.toFixed(2), p.stiffness_n_per_mm.toFixed(3), p.prominence_n_per_mm.toFixed(3),
      p.diameter_mm.toFixed(2)].forEach((v) => { const td = document.createElement('td'); td.textContent = v; tr.appendChild(td); });
    pb.appendChild(tr);
  }
  $('detail-config').textContent = d.config_text;
  const ev = $('detail-events'); ev.innerHTML = '';
  (d.events || []).forEach((e) => addEvent(e, ev));
  const resumable = s.status === 'interrupted';
  $('btn-detail-resume').hidden = !resumable;
  $('btn-detail-resume').onclick = () => control('resume', id);
}

// ---- the stiffness or the modulus map of the scan in the detail view, and a point's curve
const kMapKinds = { stiffness: { image: 'map.png', unit: 'N/mm' }, modulus: { image: 'modulus.png', unit: 'kPa' } };
function showDetailMap(kind) {
  const det = state.detail;
  det.kind = kind;
  $('map-kind-' + kind).checked = true;
  const image = `/api/scans/${det.id}/${kMapKinds[kind].image}`;
  $('dl-png').href = image;
  $('detail-map').src = det.stored > 0 ? `${image}?n=${det.stored}` : '';
  $('map-unit').dataset.unit = kMapKinds[kind].unit;
  $('map-unit').textContent = `colour bar in ${kMapKinds[kind].unit}`;
}
for (const kind of Object.keys(kMapKinds)) {
  $('map-kind-' + kind).onchange = () => { if (state.detail) showDetailMap(kind); };
}

// A click on the map, to the point of the scan under it (map_area: where the map lies in the
// image and the coordinates of its edges); clicks on the title, axes or colour bar are none.
$('detail-map').onclick = (ev) => {
  const a = state.detail && state.detail.area;
  if (!a) return;
  const r = ev.currentTarget.getBoundingClientRect();
  const px = (ev.clientX - r.left) * a.image_px[0] / r.width, py = (ev.clientY - r.top) * a.image_px[1] / r.height;
  const [left, top, width, height] = a.map_px;
  const fx = (px - left) / width, fy = (py - top) / height;
  if (fx < -0.02 || fx > 1.02 || fy < -0.02 || fy > 1.02) return;
  const clamp = (f) => Math.min(1, Math.max(0, f));
  showCurve(state.detail.id, a.x_mm[0] + clamp(fx) * (a.x_mm[1] - a.x_mm[0]),
    a.y_mm[1] - clamp(fy) * (a.y_mm[1] - a.y_mm[0]));
};

const fixed = (v, digits) => (v === null || v === undefined ? '-' : v.toFixed(digits));

async function showCurve(id, x_mm, y_mm) {
  let c;
  try { c = await api('GET', `/api/scans/${id}/curve?x_mm=${x_mm.toFixed(3)}&y_mm=${y_mm.toFixed(3)}`); }
  catch (e) { message(e.message); return; }
  const s = c.sample;
  $('curve-view').hidden = false;
  $('curve-title').textContent = `scan ${id}, grid point (${s.ix}, ${s.iy}): normal force against indentation from the ` +
    (c.contact === 'fit' ? 'fitted contact (at 0)' : 'contact');
  $('curve-point').textContent = `ix ${s.ix}, iy ${s.iy} at ${fixed(s.x_mm, 2)}, ${fixed(s.y_mm, 2)} mm`;
  $('curve-stiffness').textContent = `${fixed(s.stiffness_n_per_mm, 3)} N/mm at ${fixed(s.depth_mm, 2)} mm depth ` +
    `(${fixed(s.normal_force_n, 3)} N)`;
  $('curve-modulus').textContent = s.modulus_kpa === null ? '- (no modulus fitted)' : `${s.modulus_kpa.toFixed(1)} kPa`;
  $('curve-contact').textContent = c.contact === 'fit'
    ? `z ${fixed(s.contact_z_mm, 3)} mm ± ${fixed(s.contact_sigma_mm, 3)} mm, fitted to the curve`
    : `z ${fixed(s.contact_z_mm, 3)} mm, the threshold crossing (probe.contact_threshold_g): no curve stored`;
  $('curve-fit').textContent = c.contact === 'fit'
    ? `baseline ${fixed(s.baseline_n, 4)} N, residual RMS ${fixed(s.fit_rms_n, 4)} N, ${c.readings.length} readings` : '-';
  $('curve-flags').textContent = c.flag_names.length ? c.flag_names.join(', ') : 'none';
  drawCurve(c);
}

// The curve as SVG: normal force (N) against indentation (mm), the fitted contact at 0 and the
// depth the stiffness is read at.
function drawCurve(c) {
  const svg = $('curve-plot'), ns = 'http://www.w3.org/2000/svg';
  svg.innerHTML = '';
  const add = (tag, attrs, text) => {
    const e = document.createElementNS(ns, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    if (text !== undefined) e.textContent = text;
    svg.appendChild(e);
    return e;
  };
  const pts = c.readings.filter((r) => r.indentation_mm !== null && r.normal_force_n !== null);
  svg.dataset.readings = String(pts.length);
  const W = 440, H = 300, L = 56, R = 12, T = 12, B = 40;
  if (!pts.length) {
    add('text', { x: W / 2, y: H / 2, 'text-anchor': 'middle' }, 'no curve stored for this point');
    return;
  }
  const depth = c.sample.depth_mm;
  const xs = pts.map((r) => r.indentation_mm).concat([0, depth || 0]), fs = pts.map((r) => r.normal_force_n).concat([0]);
  const x0 = Math.min(...xs), x1 = Math.max(...xs), f0 = Math.min(...fs), f1 = Math.max(...fs);
  const X = (v) => L + (v - x0) / ((x1 - x0) || 1) * (W - L - R), Y = (v) => H - B - (v - f0) / ((f1 - f0) || 1) * (H - T - B);
  add('line', { class: 'axis', x1: L, y1: H - B, x2: W - R, y2: H - B });
  add('line', { class: 'axis', x1: L, y1: T, x2: L, y2: H - B });
  add('text', { x: L, y: H - B + 14, 'text-anchor': 'middle' }, x0.toFixed(2));
  add('text', { x: W - R, y: H - B + 14, 'text-anchor': 'end' }, x1.toFixed(2));
  add('text', { x: (L + W - R) / 2, y: H - 6, 'text-anchor': 'middle' }, 'indentation (mm)');
  add('text', { x: L - 4, y: H - B, 'text-anchor': 'end' }, f0.toFixed(3));
  add('text', { x: L - 4, y: T + 8, 'text-anchor': 'end' }, f1.toFixed(3));
  add('text', { x: 14, y: (T + H - B) / 2, 'text-anchor': 'middle', transform: `rotate(-90 14 ${(T + H - B) / 2})` },
    'normal force (N)');
  if (c.contact === 'fit') {
    add('line', { class: 'contact', x1: X(0), y1: T, x2: X(0), y2: H - B });
    add('text', { x: X(0) + 3, y: T + 10 }, 'contact');
  }
  if (depth) add('line', { class: 'depth', x1: X(depth), y1: T, x2: X(depth), y2: H - B });
  add('polyline', { points: pts.map((r) => `${X(r.indentation_mm).toFixed(1)},${Y(r.normal_force_n).toFixed(1)}`).join(' '),
    fill: 'none', stroke: '#93c5fd' });
  for (const r of pts) add('circle', { class: 'reading', cx: X(r.indentation_mm).toFixed(1), cy: Y(r.normal_force_n).toFixed(1), r: 2 });
}

setRunState(null);
connect();
pollRig();
refreshHistory();
setInterval(pollRig, 2000);
setInterval(drawForces, 1000);  // the strip chart scrolls on between samples
loadConfigFolder();
