// Trial viewer (#/sweeps/ID/trials/I?step=S): the trial drawn on its map,
// step by step, with a timeline and two small time series under it.
// mount composes the viewer's modules (pages/viewer/), one concept each:
//   stream.js    where the frames come from: a replay of a done trial
//                (verified against the stored outcome) or a live trial's
//                telemetry (reconnects, "lagged" resubscribes)
//   frames.js    the frame buffer and the series derived from it
//   playback.js  the position, play/step/seek/speed, the animation timer
//   drawing.js   the map view, the robots, the mini-charts
//   layout.js    the DOM, the details panel, status and notices, and the
//                work that waits for the first frame
//   role_lanes.js each robot's role over time, under the map
// They share one plain record, v, built here: the trial and its map, and
// each module's own state object (v.frames, v.pos, v.draw, v.net, v.later,
// v.ui), passed explicitly to plain functions rather than held in one
// closure. Page tests drive the viewer through window.vigilViewer.
//
// User Timing marks of the way to the first frame (bench/web_first_frame.mjs
// reads them): vigil:viewer-mounted, vigil:map-ready, vigil:first-event,
// vigil:first-frame.

import {trialStateHint} from '../api.js';
import {newFrames, indexOfStep, fixIdleScale} from './viewer/frames.js';
import {buildLayout, newDeferred, startDeferred, stopDeferred, DEFAULT_SPEED} from './viewer/layout.js';
import {newDrawing, startDrawing, stopDrawing, paintRamp} from './viewer/drawing.js';
import {newPlayback, startPlayback, stopPlayback, setStep} from './viewer/playback.js';
import {newStream, stopStream, openTrial, startReplay, restartAsReplay} from './viewer/stream.js';
import {newRoleLanes} from './viewer/role_lanes.js';

export function mount(root, {params, query}) {
  const sweepId = Number(params.id), index = Number(params.index);
  const ctl = new AbortController();
  const v = {
    sweepId, index, base: `/api/v1/sweeps/${sweepId}/trials/${index}`,
    signal: ctl.signal,
    hint: trialStateHint(sweepId, index) || {},   // the trial table's row: state, map, source
    trial: null, map: null, source: null, view: null,
    mode: null,        // 'replay' | 'live'
    verified: null,    // the replay's outcome matched the stored one
    destroyed: false,
    frames: newFrames(),
    pos: newPlayback(Number(DEFAULT_SPEED), query.has('step') ? Number(query.get('step')) : null),
    draw: newDrawing(),
    net: newStream(),
    later: newDeferred(),
    roleLanes: newRoleLanes(),
    seek: null,        // seeks to a step (the role lanes' clicks)
    ui: buildLayout(root, sweepId, index),
    worker: {id: null, name: null, asking: null},   // the trial's worker by name (layout.js)
  };
  // A done trial's idleness scale is fixed from its stored result before
  // any frame comes (the row's value now, GET trial's otherwise).
  if (v.hint.state === 'done' && fixIdleScale(v.frames, v.hint.idleness)) paintRamp(v);
  // Opened from a done row of the trial table: start the replay now, before
  // the charts are built and GET trial answers (the first frame comes sooner).
  if (v.hint.state === 'done') startReplay(v);
  startDeferred(v);
  startDrawing(v, (s) => setStep(v, s));
  startPlayback(v);
  v.seek = (s) => setStep(v, s);
  v.ui.replayBtn.addEventListener('click', () => restartAsReplay(v));
  openTrial(v);

  const hooks = viewerHooks(v);
  window.vigilViewer = hooks;
  performance.mark('vigil:viewer-mounted');

  return {
    update(q) {
      if (q.has('step')) {
        const s = Number(q.get('step')), f = v.frames.list[v.pos.cur];
        if (!f || f.step !== s) setStep(v, s);
      }
    },
    unmount() {
      v.destroyed = true;
      ctl.abort();
      stopStream(v);
      stopPlayback(v);
      stopDrawing(v);
      stopDeferred(v);
      if (window.vigilViewer === hooks) delete window.vigilViewer;
    },
  };
}

// What the browser tests and the benches read and drive (window.vigilViewer).
function viewerHooks(v) {
  return {
    get mode() { return v.mode; },
    get frames() { return v.frames.received; },
    get step() { const f = v.frames.list[v.pos.cur]; return f ? f.step : null; },
    get verified() { return v.verified; },
    get speed() { return v.pos.speed; },
    get playing() { return v.pos.playing; },
    get jumps() { return v.net.jumps; },
    worldToCanvas(x, y) { return v.view ? v.view.worldToCanvas(x, y) : [NaN, NaN]; },
    drawnRobots() { return v.view ? v.view.drawnRobots() : []; },
    setStep(s) { setStep(v, s); },
    // Each robot's roles as runs [{role, from, to}], and the switches.
    roleRuns() { return v.frames.roleRuns.map((runs) => (runs || []).map((r) => ({...r}))); },
    roleSwitches() { return v.frames.roleSwitches.map((s) => ({...s})); },
    frameAt(s) {
      const i = indexOfStep(v.frames, Number(s));
      return i >= 0 ? v.frames.list[i] : null;
    },
  };
}
