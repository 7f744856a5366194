// The studio's Live panel: chor live's work started and stopped from the
// page (POST and DELETE /api/live), and the dancer it hears and the model's
// answer drawn as they happen, from the server's events (/api/live/events).
import { COLORS, View } from './view.js';

const $ = (id) => document.getElementById(id);
const DANCER_COLOR = COLORS[0];

// A one-frame clip on the model's skeleton whose positions the events overwrite.
function liveClip(skeleton) {
  return { fps: 30, frames: 1, skeleton, positions: new Float32Array(skeleton.joints.length * 3) };
}

export function setupLive({ api, attempt, say, status }) {
  const partner = Boolean(status.model && status.model.kind === 'partner');
  const modes = partner ? [['partner', 'partner: answers its leader']]
    : [['respond', 'respond: continues your phrase when you pause'], ['shadow', 'shadow: dances beside you']];
  $('live-mode').innerHTML = modes.map(([v, text]) => `<option value="${v}">${text}</option>`).join('');
  $('live-start').disabled = !status.model;
  let view = null, source = null, dancer = null, models = [], framed = false;
  const seen = { events: 0, dancer: false, streams: 0, running: false, port: null, report: null };

  function line(text) { $('live-line').textContent = text; }

  // The view holds the dancer and K model figures (made again when K changes).
  function figures(skeleton, streams) {
    models = Array.from({ length: streams }, () => liveClip(skeleton));
    view.load(dancer, DANCER_COLOR, models.map((clip, k) => ({ clip, color: COLORS[(k + 1) % COLORS.length] })));
    seen.streams = streams;
    framed = false;
  }

  function onEvent(event, skeleton) {
    ++seen.events;
    if (event.dancer) dancer.positions.set(event.dancer), seen.dancer = true;
    if (event.model.length && event.model.length !== models.length) figures(skeleton, event.model.length);
    event.model.forEach((frame, k) => models[k].positions.set(frame));
    if (!framed && event.dancer) {  // around where the dancer stands, room to move
      const root = skeleton.parents.indexOf(-1) * 3;
      view.frameAround(event.dancer[root], 1, event.dancer[root + 2], 2.2);
      framed = true;
    }
    view.show(0);
    line(`port ${seen.port}: ${event.frames_in} frames in, ${event.frames_sent} sent`);
    if (!event.running) attempt(finish);
  }

  async function begin() {
    const body = { listen: $('live-listen').value.trim(), mode: $('live-mode').value, input: $('live-input').value };
    if ($('live-osc').value.trim()) body.osc = $('live-osc').value.trim();
    const answer = await attempt(() => api('/api/live', { body }));
    if (!answer) return;
    const info = answer.live, skeleton = info.skeleton;
    Object.assign(seen, { events: 0, dancer: false, running: true, port: info.port, report: null });
    $('live-box').hidden = false;
    if (!view) view = new View($('live-view'));
    dancer = liveClip(skeleton);
    figures(skeleton, 0);
    $('live-start').disabled = true;
    $('live-stop').disabled = false;
    line(`listening on port ${info.port} (${info.mode}): waiting for a dancer`);
    say(`live: ${info.mode} on port ${info.port}`);
    source = new EventSource('/api/live/events');
    source.onmessage = (m) => onEvent(JSON.parse(m.data), skeleton);
  }

  // Stops the work if it still runs, and says what it did.
  async function finish() {
    if (source) source.close();
    source = null;
    const answer = seen.running ? await api('/api/live', { method: 'DELETE' }).catch(() => api('/api/live')) : await api('/api/live');
    seen.running = false;
    const info = answer.live, r = info.report;
    seen.report = r;
    $('live-start').disabled = !status.model;
    $('live-stop').disabled = true;
    if (info.error) line(`stopped: ${info.error}`);
    else if (r) line(`${r.frames_in} frames in, ${r.frames_out} answered, ${r.frames_own} danced on its own; `
      + `latency p99 ${r.latency_ms.p99 === null ? '-' : `${r.latency_ms.p99.toFixed(2)} ms`}`);
  }

  $('live-start').onclick = begin;
  $('live-stop').onclick = () => attempt(finish);
  return {
    render() { if (view && !$('live-box').hidden) view.render(); },
    state: () => ({ ...seen }),
  };
}
