// Trial viewer (#/sweeps/ID/trials/I?step=S): the trial drawn on its map,
// step by step, with a timeline and two small time series under it.
//   REPLAY (a done trial): vigild re-runs it from its parameters and seed and
//     streams every frame (/replay), then an outcome event; frames are
//     buffered as they arrive, so scrubbing works over what has arrived and
//     a mismatch with the stored outcome is shown, never hidden.
//   LIVE (queued or leased): /telemetry frames are appended and followed
//     unless the user scrubbed back ("Follow live" returns). A view that
//     falls behind (vigild's "lagged" event) watches again at once and says
//     it jumped to the live step; it says "finished" only once the trial
//     has, and where its frames stopped if the last ones never came.
// Drawing goes through map_draw.js: a static layer once per resize/toggle,
// and per animation frame only nodes and robots; playback runs on
// requestAnimationFrame and advances elapsed_ms × speed / 1000 steps (1× =
// one simulated second per second), blending robot positions between steps.
// The time series get setData a few times a second and a moved cursor line.

import {api, openEvents, getMap, getSignal, trialStateHint, replayPath} from '../api.js';
import {h, fill, setText, showError, errorBox, loading, stateBadge, empty} from '../dom.js';
import {fmtIdle, fmtInt, fmtNum, fmtCount, algorithmName} from '../format.js';
import {MapView, ROBOT_COLORS, ROBOT_LEGEND, rampCss, SIGNAL_CSS} from '../map_draw.js';
import {timeSeries} from '../charts.js';

const SPEEDS = ['0.25', '0.5', '1', '2', '4', '8', '16'];
const DEFAULT_SPEED = '16';
const CHART_MS = 300;
// Work that can wait for the first frame waits for it at most this long.
const DEFER_MS = 600;
// A replay's first frame usually comes within this long of the map: until
// then the map alone is not drawn (the frame draws it), after it it is.
const PLACEHOLDER_MS = 400;
// Frames kept in memory (about 4 KB each with N = 20): a live view drops
// the oldest beyond it, a replay keeps the first ones and says so.
const MAX_FRAMES = 20000;
const TRIM = 2000;

function niceCeil(v) {
  if (!(v > 0)) return 100;
  const p = Math.pow(10, Math.floor(Math.log10(v)));
  for (const m of [1, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10]) if (m * p >= v) return m * p;
  return 10 * p;
}

export function mount(root, {params, query}) {
  const sweepId = Number(params.id), index = Number(params.index);
  const base = `/api/v1/sweeps/${sweepId}/trials/${index}`;
  const ctl = new AbortController();
  let trial = null, map = null, view = null, source = null, stream = null;
  let mode = null, verified = null;
  const frames = [];
  let cur = 0, frac = 0, simStep = 0;          // position: frame index, blend, simulated step
  let playing = false, speed = Number(DEFAULT_SPEED), follow = true, userMoved = false;
  let wanted = query.has('step') ? Number(query.get('step')) : null;
  let foundStep = null, signalStep = null, gotLast = false, streamDone = false;
  let drawScheduled = false, lastTs = 0, lastHash = 0, lastChart = 0, chartTimer = 0;
  let idleMax = 1, idleFrom = 250;
  const fIdle = [], fRssi = [];                // per frame (same index as frames)
  const xs = [], idleMean = [], teamRssi = [];  // chart series, a null where steps are missing
  let capped = false, foundBefore = false, received = 0, spacing = 0;
  let destroyed = false;
  // User Timing marks of the way to the first frame (bench/web_first_frame.mjs
  // reads them): vigil:viewer-mounted, vigil:map-ready, vigil:first-event,
  // vigil:first-frame.
  let markedFirst = false;
  let placeholderDue = false;
  const placeholderTimer = setTimeout(() => { placeholderDue = true; if (!frames.length) drawNow(); }, PLACEHOLDER_MS);

  // ------------------------------------------------------------ DOM
  const status = h('span', {id: 'viewer-status'}, 'loading');
  const detail = h('span', {class: 'muted', id: 'viewer-detail'});
  const viewerErr = h('div', {id: 'viewer-error', class: 'error-box', role: 'alert', hidden: true});
  const viewerNotice = h('div', {id: 'viewer-notice', class: 'notice-box', role: 'status', hidden: true});
  const pageErr = errorBox('trial-load-error');
  const canvas = h('canvas', {id: 'map-canvas', 'aria-label': 'trial map'});
  const banner = h('div', {class: 'found-banner', hidden: true});
  const tip = h('div', {class: 'tooltip', hidden: true});
  const stage = h('div', {class: 'map-stage viewer'}, canvas, banner, tip);
  const playBtn = h('button', {id: 'play-toggle', type: 'button', title: 'Play / pause (space)', disabled: true}, '▶ Play');
  const backBtn = h('button', {id: 'step-back', type: 'button', title: 'One step back (←)', disabled: true}, '‹');
  const fwdBtn = h('button', {id: 'step-forward', type: 'button', title: 'One step forward (→)', disabled: true}, '›');
  const speedSel = h('select', {id: 'speed-select', title: 'Playback speed: 1× = one simulated second (one step) per second'},
    SPEEDS.map((s) => h('option', {value: s, selected: s === DEFAULT_SPEED}, s + '×')));
  const timeline = h('input', {id: 'timeline', type: 'range', min: 0, max: 0, step: 1, value: 0, disabled: true, 'aria-label': 'step'});
  const stepLabel = h('span', {id: 'step-label'}, 'step —');
  const followBtn = h('button', {id: 'follow-live', type: 'button', hidden: true, class: 'small'}, 'Follow live');
  const replayBtn = h('button', {id: 'replay-now', type: 'button', hidden: true, class: 'small'}, 'Replay from the start');
  const heatToggle = h('input', {type: 'checkbox', id: 'heat-toggle'});
  const heatNote = h('span', {class: 'muted'});
  const idleChartBox = h('div', {id: 'idleness-chart', class: 'plot-box'});
  const rssiChartBox = h('div', {id: 'rssi-chart', class: 'plot-box'});
  const idleNow = h('span', {class: 'muted'});
  const rssiNow = h('span', {class: 'muted'});
  const info = h('dl', {class: 'kv'});
  const outcomeBox = h('div');
  const allParams = h('tbody');
  const rampLabels = h('div', {class: 'ramp-labels'}, h('span', null, '0'), h('span', null, '…'));
  const heatLegend = h('div', {hidden: true},
    h('div', {class: 'ramp', style: {background: SIGNAL_CSS}}),
    h('div', {class: 'ramp-labels'}, h('span', {class: 'sig-lo'}, '−90 dBm'), h('span', {class: 'sig-hi'}, '−20 dBm')));

  let layoutEl = null;
  const legendItem = (color, text, shape = 'dot') => h('div', {class: 'item'},
    shape === 'dot' ? h('span', {class: 'swatch', style: {background: color, borderRadius: '50%'}})
      : shape === 'line' ? h('span', {style: {width: '16px', borderTop: `2px solid ${color}`, opacity: 0.6}})
        : shape === 'cross' ? h('span', {style: {fontWeight: 700, color, width: '12px', textAlign: 'center'}}, '×')
          : h('span', {style: {color: '#ca8a04', width: '12px', textAlign: 'center'}}, '★'),
    text);

  root.append(
    h('div', {class: 'crumbs'}, h('a', {href: '#/sweeps'}, 'Sweeps'), ' / ',
      h('a', {href: `#/sweeps/${sweepId}`}, `sweep ${sweepId}`), ' / ', `trial ${index}`),
    pageErr,
    layoutEl = h('div', {class: 'viewer-layout'},
      h('div', null,
        h('section', {class: 'panel'},
          h('div', {class: 'status-line'}, h('h1', {id: 'trial-title'}, `Trial ${index}`), h('span', {style: {flex: 1}}),
            status, detail, followBtn, replayBtn),
          viewerErr,
          viewerNotice,
          stage,
          h('div', {class: 'timeline'}, playBtn, backBtn, fwdBtn, speedSel, timeline, stepLabel)),
        h('div', {class: 'mini-charts'},
          h('section', {class: 'panel'}, h('h3', null, 'Mean node idleness (steps) ', idleNow), idleChartBox),
          h('section', {class: 'panel'}, h('h3', null, 'Team\u2019s best RSSI (dBm) ', rssiNow), rssiChartBox))),
      h('aside', {class: 'side'},
        h('section', {class: 'panel'},
          h('h3', null, 'Trial'), info, outcomeBox,
          h('details', {style: {marginTop: '10px'}}, h('summary', {class: 'muted'}, 'All parameters'),
            h('table', {class: 'data compact'}, allParams))),
        h('section', {class: 'panel'},
          h('h3', null, 'Layers'),
          h('label', {class: 'check'}, heatToggle, 'signal heat map'), h('div', null, heatNote), heatLegend,
          h('h3', null, 'Legend'),
          h('div', {class: 'legend-col'},
            ROBOT_LEGEND.map(([k, text]) => legendItem(ROBOT_COLORS[k], text)),
            legendItem('#475569', 'robot \u2192 its goal', 'line'),
            legendItem('#475569', 'robot\u2019s best estimate of the source', 'cross'),
            legendItem('#facc15', 'the source', 'star')),
          h('h3', null, 'Node idleness (steps since visited)'),
          h('div', {class: 'ramp', style: {background: rampCss()}}), rampLabels))));

  // Opened from a done row of the trial table: start the replay now, before
  // the charts are built and GET trial answers (the first frame comes sooner).
  const hint = trialStateHint(sweepId, index) || {};
  if (hint.state === 'done') startReplay();

  // ------------------------------------------------------------ deferred
  // What can wait until the first frame is on screen (the charts; the
  // trial's details while a replay is starting) runs two animation frames
  // after it, or after DEFER_MS without one: building two uPlots costs a
  // layout and tens of milliseconds, and the details panel a layout, that
  // would otherwise stand before the first frame.
  const deferred = [];
  let firstShown = false, deferQueued = false;
  function afterFirstFrame(fn) {
    if (firstShown) fn(); else deferred.push(fn);
  }
  function runDeferred() {
    if (firstShown || destroyed) return;
    firstShown = true;
    clearTimeout(deferFallback);
    for (const fn of deferred.splice(0)) {
      try { fn(); } catch (e) { console.warn(e); }
    }
  }
  function firstFrameDrawn() {
    if (deferQueued) return;
    deferQueued = true;
    requestAnimationFrame(() => requestAnimationFrame(() => setTimeout(runDeferred, 0)));
  }
  const deferFallback = setTimeout(runDeferred, DEFER_MS);
  // The details, now or (a replay whose first frame is on its way) after it.
  let infoQueued = false;
  function paintInfoSoon() {
    if (mode !== 'replay' || frames.length || firstShown) { paintInfo(); return; }
    if (infoQueued) return;
    infoQueued = true;
    afterFirstFrame(() => { infoQueued = false; paintInfo(); });
  }

  // ------------------------------------------------------------ charts
  const fmtDbm = (v) => (v === null || v === undefined ? '' : String(Math.round(v)));
  let idleChart = null, rssiChart = null;
  const rssiEmpty = h('div', {class: 'plot-empty', hidden: true}, 'No robot has sensed the signal.');
  function buildCharts() {
    if (idleChart || destroyed) return;
    idleChart = timeSeries(idleChartBox, {label: 'mean idleness', color: '#2563eb', yLabel: 'steps', onSeek: seekTo});
    rssiChart = timeSeries(rssiChartBox, {label: 'best RSSI', color: '#ea580c', yLabel: 'dBm', fmt: fmtDbm, onSeek: seekTo});
    rssiChartBox.append(rssiEmpty);
    flushCharts();
    if (frames[cur]) { idleChart.setStep(frames[cur].step); rssiChart.setStep(frames[cur].step); }
  }
  afterFirstFrame(buildCharts);
  function flushCharts() {
    chartTimer = 0;
    lastChart = performance.now();
    if (!idleChart) return;
    idleChart.setData(xs, idleMean);
    rssiChart.setData(xs, teamRssi);
    rssiEmpty.hidden = !xs.length || fRssi.some((v) => v !== null);
  }
  function chartsSoon() {
    if (chartTimer) return;
    const wait = Math.max(0, CHART_MS - (performance.now() - lastChart));
    chartTimer = setTimeout(flushCharts, wait);
  }

  // ------------------------------------------------------------ frames
  function indexOfStep(s) {
    // the last frame whose step <= s (frames are in step order)
    let lo = 0, hi = frames.length - 1;
    if (hi < 0) return -1;
    if (s <= frames[0].step) return 0;
    if (s >= frames[hi].step) return hi;
    const guess = s - frames[0].step;
    if (guess >= 0 && guess <= hi && frames[guess].step === s) return guess;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (frames[mid].step <= s) lo = mid; else hi = mid - 1;
    }
    return lo;
  }

  function trimOldest() {
    frames.splice(0, TRIM); fIdle.splice(0, TRIM); fRssi.splice(0, TRIM);
    const first = frames[0].step;
    let k = 0;
    while (k < xs.length && xs[k] < first) k++;
    xs.splice(0, k); idleMean.splice(0, k); teamRssi.splice(0, k);
    cur = Math.max(0, cur - TRIM);
  }

  function addFrame(f) {
    const prev = frames.length ? frames[frames.length - 1].step : null;
    if (prev !== null && f.step <= prev) return;  // a repeat after a reconnect
    received++;
    if (frames.length >= MAX_FRAMES) {
      if (mode === 'live') trimOldest();
      else {
        if (!capped) { capped = true; setText(detail, `kept the first ${MAX_FRAMES} frames only`); }
        if (f.found && foundStep === null) foundStep = f.step;
        return;
      }
    }
    frames.push(f);
    const idle = f.node_idleness || [];
    let sum = 0, mx = 0;
    for (let i = 0; i < idle.length; i++) { sum += idle[i]; if (idle[i] > mx) mx = idle[i]; }
    if (f.step >= idleFrom || frames.length === 1) {
      const nice = niceCeil(mx);
      if (nice > idleMax) { idleMax = nice; if (view) view.idleMax = idleMax; paintRamp(); }
    }
    let best = null;
    for (const r of f.robots || []) {
      if (r.best_rssi !== null && r.best_rssi !== undefined && (best === null || r.best_rssi > best)) best = r.best_rssi;
    }
    const mean = idle.length ? sum / idle.length : null;
    fIdle.push(mean);
    fRssi.push(best);
    // A jump far beyond the usual spacing (frames missed while a live
    // stream reconnected): break the lines there rather than join them.
    if (prev !== null) {
      const gap = f.step - prev;
      if (spacing && gap > Math.max(50, 20 * spacing)) { xs.push(prev + 1); idleMean.push(null); teamRssi.push(null); }
      else spacing = gap;
    }
    xs.push(f.step);
    idleMean.push(mean);
    teamRssi.push(best);
    if (f.found && foundStep === null) {
      foundStep = f.step;
      foundBefore = frames.length === 1 && mode === 'live';   // joined a live trial after it was found
    }
    if (f.signal_on && signalStep === null) signalStep = f.step;
    if (f.last) gotLast = true;
    chartsSoon();

    if (frames.length === 1) { enableControls(); if (view) drawNow(); }
    if (wanted !== null && !userMoved && f.step >= wanted) {
      cur = indexOfStep(wanted); frac = 0; simStep = frames[cur].step;
      wanted = null; follow = false;
    } else if (mode === 'live' && follow && wanted === null) {
      cur = frames.length - 1; frac = 0; simStep = f.step;
    }
    requestDraw();
  }

  function paintRamp() {
    fill(rampLabels, h('span', null, '0'), h('span', null, String(Math.round(idleMax / 2))), h('span', null, '\u2265 ' + idleMax));
  }

  // ------------------------------------------------------------ drawing
  function requestDraw() {
    if (drawScheduled || destroyed) return;
    drawScheduled = true;
    requestAnimationFrame(frame);
  }

  function frame(ts) {
    drawScheduled = false;
    if (destroyed) return;
    if (playing) advance(ts);
    drawNow();
    if (playing) requestDraw();
  }

  function advance(ts) {
    const dt = lastTs ? Math.min(250, ts - lastTs) : 0;
    lastTs = ts;
    if (!frames.length) return;
    const lastStep = frames[frames.length - 1].step;
    simStep = Math.min(simStep + (dt * speed) / 1000, lastStep);
    cur = indexOfStep(Math.floor(simStep));
    const a = frames[cur], b = frames[cur + 1];
    frac = b ? Math.min(0.999, Math.max(0, (simStep - a.step) / (b.step - a.step))) : 0;
    if (simStep >= lastStep) {
      frac = 0;
      if (mode === 'live' && !gotLast) { follow = true; setText(followBtn, 'Follow live'); followBtn.hidden = true; }
      else if (streamDone || gotLast) setPlaying(false);
    }
    if (ts - lastHash > 1000) { lastHash = ts; writeHash(); }
  }

  function drawNow() {
    if (!view) return;
    // A replay about to deliver its first frame: that frame draws the map.
    if (!frames.length && mode === 'replay' && !streamDone && !placeholderDue) return;
    const f = frames[cur];
    const nxt = frac > 0 ? frames[cur + 1] : null;
    const found = f && foundStep !== null && f.step >= foundStep;
    view.drawFrame(f || null, nxt, frac, source, found);
    if (f && !markedFirst) { markedFirst = true; performance.mark('vigil:first-frame'); firstFrameDrawn(); }
    if (f) {
      if (Number(timeline.max) !== frames[frames.length - 1].step) timeline.max = String(frames[frames.length - 1].step);
      if (Number(timeline.min) !== frames[0].step) timeline.min = String(frames[0].step);
      if (Number(timeline.value) !== f.step) timeline.value = String(f.step);
      const total = trial && trial.params && trial.params.steps ? Number(trial.params.steps) : frames[frames.length - 1].step;
      setText(stepLabel, `step ${f.step} / ${total}`);
      if (banner.hidden === found) banner.hidden = !found;
      if (found) setText(banner, foundBefore ? `Source found (before step ${foundStep})` : `Source found at step ${foundStep}`);
      if (idleChart) { idleChart.setStep(f.step); rssiChart.setStep(f.step); }
      setText(idleNow, fIdle[cur] !== null && fIdle[cur] !== undefined ? `· ${fmtIdle(fIdle[cur])} at step ${f.step}` : '');
      setText(rssiNow, fRssi[cur] !== null && fRssi[cur] !== undefined ? `· ${fRssi[cur].toFixed(1)} at step ${f.step}` : '· none sensed yet');
    }
    const noBack = !f || cur <= 0, noFwd = !f || cur >= frames.length - 1;
    if (backBtn.disabled !== noBack) backBtn.disabled = noBack;
    if (fwdBtn.disabled !== noFwd) fwdBtn.disabled = noFwd;
  }

  // ------------------------------------------------------------ controls
  function enableControls() {
    playBtn.disabled = false;
    timeline.disabled = false;
  }

  function setPlaying(on) {
    if (on && frames.length && cur >= frames.length - 1 && (streamDone || gotLast)) {
      cur = 0; simStep = frames[0].step;   // play again from the start
    }
    playing = on && frames.length > 0;
    setText(playBtn, playing ? '❚❚ Pause' : '▶ Play');
    lastTs = 0;
    if (playing) {
      if (frames[cur]) simStep = frames[cur].step + frac;
      requestDraw();
    } else {
      frac = 0;
      drawNow();
      writeHash();
    }
  }

  function setStep(s, fromUser = true) {
    if (!frames.length) { wanted = Number(s); return; }
    if (playing) { playing = false; setText(playBtn, '▶ Play'); }
    if (fromUser) userMoved = true;
    cur = indexOfStep(Number(s));
    frac = 0;
    simStep = frames[cur].step;
    if (mode === 'live') {
      follow = cur === frames.length - 1 && !gotLast;
      followBtn.hidden = follow || gotLast;
    }
    drawNow();
    writeHash();
  }

  function seekTo(s) { setStep(s); }

  // The URL follows the step (replaceState, no history entry), at most a
  // few times a second: browsers throttle rapid replaceState calls.
  let hashTimer = 0;
  function writeHash() {
    if (hashTimer) return;
    hashTimer = setTimeout(() => {
      hashTimer = 0;
      const f = frames[cur];
      if (!f || destroyed) return;
      const want = `#/sweeps/${sweepId}/trials/${index}?step=${f.step}`;
      if (location.hash !== want) history.replaceState(null, '', want);
    }, 250);
  }

  playBtn.addEventListener('click', () => setPlaying(!playing));
  backBtn.addEventListener('click', () => { if (frames[cur - 1]) setStep(frames[cur - 1].step); });
  fwdBtn.addEventListener('click', () => { if (frames[cur + 1]) setStep(frames[cur + 1].step); });
  timeline.addEventListener('input', () => setStep(Number(timeline.value)));
  speedSel.addEventListener('change', () => { speed = Number(speedSel.value); });
  followBtn.addEventListener('click', () => {
    follow = true;
    followBtn.hidden = true;
    if (frames.length) setStep(frames[frames.length - 1].step);
    follow = true;
    followBtn.hidden = true;
  });
  const onKey = (e) => {
    if (e.target && /^(INPUT|SELECT|TEXTAREA|BUTTON)$/.test(e.target.tagName) && e.target !== timeline) return;
    if (e.key === ' ') { e.preventDefault(); if (!playBtn.disabled) setPlaying(!playing); }
    else if (e.key === 'ArrowLeft' && e.target !== timeline) { e.preventDefault(); backBtn.click(); }
    else if (e.key === 'ArrowRight' && e.target !== timeline) { e.preventDefault(); fwdBtn.click(); }
  };
  document.addEventListener('keydown', onKey);

  // robot tooltip
  canvas.addEventListener('mousemove', (e) => {
    if (!view || !frames[cur]) return;
    const rect = canvas.getBoundingClientRect();
    const dpr = canvas.width / rect.width;
    const i = view.robotAt((e.clientX - rect.left) * dpr, (e.clientY - rect.top) * dpr, 12 * dpr);
    const r = i >= 0 ? frames[cur].robots[i] : null;
    if (!r) { tip.hidden = true; return; }
    fill(tip,
      h('div', {class: 't-title'}, `robot ${r.id} · ${r.role}, ${r.mode}`),
      h('div', null, `at (${r.x.toFixed(2)}, ${r.y.toFixed(2)}) m`),
      h('div', null, `RSSI ${r.rssi === null || r.rssi === undefined ? 'none' : r.rssi.toFixed(1) + ' dBm'}` +
        ` · best ${r.best_rssi === null || r.best_rssi === undefined ? 'none' : r.best_rssi.toFixed(1) + ' dBm'}`),
      r.knows_found ? h('div', null, 'knows the source is found') : null);
    tip.hidden = false;
    const x = e.clientX - rect.left, y = e.clientY - rect.top;
    tip.style.left = (x + 14 + tip.offsetWidth > rect.width ? x - 14 - tip.offsetWidth : x + 14) + 'px';
    tip.style.top = Math.max(0, y - tip.offsetHeight - 8) + 'px';
  });
  canvas.addEventListener('mouseleave', () => { tip.hidden = true; });

  // heat map
  let signalLoaded = false;
  heatToggle.addEventListener('change', async () => {
    heatLegend.hidden = !heatToggle.checked;
    if (!view) return;
    if (heatToggle.checked && !signalLoaded) {
      if (!source || !source.name) { setText(heatNote, 'no named source for this trial'); return; }
      setText(heatNote, 'loading…');
      try {
        const img = await getSignal(map.name, source.name);
        if (destroyed) return;
        signalLoaded = true;
        view.setImages({signal: img});
        setText(heatNote, `source ${source.name}`);
      } catch (e) {
        if (e.name !== 'AbortError') setText(heatNote, 'heat map: ' + e.message);
        return;
      }
    }
    view.setHeat(heatToggle.checked);
    drawNow();
  });

  // ------------------------------------------------------------ layout
  function layout() {
    if (!map) return;
    const w = stage.clientWidth;
    const aspect = (map.height * map.resolution) / (map.width * map.resolution);
    const hgt = Math.round(Math.max(320, Math.min(w * aspect + 16, window.innerHeight * 0.68)));
    if (Math.abs(stage.clientHeight - hgt) > 1) stage.style.height = hgt + 'px';
    if (view) { view.resize(); drawNow(); }
  }
  const ro = new ResizeObserver(() => layout());
  ro.observe(stage.parentElement);

  // ------------------------------------------------------------ status
  function setStatus(text, cls = '') {
    setText(status, text);
    status.className = cls;
  }
  function fail(msg, ...more) {
    viewerErr.hidden = false;
    fill(viewerErr, msg, ...more);
  }
  // What the user should know that is not an error (null hides it).
  function notice(...content) {
    viewerNotice.hidden = content[0] === null;
    fill(viewerNotice, ...(content[0] === null ? [] : content));
  }

  function outcomeTable(o) {
    const row = (k, f) => {
      const a = f(o.stored), b = f(o.replayed);
      return h('tr', {class: a === b ? '' : 'diff'}, h('th', null, k), h('td', {class: 'num'}, a), h('td', {class: 'num'}, b));
    };
    return h('table', {class: 'data compact outcome-table', style: {marginTop: '8px'}},
      h('thead', null, h('tr', null, h('th', null, ''), h('th', {class: 'num'}, 'stored'), h('th', {class: 'num'}, 'replayed'))),
      h('tbody', null,
        row('idleness', (x) => (x ? fmtNum(x.idleness, 10) : '—')),
        row('ttf', (x) => (x ? fmtInt(x.ttf) : '—')),
        row('found', (x) => (x ? String(x.found) : '—')),
        h('tr', {class: (o.stored && o.stored.csv_line) === (o.replayed && o.replayed.csv_line) ? '' : 'diff'}, h('th', null, 'csv line'), h('td', {colspan: 2, style: {whiteSpace: 'normal', wordBreak: 'break-all', fontFamily: 'var(--mono)', fontSize: '11px'}},
          'stored: ' + ((o.stored && o.stored.csv_line) || '—'), h('br'), 'replayed: ' + ((o.replayed && o.replayed.csv_line) || '—')))));
  }

  // ------------------------------------------------------------ streams
  // The head (the first frames) first, then from the step after it: see
  // replayPath in api.js.
  function startReplay(from = 1) {
    mode = 'replay';
    if (from === 1) {
      verified = null;
      setStatus('replaying', 'status-replaying');
    }
    let more = 0;   // the head ended here: the rest starts at more + 1
    stream = openEvents(replayPath(base, from), {
      signal: ctl.signal,
      skip: (name) => capped && name === 'frame',
      onEvent: (name, data) => {
        if (name === 'more') {
          more = data.to;
        } else if (name === 'frame') {
          if (data === null) { received++; return; }   // past the cap: counted only
          if (!received) performance.mark('vigil:first-event');
          addFrame(data);
          if (!capped && (received % 50 === 0 || data.last)) setText(detail, `${received} frames`);
        } else if (name === 'outcome') {
          verified = !!data.match;
          if (!capped) setText(detail, `${received} frames`);
          if (data.match) {
            setStatus('replay verified: outcome matches the stored one', 'status-ok');
          } else {
            setStatus('replay mismatch', 'status-bad');
            fail(h('strong', null, 'The replay does not match the stored outcome. '),
              'Re-running the trial from its parameters and seed gave a different result:', outcomeTable(data));
          }
        } else if (name === 'error') {
          setStatus('replay error');
          fail(h('strong', null, 'Replay error: '), (data && data.message) || String(data));
        }
      },
      onEnd: () => {
        if (more && !destroyed && !ctl.signal.aborted) { startReplay(more + 1); return; }
        streamDone = true;
        flushCharts();
        paintInfo();
        if (verified === null && viewerErr.hidden) {
          setStatus('replay incomplete');
          fail(h('strong', null, 'The replay ended without an outcome '), `after ${received} frames.`);
        }
        requestDraw();
      },
      onError: (e) => {
        streamDone = true;
        setStatus('replay failed');
        fail(h('strong', null, 'Replay: '), e.status === 401 ? 'unauthenticated' : e.message);
      },
    });
  }

  let liveTimer = 0, lastFrameAt = 0;
  let jumpPending = false, lagAt = null, jumps = 0;
  function startLive(state) {
    mode = 'live';
    // A quiet stream (a queued trial of a sweep that was cancelled, say)
    // is checked every few seconds: vigild does not end it by itself.
    if (!liveTimer) {
      liveTimer = setInterval(() => {
        if (streamDone || destroyed) { clearInterval(liveTimer); liveTimer = 0; return; }
        if (performance.now() - lastFrameAt > 4000) checkLive();
      }, 5000);
    }
    if (state === 'queued') setStatus('waiting for the trial to start');
    else setStatus('live', 'status-live');
    setText(detail, 'waiting for the first frame');
    stream = openEvents(`${base}/telemetry`, {
      signal: ctl.signal,
      onOpen: () => { if (!frames.length && state === 'queued') setStatus('waiting for the trial to start'); },
      onEvent: (name, data) => {
        if (name === 'frame') {
          lastFrameAt = performance.now();
          if (!frames.length || status.textContent !== 'live') {
            if (!data.last) setStatus('live', 'status-live');
          }
          if (jumpPending) {
            jumpPending = false;
            jumps++;
            const skipped = lagAt !== null && data.step > lagAt + 1
              ? ` (steps ${fmtCount(lagAt + 1)}–${fmtCount(data.step - 1)} were not shown)` : '';
            notice(h('strong', null, 'Fell behind; '), `jumped to the live step ${fmtCount(data.step)}${skipped}.`);
          }
          addFrame(data);
          setText(detail, `${received} frames`);
          // Opened while it was queued: its worker and state are news now.
          if (frames.length === 1 && trial && trial.state === 'queued') checkLive();
          if (data.last) finishLive();
        } else if (name === 'lagged') {
          // This page read the frames slower than the trial made them:
          // vigild dropped them and ends the stream; watch again from now.
          jumpPending = true;
          lagAt = frames.length ? frames[frames.length - 1].step : null;
        } else if (name === 'error') {
          fail(h('strong', null, 'Telemetry error: '), (data && data.message) || String(data));
        }
      },
      reconnect: async () => {
        if (gotLast || destroyed) return false;
        if (jumpPending) {
          // Watch again at once, unless the trial ended meanwhile (unwatched
          // it runs at full speed): then it is finished, not lagging.
          await checkLive();
          return streamDone ? false : 'now';
        }
        checkLive();
        return true;
      },
      onEnd: () => { streamDone = true; flushCharts(); },
      onError: async (e) => {
        if (e.status === 409) {
          // It finished before (or while) we connected: watch the replay
          // instead, or (frames shown) say where the view stopped.
          if (!frames.length) { restartAsReplay(); return; }
          streamDone = true;
          checkLive();
          return;
        }
        if (e.status === 0) return;   // a drop: openEvents reconnects (and checkLive looks)
        fail(h('strong', null, 'Telemetry: '), e.status === 401 ? 'unauthenticated' : e.message);
      },
    });
  }

  // A live view is "finished" once the trial is: its last frame came, or
  // vigild says it is done. Without the last frame it says where the view
  // stopped; the replay shows every step.
  function finishLive() {
    if (stream && !gotLast) stream.close();
    streamDone = true;
    setStatus('finished (live)');
    followBtn.hidden = true;
    replayBtn.hidden = false;
    if (!gotLast && frames.length) {
      const seen = frames[frames.length - 1].step;
      const steps = trial && trial.params ? Number(trial.params.steps) : NaN;
      notice(`The trial finished${steps > 0 ? ` at step ${fmtCount(steps)}` : ''}; this live view stopped at step ` +
        `${fmtCount(seen)}, as the frames after it did not arrive. “Replay from the start” shows every step.`);
    } else if (gotLast) {
      notice(null);
    }
    flushCharts();
    paintInfo();
  }

  function reset() {
    frames.length = 0; xs.length = 0; idleMean.length = 0; teamRssi.length = 0; fIdle.length = 0; fRssi.length = 0;
    capped = false; foundBefore = false; received = 0; spacing = 0;
    cur = 0; frac = 0; simStep = 0; foundStep = null; signalStep = null; gotLast = false; streamDone = false;
    follow = true; idleMax = 1; if (view) view.idleMax = 1;
    viewerErr.hidden = true;
    notice(null);
    jumpPending = false; lagAt = null;
    replayBtn.hidden = true; followBtn.hidden = true;
    setPlaying(false);
    flushCharts();
  }

  // The live stream ended or dropped before the last frame: has the trial
  // finished, failed, or has its sweep been cancelled?
  let checking = null;
  function checkLive() {
    if (!checking) checking = lookLive().finally(() => { checking = null; });
    return checking;
  }
  async function lookLive() {
    try {
      const res = await api(base, {signal: ctl.signal});
      trial = res.trial;
      paintInfo();
      if (trial.state === 'done') {
        if (!frames.length) restartAsReplay();
        else finishLive();
      } else if (trial.state === 'failed' || trial.state === 'cancelled') {
        if (stream) stream.close();
        streamDone = true;
        setStatus(trial.state);
        if (trial.state === 'failed') fail(h('strong', null, 'The trial failed: '), trial.last_error || '(no reason stored)');
      } else {
        const s = (await api(`/api/v1/sweeps/${sweepId}`, {signal: ctl.signal})).sweep;
        if (s.state === 'cancelled' || s.state === 'failed') {
          if (stream) stream.close();
          streamDone = true;
          setStatus(`sweep ${s.state}`);
          setText(detail, `the trial is ${trial.state} and will not run`);
        }
      }
    } catch (_) { /* the next reconnect looks again */ }
  }

  async function restartAsReplay() {
    if (stream) stream.close();
    try {
      const res = await api(base, {signal: ctl.signal});
      trial = res.trial;
      paintInfo();
      reset();
      if (trial.state === 'done') startReplay();
      else startLive(trial.state);
    } catch (e) {
      if (e.name !== 'AbortError') fail('Trial: ' + e.message);
    }
  }
  replayBtn.addEventListener('click', restartAsReplay);

  // ------------------------------------------------------------ info
  function paintInfo() {
    if (!trial) return;
    const p = trial.params || {};
    const r = trial.result;
    const dd = (k, v) => [h('dt', null, k), h('dd', null, v)];
    fill(info,
      dd('state', stateBadge(trial.state)),
      dd('map', p.map || '—'),
      dd('N robots', p.n ?? '—'),
      dd('k searchers', p.k ?? '—'),
      dd('algorithm', algorithmName(p.algorithm || '—')),
      dd('comm. range', p.comm_range ? p.comm_range + (p.comm_range === 'global' ? '' : ' m') : '—'),
      dd('PM', p.pm ?? '—'),
      dd('source', source ? source.name || `(${source.x}, ${source.y})` : (p.source || '—')),
      dd('seed', p.seed ?? '—'),
      dd('worker', trial.worker || '—'),
      dd('attempts', String(trial.attempts ?? '—')),
      signalStep !== null ? dd('signal on', 'step ' + signalStep) : null,
      foundStep !== null ? dd('found at', (foundBefore ? 'before step ' : 'step ') + foundStep) : null);
    fill(outcomeBox, r ? h('dl', {class: 'kv', style: {marginTop: '10px'}},
      dd('idleness', fmtIdle(r.idleness) + ' steps'),
      dd('TTF', fmtInt(r.ttf) + ' steps'),
      dd('found', String(r.found))) : null);
    fill(allParams, Object.keys(p).sort().map((k) => h('tr', null, h('td', null, k), h('td', {class: 'num'}, String(p[k])))));
    setText(document.querySelector('#trial-title'), `Trial ${index}` + (p.algorithm ? ` · ${algorithmName(p.algorithm)}, N = ${p.n}, k = ${p.k}` : ''));
  }

  // ------------------------------------------------------------ start
  // The map view: built as soon as the map is known — from the trial table's
  // hint when the viewer was opened from a row, else from GET trial.
  let mapName = null;
  async function setupMap(name) {
    if (!name || mapName === name) return;
    mapName = name;
    const {map: m0, occupancy: occ} = await getMap(name);
    if (destroyed) return;
    map = m0;
    pickSource();
    if (map.signal_scale) {
      setText(heatLegend.querySelector('.sig-lo'), `${map.signal_scale.lo_dbm} dBm`);
      setText(heatLegend.querySelector('.sig-hi'), `${map.signal_scale.hi_dbm} dBm`);
    }
    view = new MapView(canvas, map, {sources: source});
    view.idleMax = idleMax;
    view.setImages({occupancy: occ});
    layout();
    if (heatToggle.checked) heatToggle.dispatchEvent(new Event('change'));
    drawNow();
    performance.mark('vigil:map-ready');
  }

  // The trial's source (params.source: a name, "x,y", or empty = the map's first).
  // Until GET trial answers, the trial table's hint names it, so the first
  // frame has its star (and GET trial's answer does not redraw the map).
  function pickSource() {
    const name = trial ? ((trial.params || {}).source ?? '') : hint.source;
    if (!map || name === undefined || name === null) return;
    const m = /^\s*(-?[\d.]+)\s*,\s*(-?[\d.]+)\s*$/.exec(name || '');
    source = name ? (map.sources || []).find((s) => s.name === name) || null : (map.sources || [])[0] || null;
    if (!source && m) source = {name: '', x: Number(m[1]), y: Number(m[2])};
    if (view) { view.setSourceOpt(source); drawNow(); }
    if (trial) paintInfoSoon();
  }

  (async () => {
    try {
      if (hint.map) setupMap(hint.map).catch(() => { mapName = null; });
      const res = await api(base, {signal: ctl.signal});
      trial = res.trial;
      const p = trial.params || {};
      if (p.idleness_from) idleFrom = Number(p.idleness_from) || idleFrom;
      paintInfoSoon();
      if (mode) { /* replaying already, from the hint */ } else if (trial.state === 'done') startReplay();
      else if (trial.state === 'queued' || trial.state === 'leased') startLive(trial.state);
      else {
        setStatus(trial.state);
        if (trial.state === 'failed') fail(h('strong', null, 'The trial failed: '), trial.last_error || '(no reason stored)');
      }
      pickSource();
      await setupMap(p.map);
      requestDraw();
    } catch (e) {
      if (e.name === 'AbortError') return;
      showError(pageErr, e, e.status === 404 ? 'Not found' : (trial ? 'Map' : 'Trial'));
      if (!trial) {
        if (stream) stream.close();
        layoutEl.replaceWith(empty(e.status === 404 ? `No trial ${index} in sweep ${sweepId}. ` : 'The trial could not be loaded. ',
          h('a', {href: `#/sweeps/${sweepId}`}, `Back to sweep ${sweepId}`)));
      }
    }
  })();

  // ------------------------------------------------------------ hooks
  const hooks = {
    get mode() { return mode; },
    get frames() { return received; },
    get step() { return frames[cur] ? frames[cur].step : null; },
    get verified() { return verified; },
    get jumps() { return jumps; },
    worldToCanvas(x, y) { return view ? view.worldToCanvas(x, y) : [NaN, NaN]; },
    drawnRobots() { return view ? view.drawnRobots() : []; },
    setStep(s) { setStep(s); },
    frameAt(s) { const i = indexOfStep(Number(s)); return i >= 0 && frames[i].step === Number(s) ? frames[i] : (i >= 0 ? frames[i] : null); },
  };
  window.vigilViewer = hooks;
  performance.mark('vigil:viewer-mounted');

  return {
    update(q) {
      if (q.has('step')) {
        const s = Number(q.get('step'));
        if (!frames[cur] || frames[cur].step !== s) setStep(s);
      }
    },
    unmount() {
      destroyed = true;
      ctl.abort();
      if (stream) stream.close();
      if (chartTimer) clearTimeout(chartTimer);
      if (hashTimer) clearTimeout(hashTimer);
      if (liveTimer) clearInterval(liveTimer);
      ro.disconnect();
      document.removeEventListener('keydown', onKey);
      clearTimeout(deferFallback);
      clearTimeout(placeholderTimer);
      if (idleChart) { idleChart.destroy(); rssiChart.destroy(); }
      if (window.vigilViewer === hooks) delete window.vigilViewer;
    },
  };
}
