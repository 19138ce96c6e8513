// The browser view in a real browser: headless Chromium (Debian's
// /usr/bin/chromium) driven by playwright-core, against web_test_server
// (a WebView fed by Codman's motion, logging every sample it publishes,
// steered from here through its standard input).
//
//   node browser_test.mjs --server PATH --node-modules DIR --chromium PATH --artifacts DIR
//
// Checks that the page loads with no error and nothing from outside, the
// 3D canvas renders (pixels of the frame axes in a screenshot), the page
// receives every sample of the live stream and keeps drawing, the numbers
// shown change as the arm moves and match the samples the server logged,
// the next frame after a sample (or a burst of them) shows the newest
// one, the 3D arm points where the sample says, the elbow's path takes
// every sample (not one a frame), the plots' y ticks are at -90, 0, 90
// and 180 deg, no text label in the 3D view is cut off, and that the
// banner says STALE when samples stop, stays STALE (not DISCONNECTED)
// while heartbeats come, says DISCONNECTED when the server dies, and
// clears when a server is back. Nothing here waits a fixed time or
// samples a moving signal in a time window: the server is paused and
// stepped to chosen poses, and every wait is for a state of the page
// (with a deadline that only bounds a failure). Mirror reports (`swingspin
// mirror --web`) show the model as the arm, the student as a ghost and the
// tracking error in its own plot; a readout sample after them shows as
// before. Screenshots go to the
// artifacts folder (paths printed). Missing prerequisites fail the test
// with what to install; nothing is skipped.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import { createRequire } from 'node:module';
import os from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';

import { SILENT_AFTER_MS } from '../../apps/web/page/stream.js';

const t0 = Date.now();
const elapsed = () => `${((Date.now() - t0) / 1000).toFixed(1)} s`;
let checks = 0;
function ok(what) {
  checks += 1;
  console.log(`ok   ${what} (${elapsed()})`);
}
class Failure extends Error {}
function check(condition, what) {
  if (!condition) throw new Failure(what);
}

function parseArgs(argv) {
  const out = {};
  for (let i = 0; i < argv.length; i += 2) {
    if (!argv[i].startsWith('--') || i + 1 >= argv.length) throw new Failure(`bad arguments: ${argv.join(' ')}`);
    out[argv[i].slice(2)] = argv[i + 1];
  }
  for (const key of ['server', 'node-modules', 'chromium', 'artifacts']) {
    if (!out[key]) throw new Failure(`missing --${key}`);
  }
  return out;
}

// Chromium as docs/HARDWARE.md says it runs here (root, no network), with
// WebGL on SwiftShader (software) asked for explicitly rather than left to
// a fallback that newer Chromium versions drop.
const CHROMIUM_FLAGS = [
  '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
];

// --- a PNG decoder (ISO/IEC 15948: 8-bit RGB or RGBA, not interlaced) ---
function decodePng(buffer) {
  check(buffer.subarray(0, 8).equals(Buffer.from([137, 80, 78, 71, 13, 10, 26, 10])), 'screenshot is a PNG');
  let pos = 8;
  let width = 0; let height = 0; let colorType = 0; let bitDepth = 0; let interlace = 0;
  const idat = [];
  while (pos < buffer.length) {
    const length = buffer.readUInt32BE(pos);
    const type = buffer.toString('latin1', pos + 4, pos + 8);
    const data = buffer.subarray(pos + 8, pos + 8 + length);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0); height = data.readUInt32BE(4);
      bitDepth = data[8]; colorType = data[9]; interlace = data[12];
    } else if (type === 'IDAT') {
      idat.push(data);
    } else if (type === 'IEND') {
      break;
    }
    pos += 12 + length;
  }
  check(bitDepth === 8 && (colorType === 2 || colorType === 6) && interlace === 0,
    `screenshot PNG is 8-bit RGB(A) (got depth ${bitDepth}, colour type ${colorType})`);
  const channels = colorType === 6 ? 4 : 3;
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const pixels = Buffer.alloc(width * height * 4);
  let prev = Buffer.alloc(stride);
  for (let y = 0; y < height; y += 1) {
    const filter = raw[y * (stride + 1)];
    const line = Buffer.from(raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1)));
    for (let x = 0; x < stride; x += 1) {
      const a = x >= channels ? line[x - channels] : 0;
      const b = prev[x];
      const c = x >= channels ? prev[x - channels] : 0;
      let add = 0;
      if (filter === 1) add = a;
      else if (filter === 2) add = b;
      else if (filter === 3) add = (a + b) >> 1;
      else if (filter === 4) {
        const p = a + b - c;
        const pa = Math.abs(p - a); const pb = Math.abs(p - b); const pc = Math.abs(p - c);
        add = pa <= pb && pa <= pc ? a : (pb <= pc ? b : c);
      }
      line[x] = (line[x] + add) & 0xff;
    }
    for (let x = 0; x < width; x += 1) {
      pixels[(y * width + x) * 4] = line[x * channels];
      pixels[(y * width + x) * 4 + 1] = line[x * channels + 1];
      pixels[(y * width + x) * 4 + 2] = line[x * channels + 2];
      pixels[(y * width + x) * 4 + 3] = channels === 4 ? line[x * channels + 3] : 255;
    }
    prev = line;
  }
  return { width, height, pixels };
}

// Pixels by kind: how much is not the background (#020617), and how many
// are clearly the X (red), Y (green), Z (blue) axes, the yellow path or the
// cyan ghost.
function pixelCensus({ width, height, pixels }) {
  const census = { total: width * height, drawn: 0, red: 0, green: 0, blue: 0, yellow: 0, cyan: 0 };
  for (let i = 0; i < pixels.length; i += 4) {
    const r = pixels[i]; const g = pixels[i + 1]; const b = pixels[i + 2];
    if (Math.abs(r - 2) + Math.abs(g - 6) + Math.abs(b - 23) > 24) census.drawn += 1;
    if (r > 170 && g < 130 && b < 130) census.red += 1;
    if (g > 150 && r < 130 && b < 150) census.green += 1;
    if (b > 170 && r < 130 && g < 190 && b - r > 80) census.blue += 1;
    if (r > 180 && g > 160 && b < 90) census.yellow += 1;
    // The mirror's ghost arm (scene.js GHOST_COLOR, a cyan wireframe at
    // 0.8 opacity): not the blue Z axis (far bluer than green).
    if (r < 120 && g > 150 && b > 170 && Math.abs(g - b) < 45 && g - r > 60) census.cyan += 1;
  }
  return census;
}

function differingPixels(a, b) {
  let n = 0;
  for (let i = 0; i < a.pixels.length; i += 4) {
    if (Math.abs(a.pixels[i] - b.pixels[i]) + Math.abs(a.pixels[i + 1] - b.pixels[i + 1]) +
        Math.abs(a.pixels[i + 2] - b.pixels[i + 2]) > 30) n += 1;
  }
  return n;
}

// --- the test server ---------------------------------------------------
// web_test_server with its URL, its commands (one answer line each, in
// order: web_test_server.cpp) and its exit.
function startServer(binary, args) {
  const child = spawn(binary, args, { stdio: ['pipe', 'pipe', 'pipe'] });
  child.stdin.on('error', () => {});  // written to after it was killed: nothing to do
  let stderr = '';
  child.stderr.on('data', (d) => { stderr += d; });
  const waiting = [];
  let exited = null;
  let resolveUrl;
  let rejectUrl;
  const url = new Promise((resolve, reject) => { resolveUrl = resolve; rejectUrl = reject; });
  url.catch(() => {});
  const timer = setTimeout(() => rejectUrl(new Failure(`web_test_server printed no URL in 20 s (stderr: ${stderr})`)), 20000);
  let out = '';
  child.stdout.on('data', (d) => {
    out += d;
    for (let eol = out.indexOf('\n'); eol >= 0; eol = out.indexOf('\n')) {
      const line = out.slice(0, eol);
      out = out.slice(eol + 1);
      const m = line.match(/^web_test_server: serving (http:\/\/\S+)/);
      if (m) {
        clearTimeout(timer);
        resolveUrl(m[1]);
      } else if (waiting.length) {
        waiting.shift().resolve(line);
      } else {
        console.log(`     web_test_server said, unasked: ${line}`);
      }
    }
  });
  child.on('exit', (code, signal) => {
    exited = `exited (${code ?? signal}): ${stderr}`;
    clearTimeout(timer);
    rejectUrl(new Failure(`web_test_server ${exited}`));
    while (waiting.length) waiting.shift().reject(new Failure(`web_test_server ${exited}`));
  });
  // Sends a command; resolves with its answer {word, t_s, count}.
  async function command(text) {
    if (exited) throw new Failure(`web_test_server ${exited}`);
    const answer = new Promise((resolve, reject) => waiting.push({ resolve, reject }));
    child.stdin.write(`${text}\n`);
    let deadline;
    const line = await Promise.race([answer, new Promise((_, reject) => {
      deadline = setTimeout(() => reject(new Failure(`web_test_server did not answer '${text.slice(0, 60)}' in 20 s`)), 20000);
    })]).finally(() => clearTimeout(deadline));
    const [word, t, count] = line.split(' ');
    check(!line.startsWith('error') && word !== undefined, `web_test_server: ${line}`);
    return { word, t_s: Number(t), count: Number(count) };
  }
  return { child, url, command };
}

function readLog(file) {
  const byTime = new Map();
  for (const line of fs.readFileSync(file, 'utf8').split('\n')) {
    if (!line) continue;
    const s = JSON.parse(line);
    byTime.set(s.t_s, s);
  }
  return byTime;
}

const MINUS = '\u2212';
const shownNumber = (text) => (text === '—' ? null : Number(text.replace(MINUS, '-')));
// Deadlines: how long a wait may take before it counts as a failure (on a
// loaded machine a state may take seconds to come; it is never slept for).
const WAIT = { timeout: 30000 };
const WAIT_POLLING = { timeout: 30000, polling: 50 };

// What the page shows, read in one go (between two frames).
function readShown() {
  const text = (id) => document.getElementById(id).textContent;
  return {
    plane: text('isb-plane'), elevation: text('isb-elevation'), axial: text('isb-axial'),
    swing: text('swing'), spin: text('spin'),
    sample: swingspinView.shown, latest: swingspinView.latest, elbow: swingspinView.elbowPosition(),
  };
}

// Once the page has received the sample at t_s (and nothing newer comes:
// the server is paused), the next frame it draws must show it.
async function shownAfterNextFrame(page, t_s) {
  await page.waitForFunction((t) => swingspinView.latest?.t_s === t, t_s, WAIT_POLLING);
  const frames = await page.evaluate(() => swingspinView.framesRendered);
  await page.waitForFunction((f) => swingspinView.framesRendered > f, frames, WAIT_POLLING);
  return page.evaluate(readShown);
}

// The numbers and the 3D elbow of one reading against the logged sample.
function checkReading(r, logged) {
  const s = r.sample;
  const fromLog = logged.get(s.t_s);
  check(fromLog !== undefined, `the sample shown (t_s ${s.t_s}) is one the server published`);
  check(JSON.stringify(fromLog) === JSON.stringify(s) ||
    JSON.stringify(Object.entries(fromLog).sort()) === JSON.stringify(Object.entries(s).sort()),
    `the sample shown at t_s ${s.t_s} equals the server's`);
  const pairs = [
    ['plane', s.isb.plane_deg], ['elevation', s.isb.elevation_deg], ['axial', s.isb.axial_deg],
    ['swing', s.swing_spin.swing_deg], ['spin', s.swing_spin.spin_defined ? s.swing_spin.spin_deg : null],
  ];
  for (const [name, value] of pairs) {
    const shown = shownNumber(r[name]);
    if (value === null) {
      check(shown === null, `${name} shows a dash when undefined`);
    } else {
      check(Math.abs(shown - value) <= 0.05 + 1e-9, `${name} shows ${r[name]} for ${value} (t_s ${s.t_s})`);
    }
  }
  // The 3D arm: the elbow at -(the long axis), one unit from the shoulder.
  const y = s.humerus_axes_thorax.y;
  const err = Math.hypot(r.elbow[0] + y[0], r.elbow[1] + y[1], r.elbow[2] + y[2]);
  check(err < 1e-5, `the 3D elbow is at -y of the sample (off by ${err})`);
}

async function main() {
  const args = parseArgs(process.argv.slice(2));
  if (!fs.existsSync(args.chromium)) {
    throw new Failure(`${args.chromium} not found: install Debian's chromium package ` +
      '(apt-get install chromium; tools/setup installs it)');
  }
  const playwrightDir = path.join(args['node-modules'], 'playwright-core');
  if (!fs.existsSync(path.join(playwrightDir, 'package.json'))) {
    throw new Failure(`${playwrightDir} not found: install the page's npm packages from the lock file ` +
      `with: npm ci --prefix ${path.dirname(args['node-modules'])}`);
  }
  check(fs.existsSync(args.server), `${args.server} not found (build web_test_server)`);
  const require = createRequire(path.join(args['node-modules'], '..', 'package.json'));
  const { chromium } = require('playwright-core');

  fs.mkdirSync(args.artifacts, { recursive: true });
  const logFile = path.join(args.artifacts, 'samples.jsonl');
  const userData = fs.mkdtempSync(path.join(os.tmpdir(), 'swingspin-web-chromium-'));
  const servers = [];
  let context = null;
  try {
    let server = startServer(args.server, ['--port', '0', '--rate', '60', '--log', logFile]);
    servers.push(server.child);
    const url = await server.url;
    const origin = new URL(url).origin;
    ok(`web_test_server serving ${url}`);

    context = await chromium.launchPersistentContext(userData, {
      executablePath: args.chromium, headless: true, args: CHROMIUM_FLAGS,
      viewport: { width: 1600, height: 1000 },
    });
    const page = context.pages()[0] ?? await context.newPage();
    page.setDefaultTimeout(WAIT.timeout);
    const problems = [];
    const foreign = [];
    let serverDown = false;
    page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
    page.on('console', (m) => {
      if (m.type() !== 'error') return;
      // The stream's connection refused while the server is down is expected.
      if (serverDown && /ERR_CONNECTION_REFUSED|events/.test(m.text() + JSON.stringify(m.location()))) return;
      problems.push(`console error: ${m.text()}`);
    });
    page.on('request', (r) => { if (!r.url().startsWith(origin)) foreign.push(r.url()); });
    let reopened = 0;
    page.on('requestfailed', (r) => {
      if (serverDown && r.url().endsWith('/events')) return;
      // The page closed its own stream to open a new one (it does when it
      // has heard nothing for SILENT_AFTER_MS, which a loaded machine can
      // make it think): by design, not an error.
      if (r.url().endsWith('/events') && r.failure()?.errorText === 'net::ERR_ABORTED') {
        reopened += 1;
        return;
      }
      problems.push(`request failed: ${r.url()} ${r.failure()?.errorText}`);
    });
    page.on('response', (r) => { if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`); });

    await page.goto(url, { waitUntil: 'load' });
    const renderer = await page.evaluate(() => {
      const gl = document.createElement('canvas').getContext('webgl2');
      const ext = gl && gl.getExtension('WEBGL_debug_renderer_info');
      return gl ? (ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER)) : 'no WebGL2';
    });
    console.log(`     WebGL renderer: ${renderer}; ${await context.browser()?.version() ?? 'chromium'}`);
    // The state and the banner's word, read together: the banner follows the state.
    await page.waitForFunction(() => swingspinView.state === 'live' &&
      document.getElementById('status-word').textContent === 'LIVE' &&
      swingspinView.samplesReceived >= 30, null, WAIT);
    ok('page loaded, stream connected, banner LIVE');

    // The live stream at 60 Hz: every sample the server published between
    // two readings reached the page (none lost, none twice), and frames go
    // on being drawn. The rates are measured for the record only: software
    // WebGL on a shared machine draws what it can.
    const counters = () => ({ s: swingspinView.samplesReceived, f: swingspinView.framesRendered,
      t: performance.now(), latest: swingspinView.latest.t_s });
    const before = await page.evaluate(counters);
    await page.waitForFunction((b) => swingspinView.samplesReceived >= b.s + 60 &&
      swingspinView.framesRendered >= b.f + 10, before, WAIT);
    const after = await page.evaluate(counters);
    const published = [...readLog(logFile).keys()].filter((t) => t > before.latest && t <= after.latest).length;
    const received = after.s - before.s;
    const dt = (after.t - before.t) / 1000;
    console.log(`     samples ${(received / dt).toFixed(1)}/s, frames ${((after.f - before.f) / dt).toFixed(1)}/s ` +
      `over ${dt.toFixed(2)} s (for the record)`);
    check(received === published,
      `the page received every sample published between two readings (${received} received, ${published} published)`);
    ok(`receives every sample of the live stream (${received} of ${published}) and keeps drawing`);

    // The canvas, from a screenshot: drawn, with the three axis colours.
    const shot1 = decodePng(await page.locator('#scene').screenshot());
    const census = pixelCensus(shot1);
    console.log(`     canvas ${shot1.width}x${shot1.height}: drawn ${(100 * census.drawn / census.total).toFixed(1)}%, ` +
      `red ${census.red}, green ${census.green}, blue ${census.blue}, yellow ${census.yellow}`);
    check(census.drawn > 0.03 * census.total, '3D canvas is not blank');
    check(census.red > 50 && census.green > 50 && census.blue > 50, 'X, Y and Z axes are drawn in red, green and blue');
    ok('3D canvas rendered with the frame axes');
    const livePng = path.join(args.artifacts, 'browser_view.png');
    await page.screenshot({ path: livePng, fullPage: true });
    console.log(`     screenshot: ${livePng}`);

    // From here the server is paused and publishes the poses asked for.
    const paused = await server.command('pause');
    await page.waitForFunction((t) => swingspinView.latest?.t_s === t, paused.t_s, WAIT_POLLING);
    let cycle = (Math.floor(paused.t_s / 8) + 1) * 8;  // the start of the next Codman cycle

    // The numbers shown follow the motion and match the stream: one pose
    // from each phase of the cycle (raising, round to the side, lowering,
    // the spin back), each read in the frame after it arrived.
    const readings = [];
    for (const phase of [0.6, 1.2, 2.0, 3.0, 4.5, 5.2, 6.5, 7.5]) {
      const t = cycle + phase;
      await server.command(`publish ${t}`);
      const r = await shownAfterNextFrame(page, t);
      check(r.sample?.t_s === t, `the frame after the sample at t_s ${t} arrived shows it (shows ${r.sample?.t_s})`);
      readings.push(r);
    }
    let logged = readLog(logFile);
    readings.forEach((r) => checkReading(r, logged));
    const elevations = readings.map((r) => shownNumber(r.elevation));
    const spread = Math.max(...elevations) - Math.min(...elevations);
    console.log(`     elevation shown: ${readings.map((r) => r.elevation).join(', ')}`);
    check(spread > 20, `the elevation shown changes as the arm moves (spread ${spread.toFixed(1)} deg)`);
    ok(`numbers change with the motion and match the stream (${readings.length} poses, each in the next frame)`);

    // A burst of samples in one go (they arrive within a frame or two):
    // the next frame shows the newest, and the elbow's path has a point
    // for every one of them, where each sample puts the elbow. (The path
    // keeps a point every 0.5 deg; these are 2 to 3 deg apart, during the
    // forward swing.)
    cycle += 8;
    const burst = Array.from({ length: 20 }, (_, i) => cycle + 0.6 + 0.04 * i);
    const pathBefore = await page.evaluate(() => swingspinView.pathPoints().length);
    await server.command(`publish ${burst.join(' ')}`);
    const afterBurst = await shownAfterNextFrame(page, burst[burst.length - 1]);
    logged = readLog(logFile);
    check(afterBurst.sample?.t_s === burst[burst.length - 1],
      `after a burst of ${burst.length} samples the next frame shows the newest (shows t_s ${afterBurst.sample?.t_s})`);
    checkReading(afterBurst, logged);
    const trail = await page.evaluate(() => swingspinView.pathPoints());
    const added = trail.slice(pathBefore);
    check(added.length === burst.length,
      `the elbow's path took every sample of the burst (${added.length} points for ${burst.length} samples)`);
    burst.forEach((t, i) => {
      const y = logged.get(t).humerus_axes_thorax.y;
      const p = added[i];
      const err = Math.hypot(p[0] + y[0], p[1] + y[1], p[2] + y[2]);
      check(err < 1e-5, `path point ${i} of the burst is the elbow of the sample at t_s ${t} (off by ${err})`);
    });
    ok(`after a burst of ${burst.length} samples the next frame draws the newest, and the path has them all`);

    // A whole Codman cycle: the path is on the sphere, and the view moved.
    cycle += 8;
    const wholeCycle = Array.from({ length: 160 }, (_, i) => cycle + 0.05 * i);
    await server.command(`publish ${wholeCycle.join(' ')}`);
    await shownAfterNextFrame(page, wholeCycle[wholeCycle.length - 1]);
    const shot2 = decodePng(await page.locator('#scene').screenshot());
    const census2 = pixelCensus(shot2);
    check(census2.yellow > 200, `the elbow's path is drawn (${census2.yellow} yellow pixels)`);
    check(differingPixels(shot1, shot2) > 500, 'the 3D view changed as the arm moved');
    ok('the path of the elbow is drawn on the sphere');

    // The plots' y axes: ticks at the angles that matter, and only there.
    const ticks = await page.evaluate(() => swingspinView.yTicks());
    console.log(`     y ticks: ISB ${JSON.stringify(ticks[0])}, swing and spin ${JSON.stringify(ticks[1])}`);
    for (const [i, name] of [[0, 'ISB angles'], [1, 'swing and spin']]) {
      check([-90, 0, 90, 180].every((v) => ticks[i].includes(v)) && ticks[i].every((v) => v % 90 === 0),
        `the ${name} plot has its y ticks at -90, 0, 90 and 180 deg, multiples of 90 only (${JSON.stringify(ticks[i])})`);
    }
    ok('the plots have y ticks at -90, 0, 90 and 180 deg');

    // Every text label in the 3D view whole: no ink at its canvas's edges
    // (a cut letter reaches them), and drawn at the canvas's proportions.
    const labels = await page.evaluate(() => swingspinView.labels().map(({ text, canvas, scale }) => {
      const { data, width, height } = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height);
      let edgeInk = 0;
      let ink = 0;
      let left = width;
      let right = -1;
      for (let y = 0; y < height; y += 1) {
        for (let x = 0; x < width; x += 1) {
          if (data[(y * width + x) * 4 + 3] === 0) continue;
          ink += 1;
          left = Math.min(left, x);
          right = Math.max(right, x);
          if (x < 2 || y < 2 || x >= width - 2 || y >= height - 2) edgeInk += 1;
        }
      }
      return { text, width, height, ink, edgeInk, inkWidth: right - left + 1, aspect: scale[0] / scale[1] };
    }));
    check(labels.some((l) => l.text === 'down'), `the view has its "down" label (${labels.map((l) => l.text).join(' ')})`);
    for (const l of labels) {
      check(l.ink > 0 && l.edgeInk === 0,
        `the label "${l.text}" is whole: ${l.edgeInk} of its ${l.ink} drawn pixels at the edges of its ${l.width}x${l.height} canvas`);
      check(Math.abs(l.aspect - l.width / l.height) < 1e-6,
        `the label "${l.text}" is drawn at its canvas's proportions (${l.aspect.toFixed(3)} for ${l.width}x${l.height})`);
    }
    const down = labels.find((l) => l.text === 'down');
    ok(`every label whole (${labels.length}; "down" ${down.inkWidth} px wide on a ${down.width} px canvas)`);
    const cyclePng = path.join(args.artifacts, 'browser_view_cycle.png');
    await page.screenshot({ path: cyclePng, fullPage: true });
    console.log(`     screenshot after a whole cycle: ${cyclePng}`);

    // Mirror mode: the server publishes a mirror's reports (the encoder
    // `swingspin mirror --web` uses): the student moving through the
    // motion, the model 0.25 s behind. The model is the solid arm (and
    // the numbers), the student the ghost, the error gets its plot; a
    // readout sample after them shows as before.
    const modes = () => ({
      ghost: swingspinView.mirror.ghostQuaternion(),
      panel: !document.getElementById('mirror').hidden,
      figure: !document.getElementById('mirror-error-figure').hidden,
      legend: !document.getElementById('mirror-legend').hidden,
    });
    const readoutMode = await page.evaluate(modes);
    check(readoutMode.ghost === null && !readoutMode.panel && !readoutMode.figure && !readoutMode.legend,
      `readout samples: no ghost arm, no mirror panel, legend or error plot (${JSON.stringify(readoutMode)})`);
    cycle += 8;
    const mirrorTimes = Array.from({ length: 40 }, (_, i) => cycle + 0.6 + 0.05 * i);
    await server.command(`mirror ${mirrorTimes.join(' ')}`);
    const lastMirror = mirrorTimes[mirrorTimes.length - 1];
    await shownAfterNextFrame(page, lastMirror);
    // The error plot draws on its own period: wait until it has them all.
    await page.waitForFunction((n) => swingspinView.mirror.errorData().drawn >= n, mirrorTimes.length, WAIT_POLLING);
    // (The server is paused: nothing changes between the two readings.)
    const readMirror = async () => ({ ...(await page.evaluate(readShown)), ...(await page.evaluate(() => ({
      report: swingspinView.mirror.shown,
      ghost: swingspinView.mirror.ghostQuaternion(),
      arm: swingspinView.mirror.armQuaternion(),
      errorData: swingspinView.mirror.errorData(),
      errorTicks: swingspinView.mirror.errorTicks(),
      state: document.getElementById('mirror-state').textContent,
      errorText: document.getElementById('mirror-error').textContent,
      lagText: document.getElementById('mirror-lag').textContent,
      title: document.getElementById('numbers-title').textContent,
    }))) });
    const m = await readMirror();
    logged = readLog(logFile);
    const report = logged.get(lastMirror);
    check(report?.event === 'mirror' && m.report?.t_s === lastMirror &&
      JSON.stringify(Object.entries(m.report).sort()) === JSON.stringify(Object.entries(report).sort()),
    `the page shows the mirror report the server published last (t_s ${m.report?.t_s})`);
    const sameRotation = (a, b) => Array.isArray(a) && Math.abs(a.reduce((acc, v, i) => acc + v * b[i], 0)) > 1 - 1e-9;
    check(sameRotation(m.ghost, report.student.q_thorax_humerus),
      `the ghost arm is the student's (${JSON.stringify(m.ghost)} for ${JSON.stringify(report.student.q_thorax_humerus)})`);
    check(sameRotation(m.arm, report.model.q_thorax_humerus),
      `the solid arm is the model's (${JSON.stringify(m.arm)} for ${JSON.stringify(report.model.q_thorax_humerus)})`);
    // The model's elbow at -(its long axis): R [0, -1, 0] from its quaternion.
    const [w, x, y, z] = report.model.q_thorax_humerus;
    const elbow = [-2 * (x * y - w * z), -(1 - 2 * (x * x + z * z)), -2 * (y * z + w * x)];
    const elbowErr = Math.hypot(m.elbow[0] - elbow[0], m.elbow[1] - elbow[1], m.elbow[2] - elbow[2]);
    check(elbowErr < 1e-5, `the 3D elbow is the model's (off by ${elbowErr})`);
    check(Math.abs(shownNumber(m.elevation) - report.model.isb.elevation_deg) <= 0.05 + 1e-9 &&
      Math.abs(shownNumber(m.swing) - report.model.swing_spin.swing_deg) <= 0.05 + 1e-9,
    `the numbers are the model's (elevation ${m.elevation} for ${report.model.isb.elevation_deg}, swing ${m.swing})`);
    check(m.state === 'following' && Math.abs(shownNumber(m.errorText) - report.error_deg) <= 0.05 + 1e-9 &&
      m.lagText === '250' && m.title === 'Now: the model',
    `the mirror panel says following, the error and the lag (${m.state}, ${m.errorText} deg, ${m.lagText} ms)`);
    const plotted = m.errorData;
    const tail = plotted.t.slice(-mirrorTimes.length);
    check(JSON.stringify(tail) === JSON.stringify(mirrorTimes) &&
      plotted.error.slice(-mirrorTimes.length).every((e, i) => e === logged.get(mirrorTimes[i]).error_deg),
    `the error plot has every report's error (${tail.length} of ${mirrorTimes.length})`);
    check(Array.isArray(m.errorTicks) && m.errorTicks[0] === 0 && m.errorTicks.length >= 2,
      `the error plot's y axis starts at 0 deg (${JSON.stringify(m.errorTicks)})`);
    const mirrorMode = await page.evaluate(modes);
    check(mirrorMode.panel && mirrorMode.figure && mirrorMode.legend, 'the mirror panel, legend and error plot show');
    const shot3 = decodePng(await page.locator('#scene').screenshot());
    const census3 = pixelCensus(shot3);
    console.log(`     mirror: cyan (ghost) pixels ${census3.cyan}, before ${census2.cyan}; error ${m.errorText} deg`);
    check(census3.cyan > 100 && census2.cyan < census3.cyan / 10,
      `the ghost arm is drawn (${census3.cyan} cyan pixels; ${census2.cyan} without it)`);
    const mirrorPng = path.join(args.artifacts, 'browser_view_mirror.png');
    await page.screenshot({ path: mirrorPng, fullPage: true });
    console.log(`     screenshot in mirror mode: ${mirrorPng}`);
    // The reports go on: the ghost moves with the student.
    const nextMirror = lastMirror + 0.5;
    await server.command(`mirror ${nextMirror}`);
    await shownAfterNextFrame(page, nextMirror);
    const m2 = await readMirror();
    logged = readLog(logFile);
    check(sameRotation(m2.ghost, logged.get(nextMirror).student.q_thorax_humerus) && !sameRotation(m2.ghost, m.ghost),
      'the ghost arm moves with the next report');
    ok(`mirror reports: the model solid, the student a ghost, the error plotted (${plotted.t.length} points) and shown`);
    // A readout sample again: the page as before.
    const backToReadout = nextMirror + 0.5;
    await server.command(`publish ${backToReadout}`);
    const r3 = await shownAfterNextFrame(page, backToReadout);
    checkReading(r3, readLog(logFile));
    const after3 = await page.evaluate(modes);
    check(after3.ghost === null && !after3.panel && !after3.figure && !after3.legend,
      `a readout sample after mirror reports: no ghost, no mirror panel (${JSON.stringify(after3)})`);
    ok('a readout sample after the mirror reports shows as before');

    // No more samples (the server stays paused, its heartbeats go on):
    // STALE, and still STALE, not DISCONNECTED, once the page has gone
    // longer without a sample than its silence limit.
    await page.waitForFunction(() => swingspinView.state === 'stale' &&
      document.getElementById('status-word').textContent === 'STALE', null, WAIT_POLLING);
    const staleFrom = await page.evaluate(() => ({ changes: swingspinView.stateChanges.length,
      beats: swingspinView.heartbeats }));
    // Two more heartbeats, and longer without a sample than the page waits
    // for any message before it calls the server lost.
    await page.waitForFunction(({ limit, beats }) => swingspinView.heartbeats >= beats + 2 &&
      performance.now() - swingspinView.lastSampleAt > limit,
    { limit: SILENT_AFTER_MS + 1000, beats: staleFrom.beats }, WAIT_POLLING);
    const stale = await page.evaluate(() => ({ state: swingspinView.state,
      changes: swingspinView.stateChanges, beats: swingspinView.heartbeats,
      quiet_ms: performance.now() - swingspinView.lastSampleAt }));
    const since = stale.changes.slice(staleFrom.changes).map((c) => c.state);
    check(stale.state === 'stale' && since.length === 0,
      `still STALE after ${(stale.quiet_ms / 1000).toFixed(1)} s without a sample (states since: ${since.join(', ') || 'none'})`);
    check(stale.beats >= staleFrom.beats + 2, `heartbeats came meanwhile (${stale.beats - staleFrom.beats})`);
    const stalePng = path.join(args.artifacts, 'browser_view_stale.png');
    await page.screenshot({ path: stalePng, fullPage: true });
    await server.command('run');
    await page.waitForFunction(() => swingspinView.state === 'live', null, WAIT_POLLING);
    ok(`STALE when samples stop, still STALE while heartbeats come (${stale.beats - staleFrom.beats} in ` +
      `${(stale.quiet_ms / 1000).toFixed(1)} s), LIVE again when they resume`);

    // The server dies: DISCONNECTED.
    const port = new URL(url).port;
    serverDown = true;
    server.child.kill('SIGKILL');
    await page.waitForFunction(() => swingspinView.state === 'disconnected' &&
      document.getElementById('status-word').textContent === 'DISCONNECTED', null, WAIT_POLLING);
    const downPng = path.join(args.artifacts, 'browser_view_disconnected.png');
    await page.screenshot({ path: downPng, fullPage: true });
    ok('DISCONNECTED when the server is killed');
    console.log(`     screenshots: ${stalePng}, ${downPng}`);

    // A server is back on the same port: the page reconnects by itself.
    const connectionsBefore = await page.evaluate(() => swingspinView.connections);
    server = startServer(args.server, ['--port', port, '--rate', '60']);
    servers.push(server.child);
    await server.url;
    await page.waitForFunction(() => swingspinView.state === 'live' &&
      document.getElementById('status-word').textContent === 'LIVE', null, WAIT_POLLING);
    // Only now: the page's attempts while no server listened are reported
    // to this test after they failed, which may be after the new server
    // listens; once the page is live they have all been reported.
    serverDown = false;
    check(await page.evaluate(() => swingspinView.connections) > connectionsBefore, 'the page opened a new stream');
    ok('reconnects by itself and the banner clears');

    check(problems.length === 0, `no errors in the page:\n  ${problems.join('\n  ')}`);
    check(foreign.length === 0, `nothing loaded from outside the server: ${foreign.join(', ')}`);
    check(await page.evaluate(() => swingspinView.rejected) === 0, 'every sample had the expected schema');
    ok(`no page errors, no failed or foreign requests (the page reopened its stream itself ${reopened} times)`);
  } finally {
    if (context) await context.close().catch(() => {});
    for (const child of servers) if (child.exitCode === null) child.kill('SIGKILL');
    fs.rmSync(userData, { recursive: true, force: true });
  }
  console.log(`web_browser: ${checks} passed, 0 failed (${elapsed()})`);
}

main().catch((e) => {
  const what = e instanceof Failure ? e.message : (e.stack || String(e));
  console.error(`web_browser: FAIL: ${what}`);
  console.log(`web_browser: ${checks} passed, 1 failed (${elapsed()})`);
  process.exit(1);
});
