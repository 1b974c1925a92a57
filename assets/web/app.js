// The offset service's page: plain JS, no build step, no CDN. It talks to /v1 with the token
// the user types (kept in sessionStorage for this tab only).
'use strict';

const $ = (id) => document.getElementById(id);
let token = sessionStorage.getItem('nuoffset-token') || '';
let machines = [];
const meshFiles = new Map(); // upload name -> {file, bounds: {x0, x1, y0, y1} | null}
let queueTimer = null, jobTimer = null;

async function api(path, options = {}) {
  const headers = Object.assign({}, options.headers || {});
  if (token) headers['Authorization'] = 'Bearer ' + token;
  const res = await fetch(path, Object.assign({}, options, { headers }));
  if (res.status === 401) { showLogin('The token was not accepted.'); throw new Error('unauthorized'); }
  return res;
}
async function apiJson(path, options) {
  const res = await api(path, options);
  const body = await res.json().catch(() => ({}));
  if (!res.ok) throw new Error(body.error ? body.error + (body.path ? ' (at ' + body.path + ')' : '') : 'HTTP ' + res.status);
  return body;
}

function showLogin(message) {
  $('login-view').hidden = false;
  $('app-view').hidden = true;
  $('logout').hidden = true;
  $('login-error').textContent = message || '';
  clearInterval(queueTimer);
}
async function login(candidate) {
  token = candidate;
  const res = await fetch('/v1/jobs?limit=1', { headers: token ? { Authorization: 'Bearer ' + token } : {} });
  if (res.status === 401) { showLogin('The token was not accepted.'); return false; }
  sessionStorage.setItem('nuoffset-token', token);
  $('login-view').hidden = true;
  $('app-view').hidden = false;
  $('logout').hidden = false;
  await loadMachines();
  refreshQueue();
  clearInterval(queueTimer);
  queueTimer = setInterval(refreshQueue, 1000);
  route();
  return true;
}

// ---- machines and the platform drawing ----
async function loadMachines() {
  machines = (await apiJson('/v1/machines')).machines.filter((m) => !m.error);
  const sel = $('machine');
  sel.innerHTML = '';
  for (const m of machines) {
    const o = document.createElement('option');
    o.value = m.name;
    o.textContent = m.name + ' (' + m.platform[0] + ' x ' + m.platform[1] + ' ' + m.unit + ')';
    sel.appendChild(o);
  }
  const pro = machines.findIndex((m) => m.name === 'viper-pro-like');
  if (pro >= 0) sel.selectedIndex = pro;
  drawPlatform();
}
function machine() { return machines.find((m) => m.name === $('machine').value); }

// XY bounds of an STL (binary or ASCII); null for other formats (drawn as a dot).
function stlBounds(buffer) {
  const bytes = new Uint8Array(buffer);
  const view = new DataView(buffer);
  const box = { x0: Infinity, x1: -Infinity, y0: Infinity, y1: -Infinity };
  const add = (x, y) => { box.x0 = Math.min(box.x0, x); box.x1 = Math.max(box.x1, x); box.y0 = Math.min(box.y0, y); box.y1 = Math.max(box.y1, y); };
  if (buffer.byteLength >= 84) {
    const n = view.getUint32(80, true);
    if (84 + 50 * n === buffer.byteLength) {
      for (let t = 0; t < n; ++t)
        for (let v = 0; v < 3; ++v) {
          const at = 84 + 50 * t + 12 + 12 * v;
          add(view.getFloat32(at, true), view.getFloat32(at + 4, true));
        }
      return isFinite(box.x0) ? box : null;
    }
  }
  const text = new TextDecoder().decode(bytes);
  const re = /vertex\s+(\S+)\s+(\S+)\s+(\S+)/g;
  let m;
  while ((m = re.exec(text))) add(parseFloat(m[1]), parseFloat(m[2]));
  return isFinite(box.x0) ? box : null;
}

function unitScale(from, to) {
  if (!from || from === to) return 1;
  return from === 'mm' && to === 'in' ? 1 / 25.4 : from === 'in' && to === 'mm' ? 25.4 : 1;
}

function partRows() {
  return [...$('parts').tBodies[0].rows].map((r) => ({
    row: r,
    name: r.querySelector('.p-name').value.trim(),
    file: r.querySelector('.p-file').value,
    x: parseFloat(r.querySelector('.p-x').value),
    y: parseFloat(r.querySelector('.p-y').value),
    rotate: parseFloat(r.querySelector('.p-rot').value) || 0,
  }));
}

function addPartRow(file) {
  const tr = document.createElement('tr');
  const n = $('parts').tBodies[0].rows.length + 1;
  tr.innerHTML = '<td><input class="p-name" size="12"></td><td><select class="p-file"></select></td>' +
    '<td><input class="p-x" type="number" step="any" value="0"></td><td><input class="p-y" type="number" step="any" value="0"></td>' +
    '<td><input class="p-rot" type="number" step="any" value="0"></td><td><button type="button" class="p-del">Remove</button></td>';
  $('parts').tBodies[0].appendChild(tr);
  fillFileSelect(tr.querySelector('.p-file'), file);
  tr.querySelector('.p-name').value = (file || 'part').replace(/\.[^.]*$/, '').replace(/[^A-Za-z0-9_-]/g, '_') + (file ? '' : '_' + n);
  tr.querySelector('.p-del').onclick = () => { tr.remove(); drawPlatform(); };
  tr.querySelectorAll('input,select').forEach((e) => e.addEventListener('input', drawPlatform));
  drawPlatform();
}
function fillFileSelect(sel, chosen) {
  const keep = chosen || sel.value;
  sel.innerHTML = '';
  for (const name of meshFiles.keys()) {
    const o = document.createElement('option');
    o.value = o.textContent = name;
    sel.appendChild(o);
  }
  if (keep) sel.value = keep;
}

function drawPlatform() {
  const c = $('platform'), g = c.getContext('2d');
  g.clearRect(0, 0, c.width, c.height);
  const m = machine();
  if (!m) return;
  const [W, H] = m.platform;
  const s = Math.min((c.width - 20) / W, (c.height - 20) / H);
  const X = (x) => c.width / 2 + x * s, Y = (y) => c.height / 2 - y * s;
  g.strokeStyle = '#20303f'; g.lineWidth = 2;
  g.strokeRect(X(-W / 2), Y(H / 2), W * s, H * s);
  g.fillStyle = '#888'; g.fillText(W + ' x ' + H + ' ' + m.unit + ' (' + m.name + ')', X(-W / 2) + 4, Y(H / 2) + 14);
  let outside = [];
  for (const p of partRows()) {
    const mesh = meshFiles.get(p.file);
    if (!mesh || !isFinite(p.x) || !isFinite(p.y)) continue;
    const k = unitScale($('units').value || m.unit, m.unit);
    const b = mesh.bounds;
    const hw = b ? (b.x1 - b.x0) * k / 2 : 0.2, hh = b ? (b.y1 - b.y0) * k / 2 : 0.2;
    const a = p.rotate * Math.PI / 180, ca = Math.cos(a), sa = Math.sin(a);
    const corners = [[-hw, -hh], [hw, -hh], [hw, hh], [-hw, hh]].map(([u, v]) => [p.x + ca * u - sa * v, p.y + sa * u + ca * v]);
    const off = corners.some(([x, y]) => Math.abs(x) > W / 2 || Math.abs(y) > H / 2);
    if (off) outside.push(p.name);
    g.beginPath();
    corners.forEach(([x, y], i) => (i ? g.lineTo(X(x), Y(y)) : g.moveTo(X(x), Y(y))));
    g.closePath();
    g.fillStyle = off ? '#f6d0cdcc' : '#d4e4fbcc'; g.fill();
    g.strokeStyle = off ? '#b3261e' : '#2b5fad'; g.lineWidth = 1; g.stroke();
    g.fillStyle = '#1d232a'; g.fillText(p.name, X(p.x) + 3, Y(p.y) - 3);
  }
  $('platform-note').textContent = outside.length ? 'Off the platform: ' + outside.join(', ') : 'Footprints are the meshes\' bounding boxes, rotated about their centres.';
}

async function onMeshes(ev) {
  for (const f of ev.target.files) {
    const name = f.name.replace(/[^A-Za-z0-9._+-]/g, '_').replace(/^\.+/, '');
    const bounds = /\.stl$/i.test(name) ? stlBounds(await f.arrayBuffer()) : null;
    const isNew = !meshFiles.has(name);
    meshFiles.set(name, { file: f, bounds });
    document.querySelectorAll('.p-file').forEach((s) => fillFileSelect(s));
    if (isNew) addPartRow(name);
  }
  drawPlatform();
}

async function onSubmit(ev) {
  ev.preventDefault();
  const status = $('submit-status');
  const parts = partRows();
  if (!parts.length) { status.textContent = 'Add a mesh first.'; return; }
  const job = { machine: $('machine').value, output: 'out', parts: [] };
  if ($('units').value) job.units = $('units').value;
  const voxel = parseFloat($('voxel').value);
  if (voxel > 0) job.voxel = voxel;
  if ($('want-layers').checked) job.layers = { file: 'platform.cli', thickness: parseFloat($('thickness').value) };
  if ($('want-evaluate').checked) job.evaluate = true;
  const form = new FormData();
  const used = new Set();
  for (const p of parts) {
    job.parts.push({ file: p.file, name: p.name, at: [p.x, p.y], rotate: p.rotate });
    used.add(p.file);
  }
  form.append('job', new Blob([JSON.stringify(job)], { type: 'application/json' }), 'job.json');
  for (const name of used) form.append(name, meshFiles.get(name).file, name);
  status.textContent = 'Uploading...';
  try {
    const r = await apiJson('/v1/jobs', { method: 'POST', body: form });
    status.textContent = 'Submitted job ' + r.id + '.';
    status.className = '';
    refreshQueue();
    location.hash = '#job/' + r.id;
  } catch (e) {
    status.textContent = e.message;
    status.className = 'error';
  }
}

// ---- the queue ----
function fmtSeconds(s) { return s == null ? '' : s < 90 ? s.toFixed(1) + ' s' : (s / 60).toFixed(1) + ' min'; }
async function refreshQueue() {
  let jobs;
  try { jobs = (await apiJson('/v1/jobs?limit=50')).jobs; } catch (e) { return; }
  const tb = $('jobs').tBodies[0];
  tb.innerHTML = '';
  for (const j of jobs) {
    const tr = document.createElement('tr');
    tr.dataset.id = j.id;
    tr.innerHTML = '<td><a href="#job/' + j.id + '"><code>' + j.id.slice(0, 8) + '</code></a></td><td></td>' +
      '<td><span class="state ' + j.state + '">' + j.state + '</span></td>' +
      '<td><progress max="1" value="' + j.progress + '"></progress> ' + Math.round(100 * j.progress) + '%</td>' +
      '<td>' + fmtSeconds(j.elapsed_seconds) + '</td><td></td>';
    tr.cells[1].textContent = j.name;
    if (j.state === 'queued' || j.state === 'running') {
      const b = document.createElement('button');
      b.textContent = 'Cancel';
      b.onclick = () => api('/v1/jobs/' + j.id, { method: 'DELETE' }).then(refreshQueue);
      tr.cells[5].appendChild(b);
    }
    tb.appendChild(tr);
  }
}

// ---- one job ----
async function showJob(id) {
  $('job-view').hidden = false;
  $('job-id').textContent = id;
  clearInterval(jobTimer);
  let shownDone = false;
  const tick = async () => {
    let j;
    try { j = await apiJson('/v1/jobs/' + id); } catch (e) { $('job-error').textContent = e.message; return; }
    $('job-state').textContent = j.state;
    $('job-state').className = 'state ' + j.state;
    $('job-progress').value = j.progress;
    $('job-stage').textContent = (j.stage ? j.stage + ', ' : '') + fmtSeconds(j.elapsed_seconds) +
      (j.remaining_seconds_estimate != null ? ', about ' + fmtSeconds(j.remaining_seconds_estimate) + ' left' : '');
    $('job-error').textContent = j.error ? j.error.error + (j.error.path ? ' (at ' + j.error.path + ')' : '') : '';
    if (j.state !== 'queued' && j.state !== 'running') clearInterval(jobTimer);
    if (j.state === 'done' && !shownDone) { shownDone = true; await showResults(id); }
  };
  $('job-files').innerHTML = '';
  $('job-figures').innerHTML = '';
  $('layer-viewer').hidden = true;
  $('accuracy').hidden = true;
  await tick();
  jobTimer = setInterval(tick, 1000);
}

async function fetchBlob(url) {
  const res = await api(url);
  if (!res.ok) throw new Error('HTTP ' + res.status);
  return res.blob();
}
async function sha256Hex(blob) {
  const d = await crypto.subtle.digest('SHA-256', await blob.arrayBuffer());
  return [...new Uint8Array(d)].map((b) => b.toString(16).padStart(2, '0')).join('');
}

async function showResults(id) {
  const files = (await apiJson('/v1/jobs/' + id + '/files')).files;
  const ul = $('job-files');
  ul.innerHTML = '';
  for (const f of files.filter((f) => !f.name.startsWith('svg/'))) {
    const li = document.createElement('li');
    const a = document.createElement('a');
    a.href = '#';
    a.textContent = f.name;
    a.className = 'download';
    a.dataset.name = f.name;
    a.onclick = async (ev) => {
      ev.preventDefault();
      const blob = await fetchBlob(f.url);
      const ok = (await sha256Hex(blob)) === f.sha256;
      $('download-status').textContent = 'Downloaded ' + f.name + ', ' + blob.size + ' bytes, SHA-256 ' + (ok ? 'matches' : 'DOES NOT MATCH');
      const link = document.createElement('a');
      link.href = URL.createObjectURL(blob);
      link.download = f.name;
      document.body.appendChild(link);
      link.click();
      link.remove();
    };
    li.appendChild(a);
    li.appendChild(document.createTextNode(' (' + f.size.toLocaleString() + ' bytes)'));
    ul.appendChild(li);
  }
  const report = files.find((f) => f.name === 'job_report.json');
  if (report) {
    const r = JSON.parse(await (await fetchBlob(report.url)).text());
    const t = document.createElement('table');
    t.innerHTML = '<thead><tr><th>Part</th><th>Voxel</th><th>Triangles</th><th>Max deviation (voxels)</th><th>Volume</th><th>Seconds</th></tr></thead><tbody></tbody>';
    for (const p of r.parts || []) {
      const row = t.tBodies[0].insertRow();
      const o = p.output || {};
      [p.name, p.resolution && p.resolution.voxel_size, o.triangles,
        o.deviation && o.deviation.max_voxels != null ? o.deviation.max_voxels.toFixed(3) : '',
        o.volume != null ? o.volume.toPrecision(6) : '', p.total_seconds != null ? p.total_seconds.toFixed(1) : '']
        .forEach((v) => { row.insertCell().textContent = v == null ? '' : v; });
    }
    $('job-figures').innerHTML = '<h3>Report (' + (r.units || '') + ')</h3>';
    $('job-figures').appendChild(t);
  }
  const png = files.find((f) => f.name === 'accuracy.png');
  if (png) {
    $('accuracy-image').src = URL.createObjectURL(await fetchBlob(png.url));
    $('accuracy').hidden = false;
  }
  const svgs = files.filter((f) => f.name.startsWith('svg/') && f.name.endsWith('.svg'));
  if (svgs.length) {
    $('layer-viewer').hidden = false;
    const slider = $('layer-slider');
    slider.max = svgs.length - 1;
    slider.value = 0;
    const show = async () => {
      const f = svgs[slider.value];
      $('layer-label').textContent = 'layer ' + (+slider.value + 1) + ' of ' + svgs.length + ' (' + f.name.slice(4) + ')';
      const img = document.createElement('img');
      img.src = URL.createObjectURL(await fetchBlob(f.url));
      img.alt = f.name;
      $('layer-image').replaceChildren(img);
    };
    slider.oninput = show;
    show();
  }
}

function route() {
  const m = location.hash.match(/^#job\/([0-9a-f]{32})$/);
  if (m) showJob(m[1]);
  else { $('job-view').hidden = true; clearInterval(jobTimer); }
}

$('login-form').addEventListener('submit', (ev) => { ev.preventDefault(); login($('token').value.trim()); });
$('logout').onclick = () => { sessionStorage.removeItem('nuoffset-token'); token = ''; showLogin(''); };
$('meshes').addEventListener('change', onMeshes);
$('add-part').onclick = () => addPartRow([...meshFiles.keys()][0]);
$('machine').addEventListener('change', drawPlatform);
$('units').addEventListener('change', drawPlatform);
$('submit-form').addEventListener('submit', onSubmit);
window.addEventListener('hashchange', route);
// A server without tokens (loopback) lets the page in at once.
login(token).then((ok) => { if (!ok && !token) showLogin(''); });
