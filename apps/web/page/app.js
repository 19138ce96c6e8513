// The browser view: follows the live sample stream, draws the latest
// sample on every animation frame, and says when the stream is stale or
// lost. Read-only: it sends nothing to the rig. A mirror's report
// (`swingspin mirror --web`, mirror.js) shows the model as the arm and the
// student as a ghost, with the tracking error.
import { SampleStream } from './stream.js';
import { Panel } from './panel.js';
import { makePlot, Plots } from './plots.js';
import { armSample, isMirrorEvent, MirrorView } from './mirror.js';
import { RigScene } from './scene.js';

const PLOT_PERIOD_MS = 50;
const STATUS_WORDS = { connecting: 'CONNECTING', live: 'LIVE', stale: 'STALE', disconnected: 'DISCONNECTED' };

const panel = new Panel();
const scene = new RigScene(document.getElementById('scene'));
const plots = new Plots(document.getElementById('plot-isb'), document.getElementById('plot-swing-spin'));
const mirror = new MirrorView(makePlot);
let pending = null;  // the newest sample not yet drawn
let pendingReport = null;  // with it, the mirror's report it came from (or null)

const stream = new SampleStream({
  onSample(sample) {
    let arm = sample;
    pendingReport = null;
    if (isMirrorEvent(sample)) {
      arm = armSample(sample, 'model');
      pendingReport = sample;
      mirror.add(sample);
    }
    pending = arm;
    scene.addToPath(arm);
    plots.add(arm);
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
    scene.setGhost(pendingReport?.student?.q_thorax_humerus ?? null);
    panel.show(pending, stream.rateHz());
    mirror.show(pendingReport);
    pending = null;
  }
  if (now - lastPlotAt >= PLOT_PERIOD_MS) {
    lastPlotAt = now;
    plots.draw();
    mirror.draw();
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
  // Mirror mode: the report shown, the arms as drawn, the plotted error.
  mirror: {
    get shown() { return mirror.shown; },
    ghostQuaternion: () => scene.ghostQuaternion(),
    armQuaternion: () => scene.armQuaternion(),
    errorData: () => mirror.errorData(),
    errorTicks: () => (mirror.plot ? (mirror.plot.axes[1]._splits ?? []).slice() : null),
  },
};

stream.open();
requestAnimationFrame(frame);
