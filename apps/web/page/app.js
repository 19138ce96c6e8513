// The browser view: follows the live sample stream, draws the latest
// sample on every animation frame, and says when the stream is stale or
// lost. Read-only: it sends nothing to the rig.
import { SampleStream } from './stream.js';
import { Panel } from './panel.js';
import { Plots } from './plots.js';
import { RigScene } from './scene.js';

const PLOT_PERIOD_MS = 50;
const STATUS_WORDS = { connecting: 'CONNECTING', live: 'LIVE', stale: 'STALE', disconnected: 'DISCONNECTED' };

const panel = new Panel();
const scene = new RigScene(document.getElementById('scene'));
const plots = new Plots(document.getElementById('plot-isb'), document.getElementById('plot-swing-spin'));
let pending = null;  // the newest sample not yet drawn

const stream = new SampleStream({
  onSample(sample) {
    pending = sample;
    scene.addToPath(sample);
    plots.add(sample);
  },
});

const statusBox = document.getElementById('status');
const statusWord = document.getElementById('status-word');
const statusDetail = document.getElementById('status-detail');
const overlay = document.getElementById('view-overlay');
let shownState = null;
const stateChanges = [];  // the states shown, with the page's time (the last 1000)

function showStatus() {
  const { state, detail } = stream.poll();
  if (state !== shownState) {
    shownState = state;
    stateChanges.push({ state, at: performance.now() });
    if (stateChanges.length > 1000) stateChanges.shift();
    statusBox.dataset.state = state;
    statusWord.textContent = STATUS_WORDS[state];
    overlay.dataset.state = state;
    overlay.textContent = state === 'stale' || state === 'disconnected' ? STATUS_WORDS[state] : '';
    document.title = state === 'live' ? 'swingspin: the arm, live' : `swingspin: ${STATUS_WORDS[state]}`;
  }
  if (statusDetail.textContent !== detail) statusDetail.textContent = detail;
}

let lastPlotAt = 0;
function frame(now) {
  if (pending) {
    scene.setSample(pending);
    panel.show(pending, stream.rateHz());
    pending = null;
  }
  if (now - lastPlotAt >= PLOT_PERIOD_MS) {
    lastPlotAt = now;
    plots.draw();
  }
  showStatus();
  scene.render();
  requestAnimationFrame(frame);
}

document.getElementById('clear-trail').addEventListener('click', () => scene.clearTrail());
document.getElementById('reset-view').addEventListener('click', () => scene.resetView());
// Animation frames stop in a hidden tab; the banner still follows.
setInterval(showStatus, 250);

// For the browser test and for anyone curious in the console: what the
// page received and what it shows. Read-only.
window.swingspinView = {
  get latest() { return stream.latest; },
  get shown() { return panel.shown; },
  get samplesReceived() { return stream.samplesReceived; },
  get rejected() { return stream.rejected; },
  get connections() { return stream.connections; },
  get framesRendered() { return scene.framesRendered; },
  get state() { return shownState; },
  get stateChanges() { return stateChanges.slice(); },
  get lastSampleAt() { return stream.lastSampleAt; },
  get heartbeats() { return stream.heartbeats; },
  elbowPosition: () => scene.elbowPosition(),
  pathPoints: () => scene.pathPoints(),
  labels: () => scene.labels.map((l) => ({ text: l.text, canvas: l.canvas,
    scale: [l.sprite.scale.x, l.sprite.scale.y] })),
  yTicks: () => plots.yTicks(),
};

stream.open();
requestAnimationFrame(frame);
