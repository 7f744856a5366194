// The studio in a real browser (Debian's chromium, driven by playwright-core):
// load the page the binary serves, open a recording, check that the 3D view
// draws a moving figure, generate continuations, check they appear, and keep
// one into a new session; the vocabulary panel (a briefly trained vocabulary):
// palette, score strip, a score written and danced, a phrase continued in a
// symbol's style. Then, with a partner model briefly trained on two
// salsa couples (issue 16): dance two partners for a recorded leader, check
// that leader and partner are drawn in their colours in one view on one
// clock, switch partners, and download one as BVH.
//   node studio.mjs CHOR MODEL DATA_DIR WEB_DIR CHROMIUM SALSA_DIR
// playwright-core is a dev dependency of the front end (WEB_DIR/node_modules).
import { spawn, spawnSync } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';

const [chor, model, data, web, browser, salsa] = process.argv.slice(2);
const { chromium } = createRequire(resolve(web, 'package.json'))('playwright-core');
const FLAGS = ['--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update',
  '--disable-sync', '--no-first-run', '--enable-unsafe-swiftshader'];

function fail(what) { throw new Error(what); }

// chor studio on a free port; resolves with its URL once it says it listens.
function startStudio(run, recordings, extra = []) {
  const server = spawn(chor, ['studio', '--model', run, '--data', work, '--data', recordings, '--port', '0', ...extra],
    { stdio: ['ignore', 'pipe', 'pipe'] });
  let output = '';
  const url = new Promise((resolve, reject) => {
    const look = (chunk) => {
      output += chunk;
      const m = output.match(/http:\/\/127\.0\.0\.1:\d+\//);
      if (m) resolve(m[0]);
    };
    server.stdout.on('data', look);
    server.stderr.on('data', look);
    server.on('exit', (code) => reject(new Error(`chor studio exited (${code}) before listening:\n${output}`)));
    setTimeout(() => reject(new Error(`chor studio did not start in 30 s:\n${output}`)), 30000);
  });
  return { server, url };
}

// Pixels of an element's screenshot, decoded by the browser itself:
// how many differ from the background, and the raw data.
async function pixels(page, selector) {
  const png = await page.locator(selector).first().screenshot();
  return page.evaluate(async (b64) => {
    const blob = await (await fetch(`data:image/png;base64,${b64}`)).blob();
    const image = await createImageBitmap(blob);
    const canvas = new OffscreenCanvas(image.width, image.height);
    const g = canvas.getContext('2d');
    g.drawImage(image, 0, 0);
    const d = g.getImageData(0, 0, image.width, image.height).data;
    // The background is the most common colour; drawn pixels are far from it.
    const counts = new Map();
    let background = 0, best = 0;
    for (let i = 0; i < d.length; i += 4) {
      const key = (d[i] << 16) | (d[i + 1] << 8) | d[i + 2];
      const n = (counts.get(key) || 0) + 1;
      counts.set(key, n);
      if (n > best) { best = n; background = i; }
    }
    let drawn = 0;
    for (let i = 0; i < d.length; i += 4)
      if (Math.abs(d[i] - d[background]) + Math.abs(d[i + 1] - d[background + 1]) + Math.abs(d[i + 2] - d[background + 2]) > 30) ++drawn;
    return { drawn, total: d.length / 4, width: image.width, height: image.height, data: Array.from(d) };
  }, png.toString('base64'));
}

// Figure pixels (saturated colours: the grid and background are grey) in the
// outermost rows and columns of a screenshot: a figure cut by the edge.
function figureOnBorder(shot) {
  let n = 0;
  const { width: w, height: h, data: d } = shot;
  for (let y = 0; y < h; ++y)
    for (let x = 0; x < w; ++x) {
      if (y > 1 && y < h - 2 && x > 1 && x < w - 2) continue;
      const i = 4 * (y * w + x);
      if (Math.max(d[i], d[i + 1], d[i + 2]) - Math.min(d[i], d[i + 1], d[i + 2]) > 60) ++n;
    }
  return n;
}

function changed(a, b) {
  let n = 0;
  for (let i = 0; i < Math.min(a.data.length, b.data.length); i += 4)
    if (Math.abs(a.data[i] - b.data[i]) + Math.abs(a.data[i + 1] - b.data[i + 1]) + Math.abs(a.data[i + 2] - b.data[i + 2]) > 30) ++n;
  return n;
}

// Pixels of a screenshot within 40 (summed over R, G, B) of each colour 0xRRGGBB.
function colourCounts(shot, colours) {
  const counts = colours.map(() => 0), d = shot.data;
  for (let i = 0; i < d.length; i += 4)
    colours.forEach((c, k) => {
      if (Math.abs(d[i] - (c >> 16)) + Math.abs(d[i + 1] - ((c >> 8) & 255)) + Math.abs(d[i + 2] - (c & 255)) < 40) ++counts[k];
    });
  return counts;
}

// A partner run in seconds: two salsa couples, 20 steps (real dance is not the point, the page is).
function trainPartner() {
  const map = join(scratch, 'pairs.json'), couples = join(scratch, 'couples'), run = join(scratch, 'partner');
  const pairs = [['01.bvh', '16.bvh'], ['02.bvh', '17.bvh']].map((p) => p.map((f) => join(salsa, f)));
  writeFileSync(map, JSON.stringify({ pairs }));
  const steps = [
    ['import', '--couples', '--pair-map', map, '--fps-in', '60', '--val-fraction', '0.5', '-q', '-o', couples],
    ['train', couples, '-o', run, '--partner', '--hidden', '16', '--layers', '1', '--steps', '20', '--val-every', '20', '-q']];
  for (const args of steps) {
    const r = spawnSync(chor, args, { encoding: 'utf8' });
    if (r.status !== 0) fail(`chor ${args[0]} failed (${r.status}):\n${r.stdout}${r.stderr}`);
  }
  return run;
}

// A movement vocabulary in seconds (issue 32): salsa 01, phrases of 0.5 s, 6 symbols.
function trainVocabulary() {
  const corpus = join(scratch, 'vocabulary-corpus'), run = join(scratch, 'vocabulary');
  const steps = [
    ['import', join(salsa, '01.bvh'), '--fps-in', '60', '-q', '-o', corpus],
    ['train', corpus, '-o', run, '--vocabulary', '--phrase-seconds', '0.5', '--latent', '4', '--encoder-hidden', '8',
      '--symbols', '6', '--hidden', '16', '--layers', '1', '--steps', '20', '--val-every', '20', '-q']];
  for (const args of steps) {
    const r = spawnSync(chor, args, { encoding: 'utf8' });
    if (r.status !== 0) fail(`chor ${args[0]} failed (${r.status}):\n${r.stdout}${r.stderr}`);
  }
  return run;
}

// The vocabulary panel on the opened recording (08.bvh, its first 3 s selected): the palette's
// thumbnails, the recording's score as chor notate writes it, a score written by clicking and
// dragging symbols and danced, and the selected phrase continued in a symbol's style.
async function checkVocabulary(page, errors) {
  const symbols = JSON.parse(readFileSync(join(vocabularyRun, 'vocabulary.json'), 'utf8')).symbols.map((s) => s.name);
  await page.locator('#files li', { hasText: '08.bvh' }).first().click();  // again: keeping opened the session
  await page.waitForFunction(() => /^\S*08\.bvh/.test(document.querySelector('#viewer-title').textContent), null,
    { timeout: 60000 });
  await page.waitForFunction((n) => window.chorStudio.vocabulary() && window.chorStudio.vocabulary().palette === n,
    symbols.length, { timeout: 30000 }).catch(() => fail('the vocabulary panel shows no palette'));
  const tiles = await page.locator('#palette .tile').count();
  const thumbnail = await pixels(page, '#palette .tile canvas');
  console.log(`palette: ${tiles} tiles for ${symbols.length} symbols; the first thumbnail ${thumbnail.drawn} of ${thumbnail.total} pixels drawn`);
  if (tiles !== symbols.length) fail('the palette does not hold every symbol');
  if (thumbnail.drawn < 20) fail('a palette thumbnail is blank');
  // The recording's score, as chor notate gives it.
  const notated = spawnSync(chor, ['notate', '--model', vocabularyRun, join(data, '08.bvh'), '-q', '-o', join(scratch, 's.json')],
    { encoding: 'utf8' });
  if (notated.status !== 0) fail(`chor notate failed: ${notated.stdout}${notated.stderr}`);
  const expected = JSON.parse(readFileSync(join(scratch, 's.json'), 'utf8')).phrases.map((p) => p.symbol);
  await page.waitForFunction((n) => window.chorStudio.vocabulary().score.length === n, expected.length, { timeout: 60000 })
    .catch(() => fail('the score strip does not show the recording\'s phrases'));
  const strip = (await page.evaluate(() => window.chorStudio.vocabulary().score));
  console.log(`score strip: ${strip.length} phrases, ${strip.slice(0, 8).join(' ')} ...`);
  if (strip.join(' ') !== expected.join(' ')) fail('the score strip is not the recording\'s score as chor notate writes it');
  // A score: two symbols clicked, a third dragged in.
  await page.locator('#palette .tile').nth(0).click();
  await page.locator('#palette .tile').nth(1).click();
  // Dragged: the drag events a browser sends, one DataTransfer from the tile's dragstart to the strip's drop.
  await page.evaluate(() => {
    const data = new DataTransfer();
    const tile = document.querySelectorAll('#palette .tile')[2], strip = document.querySelector('#compose-strip');
    tile.dispatchEvent(new DragEvent('dragstart', { dataTransfer: data, bubbles: true }));
    strip.dispatchEvent(new DragEvent('dragover', { dataTransfer: data, bubbles: true, cancelable: true }));
    strip.dispatchEvent(new DragEvent('drop', { dataTransfer: data, bubbles: true, cancelable: true }));
  });
  const written = (await page.evaluate(() => window.chorStudio.vocabulary().composition));
  console.log(`composition strip: ${written.join(' ')}`);
  if (written.join(' ') !== [symbols[0], symbols[1], symbols[2]].join(' ')) fail('clicking and dragging do not write the score');
  await page.click('#compose-dance');
  await page.waitForFunction(() => /of the score/.test(document.querySelector('#results-title').textContent)
    && document.querySelectorAll('#results .result').length === 2, null, { timeout: 120000 })
    .catch(async () => fail(`the score was not danced: ${await page.locator('#message').textContent()}; ` +
      `${await page.locator('#results-title').textContent()}; ${await page.locator('#results .result').count()} results`));
  await page.waitForTimeout(300);
  const danced = await pixels(page, '#results .result canvas');
  const phrase = JSON.parse(readFileSync(join(vocabularyRun, 'vocabulary.json'), 'utf8')).phrase_frames;
  const frames = await page.evaluate(() => window.chorStudio.resultFrames());
  console.log(`danced: ${await page.locator('#results-title').textContent()}; ${frames.join(', ')} frames; ${danced.drawn} pixels drawn`);
  if (frames.some((f) => f !== 3 * phrase)) fail(`a dance of 3 phrases is not ${3 * phrase} frames`);
  if (danced.drawn < 0.002 * danced.total) fail('the composition view is blank');
  // The selected phrase (3 s of 08.bvh at its 120 fps: 90 frames at the model's 30) continued by 4 phrases of a symbol.
  await page.locator('#palette .tile').nth(4).dblclick();
  await page.waitForFunction(() => /continuing/.test(document.querySelector('#results-title').textContent), null,
    { timeout: 120000 }).catch(async () => fail(`the phrase was not continued: ${await page.locator('#message').textContent()}`));
  const continued = await page.evaluate(() => window.chorStudio.resultFrames());
  console.log(`continued: ${await page.locator('#results-title').textContent()}; ${continued.join(', ')} frames`);
  if (continued.some((f) => f !== 90 + 4 * phrase)) fail(`the continuation is not the phrase and 4 phrases of the symbol`);
  if (errors.length) fail(`the page threw: ${errors.join('; ')}`);
}

// The duet: a studio on the partner run, two partners for salsa 03's first
// three seconds, both dancers drawn in their colours, one clock, switching.
async function checkDuet(page, errors) {
  const started = startStudio(trainPartner(), salsa);
  duetServer = started.server;  // stopped at the end, whatever happens here
  await page.goto(await started.url);
  await page.waitForFunction(() => /partner model/.test(document.querySelector('#model-line').textContent), null, { timeout: 60000 });
  const entry = page.locator('#files li', { hasText: '03.bvh' }).first();
  await entry.waitFor({ timeout: 120000 });
  await entry.click();
  await page.waitForFunction(() => /03\.bvh/.test(document.querySelector('#viewer-title').textContent), null, { timeout: 120000 });
  const button = await page.locator('#generate').textContent();
  if (!/partners/i.test(button)) fail(`the generate button does not say it dances partners: ${button}`);
  await page.fill('#variations', '2');
  if (await page.locator('#reach-label').isHidden()) fail('a partner model shows no Reach setting');
  const reach = await page.getAttribute('#reach', 'placeholder');
  if (!/the model's, \d+\.\d\d/.test(reach)) fail(`the Reach setting does not say the model's own: ${reach}`);
  await page.fill('#reach', '1.5');
  if (await page.locator('#hold-hands-label').isHidden()) fail('a partner model shows no Hold hands switch');
  await page.uncheck('#hold-hands');
  const [sent] = await Promise.all([
    page.waitForRequest((r) => r.url().endsWith('/api/generate') && r.method() === 'POST'), page.click('#generate')]);
  console.log(`partners asked reach_m ${JSON.parse(sent.postData()).reach_m} (placeholder: ${reach})`);
  if (JSON.parse(sent.postData()).reach_m !== 1.5) fail(`the request does not carry the reach: ${sent.postData()}`);
  if (JSON.parse(sent.postData()).hold_hands !== false) fail(`the request does not carry hold hands off: ${sent.postData()}`);
  await page.locator('#results .result.duet canvas').waitFor({ timeout: 180000 });
  if ((await page.locator('#play').textContent()).includes('▶')) await page.locator('#play').click();
  const duet = async () => (await page.evaluate(() => window.chorStudio.duet()))[0];
  const before = await duet();
  console.log(`duet: ${JSON.stringify(before)}`);
  if (before.figures.length !== 3) fail(`the duet view has ${before.figures.length} figures, not the leader and 2 partners`);
  if (new Set(before.figures.map((f) => f.frames)).size !== 1) fail('the partners are not as long as the leader');
  if (before.figures.map((f) => f.visible).join() !== 'true,true,false') fail('partner 1 alone is not shown beside the leader');
  // Colours: COLORS[0] the leader, COLORS[1] and COLORS[2] the partners (app.js).
  const colours = [0x7fd1ff, 0xffb36b, 0x9be38a];
  await page.waitForFunction((f) => window.chorStudio.duet()[0].frame !== f, before.frame, { timeout: 30000 })
    .catch(() => fail('the duet does not play'));
  // Paused on two frames a second and a half apart (the scrubber pauses; the
  // viewer shows 03.bvh at 60 fps, the duet is at 30): the figures move. Set
  // frames, not a wait, so a slow page cannot show one frame twice.
  const at = async (viewerFrame) => {
    await page.locator('#scrub').evaluate((el, f) => { el.value = f; el.dispatchEvent(new Event('input')); }, viewerFrame);
    await page.waitForTimeout(300);
    return { shot: await pixels(page, '#results .result.duet canvas'), frame: (await duet()).frame };
  };
  const first = await at(30), second = await at(120);
  const [leader, one, two] = colourCounts(first.shot, colours);
  console.log(`duet view: leader ${leader}, partner 1 ${one}, partner 2 ${two} pixels; frame ${first.frame} -> ${second.frame}, ${changed(first.shot, second.shot)} pixels changed`);
  if (leader < 30 || one < 30) fail('the leader and partner 1 are not both drawn in their colours');
  if (two > 5) fail('partner 2 is drawn while partner 1 alone is shown');
  if (first.frame !== 15 || second.frame !== 60) fail(`the scrubber put the duet at frames ${first.frame} and ${second.frame}, not 15 and 60`);
  if (changed(first.shot, second.shot) < 50) fail('the duet\'s figures do not move between frames');
  await page.locator('#play').click();  // playing again, as the checks below expect
  await page.locator('#results .result.duet button', { hasText: 'partner 2' }).click();
  await page.waitForTimeout(300);
  const switched = colourCounts(await pixels(page, '#results .result.duet canvas'), colours);
  console.log(`partner 2 shown: leader ${switched[0]}, partner 1 ${switched[1]}, partner 2 ${switched[2]} pixels`);
  if (switched[0] < 30 || switched[2] < 30 || switched[1] > 5) fail('switching to partner 2 does not show it alone beside the leader');
  // All of them, paused past the start (the partners' first second is the same frames, one over the other)
  // by the scrubber: waiting for a frame and then pausing could wrap round to the start on a busy machine.
  await page.locator('#results .result.duet button', { hasText: 'all' }).click();
  const shown = await at(120);
  const all = colourCounts(shown.shot, colours);
  console.log(`all shown at frame ${shown.frame}: leader ${all[0]}, partner 1 ${all[1]}, partner 2 ${all[2]} pixels`);
  if (all.some((n) => n < 30)) fail(`showing all does not draw the leader and both partners: ${all}`);
  await page.locator('#play').click();
  if ((await duet()).figures.some((f) => !f.visible)) fail('showing all hides a figure');
  await page.locator('#results .result.duet button', { hasText: 'partner 2' }).click();
  const [download] = await Promise.all([page.waitForEvent('download', { timeout: 60000 }),
    page.locator('#results .result.duet button', { hasText: 'Download BVH' }).click()]);
  console.log(`downloaded ${download.suggestedFilename()}`);
  if (download.suggestedFilename() !== '03-partner2.bvh') fail(`the download is ${download.suggestedFilename()}, not partner 2's BVH`);
  if (errors.length) fail(`the page threw: ${errors.join('; ')}`);
}

// The Live panel (issue 31): shadow mode started from the page on a free port, a salsa dancer replayed to it,
// the dancer and the model drawn in their colours as the frames come, then stopped from the page, with its stats.
async function checkLive(page, errors) {
  await page.selectOption('#live-mode', 'shadow');
  await page.fill('#live-listen', '127.0.0.1:0');
  const [sent] = await Promise.all([
    page.waitForRequest((r) => r.url().endsWith('/api/live') && r.method() === 'POST'), page.click('#live-start')]);
  if (JSON.parse(sent.postData()).mode !== 'shadow') fail(`the Live request does not carry the mode: ${sent.postData()}`);
  await page.waitForFunction(() => window.chorStudio.live() && window.chorStudio.live().port > 0, null, { timeout: 30000 });
  const { port } = await page.evaluate(() => window.chorStudio.live());
  const replay = spawn(chor, ['replay', `${join(salsa, '02.bvh')}:0-300`, '--fps-in', '60', '--osc', `127.0.0.1:${port}`, '-q'],
    { stdio: 'ignore' });
  const replayed = new Promise((r) => replay.on('exit', r));
  await page.waitForFunction(() => { const l = window.chorStudio.live(); return l.dancer && l.streams === 1 && l.events > 60; },
    null, { timeout: 60000 }).catch(() => fail(`the Live panel drew no dancer and model: ${JSON.stringify(0)}`));
  await page.waitForTimeout(200);
  const [dancer, model] = colourCounts(await pixels(page, '#live-view canvas'), [0x7fd1ff, 0xffb36b]);
  console.log(`live view: dancer ${dancer}, model ${model} pixels; ${JSON.stringify(await page.evaluate(() => window.chorStudio.live()))}`);
  if (dancer < 30 || model < 30) fail('the Live view does not draw the dancer and the model in their colours');
  await replayed;
  await page.click('#live-stop');
  await page.waitForFunction(() => /answered/.test(document.querySelector('#live-line').textContent), null, { timeout: 30000 });
  const { report } = await page.evaluate(() => window.chorStudio.live());
  console.log(`live stopped: ${await page.locator('#live-line').textContent()}`);
  if (report.frames_in !== 300 || report.frames_out < 300 - 62) fail(`the stats do not count the dancer: ${JSON.stringify(report)}`);
  if (errors.length) fail(`the page threw: ${errors.join('; ')}`);
}

const scratch = mkdtempSync(join(tmpdir(), 'chor-browser-'));
const work = join(scratch, 'work'), profile = join(scratch, 'profile');  // a fresh user-data dir
mkdirSync(work);
const vocabularyRun = trainVocabulary();
const { server, url } = startStudio(model, data, ['--vocabulary', vocabularyRun]);
let context, duetServer;
try {
  const address = await url;
  context = await chromium.launchPersistentContext(profile, { executablePath: browser, headless: true, args: FLAGS });
  const page = context.pages()[0] || await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(address);
  // Open the recording; the page starts playing it.
  const entry = page.locator('#files li', { hasText: '08.bvh' }).first();
  await entry.waitFor({ timeout: 120000 });
  await entry.click();
  await page.waitForFunction(() => !document.querySelector('#viewer-title').textContent.startsWith('Open'), null, { timeout: 120000 });
  await page.locator('#viewer canvas').waitFor({ timeout: 120000 });
  const title = await page.locator('#viewer-title').textContent();
  console.log(`viewer title: ${title}`);
  if (!/ at \d+(\.\d{1,2})? fps$/.test(title)) fail(`the frame rate is not shown rounded: ${title}`);
  if ((await page.locator('#play').textContent()).includes('▶')) await page.locator('#play').click();
  await page.waitForTimeout(300);
  const first = await pixels(page, '#viewer canvas');
  await page.waitForTimeout(700);
  const second = await pixels(page, '#viewer canvas');
  console.log(`viewer: ${first.drawn} of ${first.total} pixels drawn; ${changed(first, second)} changed in 0.7 s`);
  if (first.drawn < 0.002 * first.total) fail('the 3D view is blank');
  if (changed(first, second) < 50) fail('the figure does not move between frames');

  // Generate two short continuations of the picked phrase, the feet left free.
  await page.fill('#frames', '30');
  await page.fill('#variations', '2');
  if (!(await page.isChecked('#rigid')) || !(await page.isChecked('#plant-feet'))) fail('rigid body and planted feet are not on by default');
  await page.uncheck('#plant-feet');
  if (!(await page.locator('#reach-label').isHidden())) fail('a solo model shows the partner Reach setting');
  if (!(await page.locator('#hold-hands-label').isHidden())) fail('a solo model shows the partner Hold hands switch');
  const [sent] = await Promise.all([
    page.waitForRequest((r) => r.url().endsWith('/api/generate') && r.method() === 'POST'), page.click('#generate')]);
  const asked = JSON.parse(sent.postData());
  console.log(`generate asked rigid ${asked.rigid}, plant_feet ${asked.plant_feet}`);
  if (asked.rigid !== true || asked.plant_feet !== false) fail(`the request does not carry the toggles: ${sent.postData()}`);
  await page.waitForFunction(() => document.querySelectorAll('#results .result').length === 2, null, { timeout: 180000 });
  const shown = await page.locator('#results .result').count();
  const caption = await page.locator('#results .result').first().textContent();
  console.log(`results: ${shown} variations shown ("${caption.trim()}")`);
  if (!/variation 1/.test(caption)) fail(`the first result is not labelled: ${caption}`);
  await page.waitForTimeout(300);
  const result = await pixels(page, '#results .result canvas');
  console.log(`result view: ${result.drawn} of ${result.total} pixels drawn`);
  if (result.drawn < 0.002 * result.total) fail('the continuation view is blank');
  // Every result's figure, in every frame, inside its canvas; none cut by an edge now.
  const extents = await page.evaluate(() => window.chorStudio.resultExtents());
  console.log(`result extents (1 = the canvas edge): ${extents.map((e) => `${e.x.toFixed(2)} x ${e.y.toFixed(2)}`).join(', ')}`);
  if (extents.length !== 2 || extents.some((e) => !(e.x < 0.98 && e.y < 0.98))) fail('a result figure leaves its canvas');
  for (let i = 0; i < 2; ++i) {
    const border = figureOnBorder(await pixels(page, `#results .result:nth-child(${i + 1}) canvas`));
    if (border > 0) fail(`result ${i + 1}: ${border} figure pixels on the canvas's border rows`);
  }
  // Follow the dancer: the views stay drawn, the figure still on them.
  await page.check('#follow');
  await page.waitForTimeout(500);
  const followed = await pixels(page, '#viewer canvas');
  console.log(`following: ${followed.drawn} of ${followed.total} pixels drawn`);
  if (followed.drawn < 0.002 * followed.total) fail('the view is blank while following the dancer');
  await page.uncheck('#follow');
  // Keep variation 2: a new session whose parts are the phrase (A1) and the kept B1.
  await page.locator('#results .result button', { hasText: 'Keep' }).nth(1).click();
  await page.waitForFunction(() => !document.querySelector('#session-open').hidden
    && document.querySelectorAll('#parts li').length === 2, null, { timeout: 180000 });
  const parts = await page.locator('#parts').textContent();
  console.log(`session: ${parts.replace(/\s+/g, ' ').trim()}`);
  if (!/A1/.test(parts) || !/B1/.test(parts)) fail(`the session's parts are not A1 and B1: ${parts}`);
  if (errors.length) fail(`the page threw: ${errors.join('; ')}`);

  await checkVocabulary(page, errors);
  await checkLive(page, errors);
  await checkDuet(page, errors);
  if (process.env.CHOR_BROWSER_SCREENSHOT) await page.screenshot({ path: process.env.CHOR_BROWSER_SCREENSHOT, fullPage: true });
  if (errors.length) fail(`the page threw: ${errors.join('; ')}`);
  console.log('browser test passed');
} catch (e) {
  console.error(`browser test failed: ${e.message}`);
  process.exitCode = 1;
} finally {
  if (context) await context.close();
  server.kill('SIGINT');
  if (duetServer) duetServer.kill('SIGINT');
  rmSync(scratch, { recursive: true, force: true });
}
