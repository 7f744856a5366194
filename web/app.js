// chor studio's front end: plain ES modules, three.js from the studio itself.
import { setupLive } from './live.js';
import { setupVocabulary } from './vocabulary.js';
import { COLORS, View, fpsText } from './view.js';

const $ = (id) => document.getElementById(id);

// ------------------------------------------------------------------ the API

async function api(path, options = {}) {
  const init = { method: options.method || 'GET', headers: {} };
  if (options.body !== undefined) {
    init.method = options.method || 'POST';
    init.headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(options.body);
  }
  const response = await fetch(path, init);
  const data = await response.json().catch(() => ({ error: `HTTP ${response.status}` }));
  if (!response.ok) throw new Error(data.error || `HTTP ${response.status}`);
  return data;
}

function say(text, isError = false) {
  const m = $('message');
  m.textContent = text;
  m.className = isError ? 'error' : '';
}

async function attempt(what) {
  try {
    return await what();
  } catch (e) {
    say(e.message, true);
    return undefined;
  }
}

// Polls a background job, showing its progress, until it is finished.
let currentJob = null;
async function runJob(id) {
  currentJob = id;
  $('progress').hidden = false;
  $('generate').disabled = $('session-continue').disabled = true;
  try {
    for (;;) {
      const job = await api(`/api/jobs/${id}`);
      $('progress-bar').value = job.total ? job.done / job.total : 0;
      if (job.state === 'done') return job.result;
      if (job.state === 'failed') throw new Error(job.error);
      if (job.state === 'cancelled') throw new Error('cancelled');
      await new Promise((r) => setTimeout(r, 150));
    }
  } finally {
    currentJob = null;
    $('progress').hidden = true;
    $('generate').disabled = $('session-continue').disabled = false;
  }
}

// ------------------------------------------------------------------ state

const state = {
  status: null,
  source: null,        // {path, clip?, fps?}: the opened recording
  primeRange: null,    // [begin, end) in the recording's frames
  results: [],         // [{view, clip, variation}]
  lastGenerate: null,  // the request of the shown results (to keep one into a new session)
  session: null,       // the open session's view
  playing: false,
  time: 0,
};
const viewer = new View($('viewer'));
// A partner model (chor train --partner) dances with the phrase as its leader; a solo model continues it.
const partnerModel = () => Boolean(state.status && state.status.model && state.status.model.kind === 'partner');

function resetResults() {
  for (const r of state.results) r.view.dispose();
  state.results = [];
  $('results').replaceChildren();  // the boxes too, captions and buttons: not only their views
  $('results-title').hidden = true;
}

// A clip that plays `prime` then `generated` (same skeleton and rate).
function joined(prime, generated) {
  const positions = new Float32Array(prime.positions.length + generated.length);
  positions.set(prime.positions);
  positions.set(generated, prime.positions.length);
  const per = prime.skeleton.joints.length * 3;
  return { fps: prime.fps, skeleton: prime.skeleton, frames: positions.length / per, positions, primeFrames: prime.frames };
}

const hex = (c) => `#${c.toString(16).padStart(6, '0')}`;

// The results' title, shown above them.
function resultsTitle(title) {
  resetResults();
  $('results-title').hidden = false;
  $('results-title').textContent = title;
}

// One result's box under the title: its view and a caption that starts with `label` in `color`.
function resultBox(className, label, color) {
  const box = document.createElement('div');
  box.className = className;
  const element = document.createElement('div');
  element.className = 'view';
  const caption = document.createElement('div');
  caption.className = 'caption';
  caption.innerHTML = `<span style="color:${hex(color)}">${label}</span>`;
  box.append(element, caption);
  $('results').appendChild(box);
  return { view: new View(element), caption };
}

// K results side by side, each with a keep button.
function showResults(prime, variations, onKeep, title) {
  resultsTitle(title);
  variations.forEach((v, i) => {
    const { view, caption } = resultBox('result', `variation ${i + 1}`, COLORS[i % COLORS.length]);
    if (onKeep) {
      const keep = document.createElement('button');
      keep.textContent = 'Keep';
      keep.onclick = () => onKeep(i + 1);
      caption.appendChild(keep);
    }
    const clip = joined(prime, v.positions);
    view.load(clip, COLORS[i % COLORS.length]);
    state.results.push({ view, clip });
  });
  state.time = 0;
  state.playing = true;
}

// A partner job's result in one view: the leader and its K partners, each its
// own colour, on one clock. Buttons show one partner (or all); the shown one
// (or the leader) downloads as BVH.
const LEADER_COLOR = COLORS[0];
function showDuet(result, job, title) {
  resultsTitle(title);
  const { view, caption } = resultBox('result duet', 'leader', LEADER_COLOR);
  const partners = result.partners.map((p, i) => ({ clip: p, color: COLORS[(i + 1) % COLORS.length] }));
  view.load(result.leader, LEADER_COLOR, partners);
  const duet = { view, clip: result.leader, job, partners: result.partners.length, shown: 0 };
  // shown: 0 every partner, else partner k alone.
  const show = (k) => {
    duet.shown = k;
    partners.forEach((_, i) => view.setVisible(i + 1, k === 0 || k === i + 1));
    caption.querySelectorAll('button.partner').forEach((b) => b.classList.toggle('on', Number(b.dataset.k) === k));
  };
  const button = (text, k, color) => {
    const b = document.createElement('button');
    b.className = 'partner';
    b.dataset.k = k;
    b.textContent = text;
    if (color !== undefined) b.style.color = hex(color);
    b.onclick = () => show(k);
    caption.appendChild(b);
  };
  partners.forEach((p, i) => button(`partner ${i + 1}`, i + 1, p.color));
  if (partners.length > 1) button('all', 0);
  const download = document.createElement('button');
  download.textContent = 'Download BVH';
  download.title = 'The partner shown (partner 1 when all are), and with shift the leader';
  download.onclick = (e) => {
    const dancer = e.shiftKey ? 'leader' : `partner${duet.shown || 1}`;
    window.location.href = `/api/export?job=${job}&dancer=${dancer}`;
  };
  caption.appendChild(download);
  state.results.push(duet);
  show(1);
  state.time = 0;
  state.playing = true;
}

// --------------------------------------------------------------- playback

function frameCount() { return viewer.clip ? viewer.clip.frames : 0; }

// A frame set by hand is drawn now, not at the next animation frame, which a
// busy or hidden page may hold back.
function setFrame(frame) {
  if (!viewer.clip) return;
  state.time = frame / viewer.clip.fps;
  updateTransport();
  renderViews();
}

function renderViews() {
  viewer.render();
  for (const r of state.results) r.view.render();
}

function updateTransport() {
  const clip = viewer.clip;
  if (!clip) return;
  const frame = Math.floor(state.time * clip.fps) % Math.max(clip.frames, 1);
  $('scrub').max = Math.max(clip.frames - 1, 0);
  $('scrub').value = frame;
  $('time').textContent = `${(frame / clip.fps).toFixed(2)} s / ${(clip.frames / clip.fps).toFixed(2)} s`;
  $('play').textContent = state.playing ? '❚❚' : '▶';
  viewer.show(frame);
  for (const r of state.results) r.view.show(Math.floor(state.time * r.clip.fps) % r.clip.frames);
  drawTimeline();
}

let live = null;  // the Live panel (live.js), once the status is in
let vocabulary = null;  // the vocabulary panel (vocabulary.js), when the studio has one
let last = performance.now();
function tick(now) {
  const dt = (now - last) / 1000;
  last = now;
  if (state.playing) state.time += dt;
  updateTransport();
  renderViews();
  if (live) live.render();
  requestAnimationFrame(tick);
}

// ----------------------------------------------------------------- timeline

function drawTimeline() {
  const canvas = $('timeline');
  if (canvas.width !== canvas.clientWidth) canvas.width = canvas.clientWidth;
  const g = canvas.getContext('2d'), w = canvas.width, h = canvas.height, n = frameCount();
  g.clearRect(0, 0, w, h);
  if (!n) return;
  if (viewer.clip.segments) {  // a session's piece: its parts
    viewer.clip.segments.forEach((s, i) => {
      g.fillStyle = s.id.startsWith('A') ? '#3d6f99' : '#9a6a3a';
      g.fillRect((s.begin / n) * w, 0, ((s.end - s.begin) / n) * w - 1, h);
      g.fillStyle = '#fff';
      g.fillText(s.id, (s.begin / n) * w + 4, 14);
    });
  }
  if (state.primeRange) {
    const [a, b] = state.primeRange;
    g.fillStyle = 'rgba(127, 209, 255, 0.45)';
    g.fillRect((a / n) * w, 0, ((b - a) / n) * w, h);
  }
  const x = ((Number($('scrub').value) + 0.5) / n) * w;
  g.fillStyle = '#ffcf70';
  g.fillRect(x - 1, 0, 2, h);
}

function timelineFrame(event) {
  const rect = $('timeline').getBoundingClientRect();
  const f = Math.round(((event.clientX - rect.left) / rect.width) * frameCount());
  return Math.max(0, Math.min(frameCount(), f));
}

let dragStart = null;
$('timeline').addEventListener('pointerdown', (e) => {
  if (!state.source) return;
  dragStart = timelineFrame(e);
  $('timeline').setPointerCapture(e.pointerId);
});
$('timeline').addEventListener('pointermove', (e) => {
  if (dragStart === null) return;
  const f = timelineFrame(e);
  state.primeRange = [Math.min(dragStart, f), Math.max(dragStart, f)];
  setFrame(f);
  showPrimeLine();
});
$('timeline').addEventListener('pointerup', (e) => {
  if (dragStart === null) return;
  const f = timelineFrame(e);
  if (Math.abs(f - dragStart) < 2) state.primeRange = null;  // a click: scrub only
  dragStart = null;
  showPrimeLine();
});

function showPrimeLine() {
  const clip = viewer.clip;
  if (!state.primeRange || !clip) {
    $('prime-line').textContent = partnerModel()
      ? 'Drag on the timeline to choose the leader\'s phrase: the partners dance with it.'
      : 'Drag on the timeline to choose the phrase that primes the model.';
    return;
  }
  const [a, b] = state.primeRange;
  $('prime-line').textContent = `Phrase: frames ${a}–${b} (${((b - a) / clip.fps).toFixed(2)} s) of ${state.source.path}`;
}

// ---------------------------------------------------------------- files

async function loadFiles() {
  const list = await api('/api/files');
  const ul = $('files');
  ul.innerHTML = '';
  const filter = $('filter').value.toLowerCase();
  for (const f of list.files) {
    const entries = f.kind === 'corpus' ? f.clips.map((c, i) => ({ label: `${f.path} › ${c.name}`, open: { path: f.path, clip: i }, kind: 'corpus' }))
      : [{ label: f.path, open: { path: f.path }, kind: f.kind }];
    for (const e of entries) {
      if (filter && !e.label.toLowerCase().includes(filter)) continue;
      const li = document.createElement('li');
      li.innerHTML = `<span class="kind">${e.kind}</span>`;
      li.append(e.label);
      li.onclick = () => openRecording(e.open, li);
      ul.appendChild(li);
    }
  }
  const sessions = $('sessions');
  sessions.innerHTML = '';
  for (const s of list.sessions) {
    const li = document.createElement('li');
    li.textContent = `${s.name} (${s.mode || '?'}, ${s.parts || 0} parts)`;
    li.onclick = () => attempt(() => openSession(s.name));
    sessions.appendChild(li);
  }
}

function sourceFps(path) {
  if ($('fps-in').value) return Number($('fps-in').value);
  return /salsa/i.test(path) ? 60 : undefined;  // the CMU salsa headers say 120; the takes are 60 fps
}

async function openRecording(open, li) {
  const source = { ...open };
  const fps = open.clip === undefined ? sourceFps(open.path) : undefined;
  if (fps) source.fps = fps;
  const query = new URLSearchParams({ path: source.path });
  if (source.clip !== undefined) query.set('clip', source.clip);
  if (source.fps) query.set('fps', source.fps);
  say('opening…');
  const clip = await attempt(() => api(`/api/clip?${query}`));
  if (!clip) return;
  document.querySelectorAll('#files li').forEach((x) => x.classList.remove('open'));
  li.classList.add('open');
  state.source = source;
  state.primeRange = [0, Math.min(clip.frames, Math.round(clip.fps * 3))];
  viewer.load(clip);
  $('viewer-title').textContent = `${source.path}${source.clip !== undefined ? ` › clip ${source.clip}` : ''} — ${clip.frames} frames at ${fpsText(clip.fps)}`;
  setFrame(0);
  showPrimeLine();
  say('');
  if (vocabulary) attempt(() => vocabulary.notate(source, clip));
}

// ------------------------------------------------------------- generating

function settings() {
  return {
    frames: Number($('frames').value), variations: Number($('variations').value), seed: Number($('seed').value),
    temperature: Number($('temperature').value), sigma_scale: Number($('sigma').value), most_likely: $('most-likely').checked,
    component_temperature: Number($('component-temperature').value),
    rigid: $('rigid').checked, plant_feet: $('plant-feet').checked,  // both on by default, as in chor generate
    // A partner's reach; empty: the model's own (the studio sends none).
    ...(partnerModel() && $('reach').value.trim() !== '' ? { reach_m: Number($('reach').value) } : {}),
    ...(partnerModel() ? { hold_hands: $('hold-hands').checked } : {}),  // on by default, as in chor generate
    sigma_schedule: $('sigma-schedule').value.trim(),  // empty: constant widths
    // Send OSC: the studio plays the first variation to HOST:PORT at the model's rate.
    ...($('osc-on').checked ? { osc: $('osc-target').value.trim() } : {}),
  };
}

function primeSpec() {
  if (!state.source || !state.primeRange) throw new Error('open a recording and drag out a phrase on the timeline first');
  return { ...state.source, begin: state.primeRange[0], end: state.primeRange[1] };
}

$('generate').onclick = () => attempt(async () => {
  if (partnerModel()) return dancePartners();
  const request = { ...settings(), prime: primeSpec() };
  say('generating…');
  const { job } = await api('/api/generate', { body: request });
  const result = await runJob(job);
  state.lastGenerate = request;
  showResults(result.prime, result.variations, keepIntoNewSession,
    `${result.variations.length} continuations of ${request.prime.path} (prime in the same colour, then the model)`);
  say(`generated ${result.variations.length} × ${result.frames} frames`);
});

// A composed score (vocabulary.js): its variations, after the phrase they continue when there is one.
function showComposition(result, prime) {
  const start = result.prime || { fps: result.variations[0].fps, skeleton: result.variations[0].skeleton, frames: 0, positions: [] };
  showResults(start, result.variations, null, `${result.variations.length} dance(s) of the score ` +
    `${result.symbols.join(' ')}${prime ? ` continuing ${prime.path}` : ''}`);
}

// A partner model: the phrase is the leader; each partner is as long as it.
async function dancePartners() {
  const { frames, ...request } = { ...settings(), leader: primeSpec() };
  say('dancing partners…');
  const { job } = await api('/api/generate', { body: request });
  const result = await runJob(job);
  showDuet(result, job, `${result.partners.length} partners for ${request.leader.path}, frames ` +
    `${request.leader.begin}–${request.leader.end} (the leader in blue, each partner in its colour)`);
  say(`danced ${result.partners.length} partners × ${result.frames} frames`);
}

$('cancel').onclick = () => currentJob && attempt(() => api(`/api/jobs/${currentJob}`, { method: 'DELETE' }));

// Keep from a free generation: a new session with the prime as A1, the model's
// B1 generated with the same settings, and variation k chosen.
async function keepIntoNewSession(k) {
  await attempt(async () => {
    const request = state.lastGenerate;
    if (request.prime.clip !== undefined) throw new Error('a session starts from a file (BVH, CSV or clip), not a corpus clip');
    const { begin, end, path, fps } = request.prime;
    const name = $('session-name').value.trim();
    say(`starting session ${name}…`);
    await api('/api/sessions', { body: { name, mode: $('session-mode').value, phrase: { path, begin, end, fps } } });
    const { prime, ...sampling } = request;  // the same frames, variations, seed and sampling
    const { job } = await api(`/api/sessions/${name}/continue`, { body: sampling });
    await runJob(job);
    showSession(await api(`/api/sessions/${name}/choose`, { body: { part: 'B1', variation: k } }));
    await loadFiles();
    say(`kept variation ${k} as B1 of session ${name}`);
  });
}

// ---------------------------------------------------------------- sessions

async function openSession(name) {
  showSession(await api(`/api/sessions/${name}`));
}

function showSession(view) {
  state.session = view;
  $('session-new').hidden = true;
  $('session-open').hidden = false;
  $('session-title').textContent = `${view.name}: ${view.mode}, next ${view.next.id}`;
  const ol = $('parts');
  ol.innerHTML = '';
  for (const p of view.parts) {
    const li = document.createElement('li');
    li.textContent = p.kind === 'human' ? `${p.id}: artist, ${p.frames} frames` :
      `${p.id}: model, ${p.frames} frames, variation ${p.chosen} of ${p.candidates.length}`;
    if (p.kind === 'model') li.className = 'chosen-model';
    ol.appendChild(li);
  }
  $('session-continue').disabled = view.next.human;
  $('session-add').disabled = !view.next.human;
  // The piece (or, in reinterpretation, the artist's line) in the main view.
  const out = view.outputs[0];
  const clip = { fps: view.fps, frames: out.frames, skeleton: view.skeleton, positions: out.positions, segments: out.segments };
  viewer.load(clip);
  state.source = null;
  state.primeRange = null;
  $('viewer-title').textContent = `session ${view.name}: ${out.name}, ${out.frames} frames (${view.outputs.map((o) => o.name).join(', ')})`;
  showPrimeLine();
  resetResults();
  const c = view.candidates;
  if (c.variations.length > 1) {
    const part = view.parts.find((p) => p.id === c.part);
    const segment = out.segments.find((s) => s.id === c.part) || { begin: 0 };
    const prime = { ...clip, frames: segment.begin, positions: out.positions.slice(0, segment.begin * view.skeleton.joints.length * 3) };
    showResults(prime, c.variations, (k) => attempt(async () => showSession(await api(`/api/sessions/${view.name}/choose`, { body: { part: c.part, variation: k } }))),
      `${c.part}: ${c.variations.length} variations (variation ${part.chosen} is in the piece)`);
  }
}

$('session-continue').onclick = () => attempt(async () => {
  const name = state.session.name;
  const { job } = await api(`/api/sessions/${name}/continue`, { body: settings() });
  showSession(await runJob(job));
  await loadFiles();
});

$('session-add').onclick = () => attempt(async () => {
  const phrase = primeSpec();
  showSession(await api(`/api/sessions/${state.session.name}/add`, { body: { phrase } }));
  await loadFiles();
});

$('export-bvh').onclick = () => {
  const out = state.session.outputs[0].name;
  window.location.href = `/api/export?session=${encodeURIComponent(state.session.name)}&format=bvh&output=${out}`;
};

// The video is rendered as a job (with progress), then downloaded.
$('export-mp4').onclick = () => attempt(async () => {
  const { job } = await api(`/api/sessions/${state.session.name}/render`, { body: {} });
  const result = await runJob(job);
  say(`rendered ${result.file}`);
  window.location.href = result.download;
});

$('session-close').onclick = () => {
  state.session = null;
  $('session-new').hidden = false;
  $('session-open').hidden = true;
  resetResults();
};

// ------------------------------------------------------------------ wiring

$('play').onclick = () => { state.playing = !state.playing; };
// Turning follow off frames the whole motion again.
$('follow').onchange = () => {
  for (const v of [viewer, ...state.results.map((r) => r.view)]) {
    v.following = false;
    v.fit();
  }
};
$('scrub').oninput = () => { state.playing = false; setFrame(Number($('scrub').value)); };
$('filter').oninput = () => attempt(loadFiles);
document.addEventListener('keydown', (e) => {
  if (e.code === 'Space' && e.target.tagName !== 'INPUT') { state.playing = !state.playing; e.preventDefault(); }
});

async function start() {
  const status = await attempt(() => api('/api/status'));
  if (!status) return;
  state.status = status;
  $('model-line').textContent = status.model
    ? `${status.model.kind} model ${status.model.run} (step ${status.model.step}, ${fpsText(status.model.fps)})` : 'no model: viewing only';
  if (partnerModel()) {  // it dances with the phrase as its leader, for the phrase's length
    $('generate').textContent = 'Dance partners for the phrase (the leader)';
    $('frames').disabled = true;
    $('frames').title = 'A partner dances for the whole leader: the phrase sets its length';
    $('session-open').title = $('session-new').title = 'Sessions continue phrases with a solo model';
    $('reach-label').hidden = false;
    $('hold-hands-label').hidden = false;
    $('reach').placeholder = `the model's, ${status.model.reach_m.toFixed(2)}`;
  }
  $('frames').max = status.limits.max_frames;
  $('variations').max = status.limits.max_variations;
  $('generate').disabled = !status.model;
  live = setupLive({ api, attempt, say, status });
  vocabulary = await setupVocabulary({ api, attempt, say, runJob, showComposition, selectedPhrase: primeSpec });
  await attempt(loadFiles);
  requestAnimationFrame(tick);
}
start();

// For the browser test: how far each result's figure reaches towards its canvas's edges, over all its frames.
window.chorStudio = {
  // The Live panel: events heard, whether a dancer and how many model figures were drawn, the port, the stats.
  live: () => (live ? live.state() : null),
  resultExtents: () => state.results.map((r) => r.view.projectedExtent()),
  resultFrames: () => state.results.map((r) => r.clip.frames),
  // The duet's figures: which are drawn and the frame each shows (one clock: the same frame).
  vocabulary: () => (vocabulary ? vocabulary.state() : null),
  duet: () => state.results.filter((r) => r.job !== undefined).map((r) => ({
    figures: r.view.figures.map((f) => ({ visible: f.figure.lines.visible, frames: f.clip.frames })),
    frame: r.view.shownFrame, shown: r.shown,
  })),
};
