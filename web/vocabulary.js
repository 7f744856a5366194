// The studio's movement vocabulary (issue 32): a palette of its symbols, each
// drawn from poses of its prototype phrase; the score of the opened recording
// in a strip under the timeline; a composition strip that symbols are dragged
// (or clicked) into and danced from; and "continue in the style of" a symbol,
// the selected phrase continued by phrases of it.
const $ = (id) => document.getElementById(id);

// Symbol `s`'s poses drawn into a small canvas, seen from the front: the first faint, the last full.
function drawThumbnail(canvas, s, parents) {
  const g = canvas.getContext('2d'), w = canvas.width, h = canvas.height;
  g.fillStyle = '#15171b';
  g.fillRect(0, 0, w, h);
  if (!s.poses.length) return;
  const root = parents.indexOf(-1) * 3, first = s.poses[0];
  const scale = h / 2.1, x0 = w / 2, y0 = h - 4;  // about 2 m from the floor up
  s.poses.forEach((pose, i) => {
    const alpha = 0.25 + 0.75 * (i / Math.max(1, s.poses.length - 1));
    g.strokeStyle = `rgba(127, 209, 255, ${alpha})`;
    g.lineWidth = i === s.poses.length - 1 ? 1.6 : 1;
    g.beginPath();
    parents.forEach((p, j) => {
      if (p < 0) return;
      const at = (k) => [x0 + (pose[k * 3] - first[root]) * scale, y0 - pose[k * 3 + 1] * scale];
      const [ax, ay] = at(j), [bx, by] = at(p);
      g.moveTo(ax, ay);
      g.lineTo(bx, by);
    });
    g.stroke();
  });
}

export async function setupVocabulary({ api, attempt, say, runJob, showComposition, selectedPhrase }) {
  let vocabulary;
  try {
    vocabulary = await api('/api/vocabulary');
  } catch (e) {  // 409: the studio has no vocabulary
    $('vocabulary-panel').hidden = true;
    return null;
  }
  $('vocabulary-panel').hidden = false;
  const composition = [];  // the symbols of the composition strip
  const seen = { palette: 0, score: [], composed: 0 };

  function chip(name, onclick, title) {
    const span = document.createElement('span');
    span.className = 'chip';
    span.textContent = name;
    span.title = title;
    span.onclick = onclick;
    return span;
  }

  function showComposition_() {
    const strip = $('compose-strip');
    strip.innerHTML = '';
    if (!composition.length) strip.textContent = 'Drag symbols here (or click them) to write a score.';
    composition.forEach((name, i) =>
      strip.appendChild(chip(name, () => { composition.splice(i, 1); showComposition_(); }, 'click to take it out')));
    $('compose-dance').disabled = $('compose-continue').disabled = !composition.length;
  }
  const add = (name) => { composition.push(name); showComposition_(); };

  const palette = $('palette');
  palette.innerHTML = '';
  for (const s of vocabulary.symbols) {
    const tile = document.createElement('div');
    tile.className = 'tile';
    tile.draggable = true;
    tile.title = `${s.name}: ${(100 * s.frequency).toFixed(1)} % of the training phrases, spread ${s.spread.toFixed(2)}. ` +
      'Click or drag into the score; double-click: continue the selected phrase in its style.';
    const canvas = document.createElement('canvas');
    canvas.width = 56;
    canvas.height = 72;
    drawThumbnail(canvas, s, vocabulary.parents);
    const label = document.createElement('div');
    label.textContent = s.name;
    tile.append(canvas, label);
    tile.onclick = () => add(s.name);
    tile.ondblclick = () => attempt(() => continueInStyle(s.name));
    tile.ondragstart = (e) => e.dataTransfer.setData('text/plain', s.name);
    palette.appendChild(tile);
  }
  seen.palette = vocabulary.symbols.length;
  const strip = $('compose-strip');
  strip.ondragover = (e) => e.preventDefault();
  strip.ondrop = (e) => {
    e.preventDefault();
    const name = e.dataTransfer.getData('text/plain');
    if (vocabulary.symbols.some((s) => s.name === name)) add(name);
  };
  showComposition_();

  async function dance(score, prime, from) {
    const body = { score, variations: Number($('variations').value), seed: Number($('seed').value), from };
    if (prime) body.prime = prime;
    say('composing…');
    const { job } = await api('/api/compose', { body });
    const result = await runJob(job);
    seen.composed = result.variations.length;
    showComposition(result, prime);
    say(`danced ${score.length} phrases, ${result.variations.length} variation(s)`);
  }
  // The selected phrase continued by four phrases of one symbol.
  async function continueInStyle(name) {
    await dance([name, name, name, name], selectedPhrase(), 'symbols');
  }
  $('compose-dance').onclick = () => attempt(() => dance([...composition], null, 'symbols'));
  $('compose-continue').onclick = () => attempt(() => dance([...composition], selectedPhrase(), 'symbols'));
  $('compose-clear').onclick = () => { composition.length = 0; showComposition_(); };

  // The opened recording's score, its phrases placed as the timeline's frames are.
  async function notate(source, clip) {
    const scoreStrip = $('score-strip');
    scoreStrip.innerHTML = '';
    seen.score = [];
    const score = await api('/api/notate', { body: { recording: source } }).catch((e) => {
      scoreStrip.textContent = `No score: ${e.message}`;
      return null;
    });
    if (!score) return;
    const seconds = clip.frames / clip.fps;
    for (const p of score.phrases) {
      const c = chip(p.symbol, () => add(p.symbol), `${(p.start / score.fps).toFixed(2)} s, confidence ` +
        `${p.confidence.toFixed(2)}; click to add it to the score`);
      c.style.left = `${(100 * p.start) / score.fps / seconds}%`;
      c.style.width = `${(100 * score.phrase_frames) / score.fps / seconds}%`;
      scoreStrip.appendChild(c);
      seen.score.push(p.symbol);
    }
    const copy = chip('use this score', () => { composition.length = 0; composition.push(...seen.score); showComposition_(); },
      'the recording\'s symbols into the score, to edit and dance');
    copy.classList.add('copy');
    scoreStrip.appendChild(copy);
  }

  return { notate, state: () => ({ ...seen, composition: [...composition] }), add };
}
