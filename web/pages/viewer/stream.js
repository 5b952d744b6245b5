// Where the viewer's frames come from: GET trial decides, then
//   REPLAY (a done trial): vigild re-runs it from its parameters and seed and
//     streams every frame (/replay, the head first, then the rest), then an
//     outcome event; a mismatch with the stored outcome is shown, never
//     hidden.
//   LIVE (queued or leased): /telemetry frames are appended and followed
//     unless the user scrubbed back. A view that falls behind (vigild's
//     "lagged" event) watches again at once and says it jumped to the live
//     step; it says "finished" only once the trial has, and where its frames
//     stopped if the last ones never came.
// State is one plain object (v.net: the open stream, the live view's
// watchdog and lag bookkeeping); the functions take the viewer record v and
// hand each frame to the buffer, playback and drawing (takeFrame).

import {api, openEvents, replayPath} from '../../api.js';
import {h, setText, showError, empty} from '../../dom.js';
import {fmtCount} from '../../format.js';
import {addFrame, clearFrames, fixIdleScale, MAX_FRAMES} from './frames.js';
import {setStatus, fail, notice, paintInfo, paintInfoSoon, outcomeTable} from './layout.js';
import {drawNow, paintRamp, flushCharts, chartsSoon, setupMap, pickSource} from './drawing.js';
import {requestDraw, enableControls, followFrame, setPlaying, rewind} from './playback.js';

// A live stream quieter than QUIET_MS is looked at every CHECK_MS.
const QUIET_MS = 4000;
const CHECK_MS = 5000;

export function newStream() {
  return {
    stream: null,        // openEvents' handle
    done: false,         // the stream ended for good (or the trial did)
    liveTimer: 0, lastFrameAt: 0,
    jumpPending: false,  // a "lagged" came: the next frame is a jump
    lagAt: null,         // the last step shown before it
    jumps: 0,
    checking: null,      // the GET trial under way (checkLive)
  };
}

export function stopStream(v) {
  const net = v.net;
  if (net.stream) net.stream.close();
  if (net.liveTimer) clearInterval(net.liveTimer);
}

// Loads the trial and starts its stream (unless the hint started a replay
// already), then builds the map view.
export async function openTrial(v) {
  const {ui} = v;
  try {
    if (v.hint.map) setupMap(v, v.hint.map).catch(() => { v.draw.mapName = null; });
    const res = await api(v.base, {signal: v.signal});
    v.trial = res.trial;
    const p = v.trial.params || {};
    if (p.idleness_from) v.frames.idleFrom = Number(p.idleness_from) || v.frames.idleFrom;
    if (v.trial.result && fixIdleScale(v.frames, v.trial.result.idleness)) paintRamp(v);
    paintInfoSoon(v);
    const state = v.trial.state;
    if (v.mode) { /* replaying already, from the hint */ } else if (state === 'done') startReplay(v);
    else if (state === 'queued' || state === 'leased') startLive(v, state);
    else {
      setStatus(ui, state);
      if (state === 'failed') fail(ui, h('strong', null, 'The trial failed: '), v.trial.last_error || '(no reason stored)');
    }
    pickSource(v);
    await setupMap(v, p.map);
    requestDraw(v);
  } catch (e) {
    if (e.name === 'AbortError') return;
    showError(ui.pageErr, e, e.status === 404 ? 'Not found' : (v.trial ? 'Map' : 'Trial'));
    if (!v.trial) {
      if (v.net.stream) v.net.stream.close();
      ui.layoutEl.replaceWith(empty(e.status === 404 ? `No trial ${v.index} in sweep ${v.sweepId}. ` : 'The trial could not be loaded. ',
        h('a', {href: `#/sweeps/${v.sweepId}`}, `Back to sweep ${v.sweepId}`)));
    }
  }
}

// One frame from either stream into the buffer, the position and the page.
function takeFrame(v, f) {
  const r = addFrame(v.frames, f, v.mode === 'live');
  if (r.trimmed) v.pos.cur = Math.max(0, v.pos.cur - r.trimmed);
  if (r.capped) setText(v.ui.detail, `kept the first ${MAX_FRAMES} frames only`);
  if (!r.added) return;
  if (r.idleRaised) paintRamp(v);
  chartsSoon(v);
  if (v.frames.list.length === 1) { enableControls(v.ui); if (v.view) drawNow(v); }
  followFrame(v, f);
  requestDraw(v);
}

// ------------------------------------------------------------ replay
// The head (the first frames) first, then from the step after it: see
// replayPath in api.js.
export function startReplay(v, from = 1) {
  const {ui, net} = v, b = v.frames;
  v.mode = 'replay';
  if (from === 1) {
    v.verified = null;
    setStatus(ui, 'replaying', 'status-replaying');
  }
  let more = 0;   // the head ended here: the rest starts at more + 1
  net.stream = openEvents(replayPath(v.base, from), {
    signal: v.signal,
    skip: (name) => b.capped && name === 'frame',
    onEvent: (name, data) => {
      if (name === 'more') {
        more = data.to;
      } else if (name === 'frame') {
        if (data === null) { b.received++; return; }   // past the cap: counted only
        if (!b.received) performance.mark('vigil:first-event');
        takeFrame(v, data);
        if (!b.capped && (b.received % 50 === 0 || data.last)) setText(ui.detail, `${b.received} frames`);
      } else if (name === 'outcome') {
        replayOutcome(v, data);
      } else if (name === 'error') {
        setStatus(ui, 'replay error');
        fail(ui, h('strong', null, 'Replay error: '), (data && data.message) || String(data));
      }
    },
    onEnd: () => {
      if (more && !v.destroyed && !v.signal.aborted) startReplay(v, more + 1);
      else replayEnded(v);
    },
    onError: (e) => {
      net.done = true;
      setStatus(ui, 'replay failed');
      fail(ui, h('strong', null, 'Replay: '), e.status === 401 ? 'unauthenticated' : e.message);
    },
  });
}

// The replay's outcome event: the replayed outcome against the stored one.
function replayOutcome(v, data) {
  const {ui} = v, b = v.frames;
  v.verified = !!data.match;
  if (!b.capped) setText(ui.detail, `${b.received} frames`);
  if (data.match) {
    setStatus(ui, 'replay verified: outcome matches the stored one', 'status-ok');
  } else {
    setStatus(ui, 'replay mismatch', 'status-bad');
    fail(ui, h('strong', null, 'The replay does not match the stored outcome. '),
      'Re-running the trial from its parameters and seed gave a different result:', outcomeTable(data));
  }
}

// The replay's last part ended: without an outcome event it says so.
function replayEnded(v) {
  const {ui} = v;
  v.net.done = true;
  flushCharts(v);
  paintInfo(v);
  if (v.verified === null && ui.viewerErr.hidden) {
    setStatus(ui, 'replay incomplete');
    fail(ui, h('strong', null, 'The replay ended without an outcome '), `after ${v.frames.received} frames.`);
  }
  requestDraw(v);
}

// The viewer emptied and the trial watched from the start: a replay when
// it is done (the "Replay from the start" button, a live view that opened
// too late), else live.
export async function restartAsReplay(v) {
  if (v.net.stream) v.net.stream.close();
  try {
    const res = await api(v.base, {signal: v.signal});
    v.trial = res.trial;
    paintInfo(v);
    reset(v);
    if (v.trial.state === 'done') startReplay(v);
    else startLive(v, v.trial.state);
  } catch (e) {
    if (e.name !== 'AbortError') fail(v.ui, 'Trial: ' + e.message);
  }
}

function reset(v) {
  const {ui, net} = v;
  clearFrames(v.frames);
  rewind(v.pos);
  net.done = false; net.jumpPending = false; net.lagAt = null;
  if (v.view) v.view.idleMax = v.frames.idleMax;
  ui.viewerErr.hidden = true;
  notice(ui, null);
  ui.replayBtn.hidden = true; ui.followBtn.hidden = true;
  setPlaying(v, false);
  flushCharts(v);
}

// ------------------------------------------------------------ live
function startLive(v, state) {
  const {ui, net} = v, b = v.frames, frames = b.list;
  v.mode = 'live';
  // A quiet stream (a queued trial of a sweep that was cancelled, say)
  // is checked every few seconds: vigild does not end it by itself.
  if (!net.liveTimer) {
    net.liveTimer = setInterval(() => {
      if (net.done || v.destroyed) { clearInterval(net.liveTimer); net.liveTimer = 0; return; }
      if (performance.now() - net.lastFrameAt > QUIET_MS) checkLive(v);
    }, CHECK_MS);
  }
  if (state === 'queued') setStatus(ui, 'waiting for the trial to start');
  else setStatus(ui, 'live', 'status-live');
  setText(ui.detail, 'waiting for the first frame');
  net.stream = openEvents(`${v.base}/telemetry`, {
    signal: v.signal,
    onOpen: () => { if (!frames.length && state === 'queued') setStatus(ui, 'waiting for the trial to start'); },
    onEvent: (name, data) => {
      if (name === 'frame') liveFrame(v, data);
      else if (name === 'lagged') {
        // This page read the frames slower than the trial made them:
        // vigild dropped them and ends the stream; watch again from now.
        net.jumpPending = true;
        net.lagAt = frames.length ? frames[frames.length - 1].step : null;
      } else if (name === 'error') {
        fail(ui, h('strong', null, 'Telemetry error: '), (data && data.message) || String(data));
      }
    },
    reconnect: () => liveReconnect(v),
    onEnd: () => { net.done = true; flushCharts(v); },
    onError: (e) => liveError(v, e),
  });
}

function liveFrame(v, data) {
  const {ui, net} = v, b = v.frames;
  net.lastFrameAt = performance.now();
  if (!b.list.length || ui.status.textContent !== 'live') {
    if (!data.last) setStatus(ui, 'live', 'status-live');
  }
  if (net.jumpPending) {
    net.jumpPending = false;
    net.jumps++;
    const skipped = net.lagAt !== null && data.step > net.lagAt + 1
      ? ` (steps ${fmtCount(net.lagAt + 1)}–${fmtCount(data.step - 1)} were not shown)` : '';
    notice(ui, h('strong', null, 'Fell behind; '), `jumped to the live step ${fmtCount(data.step)}${skipped}.`);
  }
  takeFrame(v, data);
  setText(ui.detail, `${b.received} frames`);
  // Opened while it was queued: its worker and state are news now.
  if (b.list.length === 1 && v.trial && v.trial.state === 'queued') checkLive(v);
  if (data.last) finishLive(v);
}

// openEvents' reconnect: false (stop), true (after its back-off) or 'now'.
async function liveReconnect(v) {
  if (v.frames.gotLast || v.destroyed) return false;
  if (v.net.jumpPending) {
    // Watch again at once, unless the trial ended meanwhile (unwatched
    // it runs at full speed): then it is finished, not lagging.
    await checkLive(v);
    return v.net.done ? false : 'now';
  }
  checkLive(v);
  return true;
}

function liveError(v, e) {
  if (e.status === 409) {
    // It finished before (or while) we connected: watch the replay
    // instead, or (frames shown) say where the view stopped.
    if (!v.frames.list.length) { restartAsReplay(v); return; }
    v.net.done = true;
    checkLive(v);
    return;
  }
  if (e.status === 0) return;   // a drop: openEvents reconnects (and checkLive looks)
  fail(v.ui, h('strong', null, 'Telemetry: '), e.status === 401 ? 'unauthenticated' : e.message);
}

// A live view is "finished" once the trial is: its last frame came, or
// vigild says it is done. Without the last frame it says where the view
// stopped; the replay shows every step.
function finishLive(v) {
  const {ui, net, trial} = v, b = v.frames, frames = b.list;
  if (net.stream && !b.gotLast) net.stream.close();
  net.done = true;
  setStatus(ui, 'finished (live)');
  ui.followBtn.hidden = true;
  ui.replayBtn.hidden = false;
  if (!b.gotLast && frames.length) {
    const seen = frames[frames.length - 1].step;
    const steps = trial && trial.params ? Number(trial.params.steps) : NaN;
    notice(ui, `The trial finished${steps > 0 ? ` at step ${fmtCount(steps)}` : ''}; this live view stopped at step ` +
      `${fmtCount(seen)}, as the frames after it did not arrive. “Replay from the start” shows every step.`);
  } else if (b.gotLast) {
    notice(ui, null);
  }
  flushCharts(v);
  paintInfo(v);
  followStoredState(v);
}

// The last frame can come before vigild has stored the worker's result:
// the trial shown as finished is read again, every STORED_MS for up to
// STORED_TRIES times, until its state has ended, so that the state shown
// is the trial's, not the one it had when the view opened.
const STORED_MS = 500;
const STORED_TRIES = 40;
const ENDED = new Set(['done', 'failed', 'cancelled']);
function followStoredState(v, tries = STORED_TRIES) {
  if (v.destroyed || tries <= 0 || (v.trial && ENDED.has(v.trial.state))) return;
  setTimeout(async () => {
    if (v.destroyed) return;
    try {
      v.trial = (await api(v.base, {signal: v.signal})).trial;
      paintInfo(v);
    } catch (_) { /* asked again below */ }
    followStoredState(v, tries - 1);
  }, STORED_MS);
}

// The live stream ended or dropped before the last frame: has the trial
// finished, failed, or has its sweep been cancelled? One look at a time.
function checkLive(v) {
  const net = v.net;
  if (!net.checking) net.checking = lookLive(v).finally(() => { net.checking = null; });
  return net.checking;
}

async function lookLive(v) {
  const {ui, net} = v;
  try {
    const res = await api(v.base, {signal: v.signal});
    const trial = v.trial = res.trial;
    paintInfo(v);
    if (trial.state === 'done') {
      if (!v.frames.list.length) restartAsReplay(v);
      else finishLive(v);
    } else if (trial.state === 'failed' || trial.state === 'cancelled') {
      if (net.stream) net.stream.close();
      net.done = true;
      setStatus(ui, trial.state);
      if (trial.state === 'failed') fail(ui, h('strong', null, 'The trial failed: '), trial.last_error || '(no reason stored)');
    } else {
      const s = (await api(`/api/v1/sweeps/${v.sweepId}`, {signal: v.signal})).sweep;
      if (s.state === 'cancelled' || s.state === 'failed') {
        if (net.stream) net.stream.close();
        net.done = true;
        setStatus(ui, `sweep ${s.state}`);
        setText(ui.detail, `the trial is ${trial.state} and will not run`);
      }
    }
  } catch (_) { /* the next reconnect looks again */ }
}
