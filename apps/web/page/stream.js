// The live sample stream (GET /events, Server-Sent Events) and what the
// page should say about it.
//
// States, worst first:
//   disconnected  the EventSource failed (it reconnects by itself, after
//                 the server's "retry: 1000"), it gave up (CLOSED: an HTTP
//                 error such as 503; we open a new one), or the server has
//                 sent nothing at all, not even a heartbeat, for
//                 SILENT_AFTER_MS (then we reopen it ourselves)
//   stale         connected, but no sample for STALE_AFTER_MS, or the
//                 producer marked the latest sample stale
//   live          samples are arriving
//   connecting    before the first connection
//
// The clock and the EventSource are injected so the state machine can be
// tested without a browser.

export const STALE_AFTER_MS = 500;
export const SILENT_AFTER_MS = 3000;
export const REOPEN_AFTER_MS = 1500;
export const SAMPLE_SCHEMA = 2;

// EventSource.readyState values (HTML, section 9.2.2).
const CONNECTING = 0;
const OPEN = 1;
const CLOSED = 2;

export class SampleStream {
  constructor({ url = '/events', now = () => performance.now(), makeSource, onSample } = {}) {
    this.url = url;
    this.now = now;
    this.makeSource = makeSource ?? ((u) => new EventSource(u));
    this.onSample = onSample ?? (() => {});
    this.source = null;
    this.everOpened = false;
    this.failed = false;          // an error since the last open
    this.lastMessageAt = null;    // any message, heartbeats too
    this.lastSampleAt = null;
    this.latest = null;
    this.samplesReceived = 0;
    this.rejected = 0;            // samples of another schema, or not JSON
    this.connections = 0;
    this.heartbeats = 0;
    this.closedAt = null;
    this.arrivals = [];           // arrival times of the last second's samples
  }

  open() {
    const source = this.makeSource(this.url);
    this.source = source;
    this.closedAt = null;
    source.onopen = () => {
      if (source !== this.source) return;
      this.everOpened = true;
      this.failed = false;
      this.connections += 1;
      this.lastMessageAt = this.now();
    };
    source.onerror = () => {
      if (source !== this.source) return;
      this.failed = true;
      if (source.readyState === CLOSED) this.closedAt = this.now();
    };
    source.onmessage = (event) => {
      if (source !== this.source) return;
      this.receive(event.data);
    };
    source.addEventListener('heartbeat', () => {
      if (source !== this.source) return;
      this.heartbeats += 1;
      this.lastMessageAt = this.now();
    });
  }

  receive(data) {
    const t = this.now();
    this.lastMessageAt = t;
    let sample;
    try {
      sample = JSON.parse(data);
    } catch {
      this.rejected += 1;
      return;
    }
    if (sample === null || typeof sample !== 'object' || sample.schema !== SAMPLE_SCHEMA) {
      this.rejected += 1;
      return;
    }
    this.latest = sample;
    this.lastSampleAt = t;
    this.samplesReceived += 1;
    this.arrivals.push(t);
    while (this.arrivals.length && t - this.arrivals[0] > 1000) this.arrivals.shift();
    this.onSample(sample);
  }

  reopen() {
    if (this.source) this.source.close();
    this.failed = true;
    this.open();
  }

  // Called often (every frame and on a timer): reopens a source that gave
  // up or went silent, and returns {state, detail}.
  poll() {
    const t = this.now();
    const source = this.source;
    if (source && source.readyState === CLOSED && this.closedAt !== null &&
        t - this.closedAt >= REOPEN_AFTER_MS) {
      this.reopen();
    } else if (source && source.readyState === OPEN && this.lastMessageAt !== null &&
               t - this.lastMessageAt > SILENT_AFTER_MS) {
      this.reopen();
    }
    return this.status(t);
  }

  status(t = this.now()) {
    const source = this.source;
    const ready = source ? source.readyState : CLOSED;
    if (!this.everOpened && !this.failed) {
      return { state: 'connecting', detail: 'to the rig…' };
    }
    if (ready !== OPEN || this.failed) {
      return { state: 'disconnected', detail: 'lost the rig; reconnecting…' };
    }
    if (this.lastMessageAt !== null && t - this.lastMessageAt > SILENT_AFTER_MS) {
      return { state: 'disconnected', detail: 'the rig went silent; reconnecting…' };
    }
    if (this.lastSampleAt === null) {
      return { state: 'stale', detail: 'connected; no sample yet' };
    }
    const age = t - this.lastSampleAt;
    if (age > STALE_AFTER_MS) {
      return { state: 'stale', detail: `no new sample for ${(age / 1000).toFixed(1)} s` };
    }
    if (this.latest && this.latest.stale) {
      return { state: 'stale', detail: `${this.latest.source || 'the source'} says its reading is old` };
    }
    return { state: 'live', detail: `${this.rateHz(t).toFixed(0)} samples/s` };
  }

  rateHz(t = this.now()) {
    const recent = this.arrivals.filter((a) => t - a <= 1000);
    return recent.length;
  }
}

export const readyStates = { CONNECTING, OPEN, CLOSED };
