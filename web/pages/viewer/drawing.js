// What the viewer draws: the map view (map_draw.js's MapView on the page's
// canvas: the stage sized to the map, the signal heat layer, the robot
// tooltip), the frame at the playback position with the controls that show
// it (timeline, step label, found banner, step buttons), and the two
// mini-charts. State is one plain object (v.draw); the functions take the
// viewer record v and read the frames and the position from it.
//
// A static layer is drawn once per resize/toggle and per animation frame
// only nodes and robots (MapView). The time series get setData a few times
// a second (CHART_MS) and a moved cursor line per drawn frame. A replay's
// first frame usually comes within PLACEHOLDER_MS of the map: until then
// the map alone is not drawn (the frame draws it), after it it is.

import {getMap, getSignal} from '../../api.js';
import {h, fill, setText} from '../../dom.js';
import {fmtIdle} from '../../format.js';
import {MapView} from '../../map_draw.js';
import {timeSeries} from '../../charts.js';
import {colorOf} from '../../palette.js';
import {firstFrameDrawn, afterFirstFrame, paintInfoSoon} from './layout.js';
import {paintRoleLanes, moveRoleCursor} from './role_lanes.js';

const CHART_MS = 300;
const PLACEHOLDER_MS = 400;

export function newDrawing() {
  return {
    idleChart: null, rssiChart: null, rssiEmpty: null,
    chartTimer: 0, lastChart: 0,
    mapName: null, signalLoaded: false,
    placeholderDue: false, placeholderTimer: 0,
    markedFirst: false,   // vigil:first-frame was marked
    ro: null,
  };
}

// Starts what drawing needs on a mounted page: the placeholder timer, the
// charts after the first frame (onSeek: a click on a chart at a step), the
// tooltip, the heat-map toggle and the stage's resize observer.
export function startDrawing(v, onSeek) {
  const d = v.draw, ui = v.ui;
  d.placeholderTimer = setTimeout(() => { d.placeholderDue = true; if (!v.frames.list.length) drawNow(v); }, PLACEHOLDER_MS);
  d.rssiEmpty = h('div', {class: 'plot-empty', hidden: true}, 'No robot has sensed the signal.');
  afterFirstFrame(v, () => buildCharts(v, onSeek));
  ui.canvas.addEventListener('mousemove', (e) => showTip(v, e));
  ui.canvas.addEventListener('mouseleave', () => { ui.tip.hidden = true; });
  ui.heatToggle.addEventListener('change', () => toggleHeat(v));
  d.ro = new ResizeObserver(() => fitStage(v));
  d.ro.observe(ui.stage.parentElement);
}

export function stopDrawing(v) {
  const d = v.draw;
  if (d.chartTimer) clearTimeout(d.chartTimer);
  clearTimeout(d.placeholderTimer);
  if (d.ro) d.ro.disconnect();
  if (d.idleChart) { d.idleChart.destroy(); d.rssiChart.destroy(); }
}

// ------------------------------------------------------------ the frame
// Draws the frame at the playback position (blended toward the next one by
// v.pos.frac) and brings the controls showing it up to date.
export function drawNow(v) {
  const {view, ui, draw: d, pos} = v, b = v.frames, frames = b.list;
  if (!view) return;
  // A replay about to deliver its first frame: that frame draws the map.
  if (!frames.length && v.mode === 'replay' && !v.net.done && !d.placeholderDue) return;
  const cur = pos.cur;
  const f = frames[cur];
  const nxt = pos.frac > 0 ? frames[cur + 1] : null;
  const found = f && b.foundStep !== null && f.step >= b.foundStep;
  view.drawFrame(f || null, nxt, pos.frac, v.source, found);
  if (f && !d.markedFirst) { d.markedFirst = true; performance.mark('vigil:first-frame'); firstFrameDrawn(v); }
  if (f) {
    const {timeline} = ui, last = frames[frames.length - 1].step;
    if (Number(timeline.max) !== last) timeline.max = String(last);
    if (Number(timeline.min) !== frames[0].step) timeline.min = String(frames[0].step);
    if (Number(timeline.value) !== f.step) timeline.value = String(f.step);
    const total = v.trial && v.trial.params && v.trial.params.steps ? Number(v.trial.params.steps) : last;
    setText(ui.stepLabel, `step ${f.step} / ${total}`);
    if (ui.banner.hidden === found) ui.banner.hidden = !found;
    if (found) setText(ui.banner, b.foundBefore ? `Source found (before step ${b.foundStep})` : `Source found at step ${b.foundStep}`);
    if (d.idleChart) { d.idleChart.setStep(f.step); d.rssiChart.setStep(f.step); }
    moveRoleCursor(v);
    const idle = b.fIdle[cur], rssi = b.fRssi[cur];
    setText(ui.idleNow, idle !== null && idle !== undefined ? `· ${fmtIdle(idle)} at step ${f.step}` : '');
    setText(ui.rssiNow, rssi !== null && rssi !== undefined ? `· ${rssi.toFixed(1)} at step ${f.step}` : '· none sensed yet');
  }
  const noBack = !f || cur <= 0, noFwd = !f || cur >= frames.length - 1;
  if (ui.backBtn.disabled !== noBack) ui.backBtn.disabled = noBack;
  if (ui.fwdBtn.disabled !== noFwd) ui.fwdBtn.disabled = noFwd;
}

// The idleness scale's labels, after v.frames.idleMax grew.
export function paintRamp(v) {
  const m = v.frames.idleMax;
  if (v.view) v.view.idleMax = m;
  fill(v.ui.rampLabels, h('span', null, '0'), h('span', null, String(Math.round(m / 2))), h('span', null, '\u2265 ' + m));
}

// ------------------------------------------------------------ charts
const fmtDbm = (val) => (val === null || val === undefined ? '' : String(Math.round(val)));

function buildCharts(v, onSeek) {
  const d = v.draw, ui = v.ui;
  if (d.idleChart || v.destroyed) return;
  d.idleChart = timeSeries(ui.idleChartBox, {label: 'mean idleness', color: colorOf('idleness', 'series'), yLabel: 'steps', onSeek});
  d.rssiChart = timeSeries(ui.rssiChartBox, {label: 'best RSSI', color: colorOf('rssi', 'series'), yLabel: 'dBm', fmt: fmtDbm, onSeek});
  ui.rssiChartBox.append(d.rssiEmpty);
  flushCharts(v);
  const f = v.frames.list[v.pos.cur];
  if (f) { d.idleChart.setStep(f.step); d.rssiChart.setStep(f.step); }
}

// The series to the charts now.
export function flushCharts(v) {
  const d = v.draw, b = v.frames;
  d.chartTimer = 0;
  d.lastChart = performance.now();
  paintRoleLanes(v);
  if (!d.idleChart) return;
  d.idleChart.setData(b.xs, b.idleMean);
  d.rssiChart.setData(b.xs, b.teamRssi);
  d.rssiEmpty.hidden = !b.xs.length || b.fRssi.some((x) => x !== null);
}

// The series to the charts at most every CHART_MS.
export function chartsSoon(v) {
  const d = v.draw;
  if (d.chartTimer) return;
  const wait = Math.max(0, CHART_MS - (performance.now() - d.lastChart));
  d.chartTimer = setTimeout(() => flushCharts(v), wait);
}

// ------------------------------------------------------------ the map
// The map view: built as soon as the map is known — from the trial table's
// hint when the viewer was opened from a row, else from GET trial.
export async function setupMap(v, name) {
  const d = v.draw, ui = v.ui;
  if (!name || d.mapName === name) return;
  d.mapName = name;
  const {map, occupancy} = await getMap(name);
  if (v.destroyed) return;
  v.map = map;
  pickSource(v);
  if (map.signal_scale) {
    setText(ui.heatLegend.querySelector('.sig-lo'), `${map.signal_scale.lo_dbm} dBm`);
    setText(ui.heatLegend.querySelector('.sig-hi'), `${map.signal_scale.hi_dbm} dBm`);
  }
  v.view = new MapView(ui.canvas, map, {sources: v.source});
  v.view.idleMax = v.frames.idleMax;
  v.view.setImages({occupancy});
  fitStage(v);
  if (ui.heatToggle.checked) ui.heatToggle.dispatchEvent(new Event('change'));
  drawNow(v);
  performance.mark('vigil:map-ready');
}

// The trial's source (params.source: a name, "x,y", or empty = the map's first).
// Until GET trial answers, the trial table's hint names it, so the first
// frame has its star (and GET trial's answer does not redraw the map).
export function pickSource(v) {
  const {trial, map} = v;
  const name = trial ? ((trial.params || {}).source ?? '') : v.hint.source;
  if (!map || name === undefined || name === null) return;
  const m = /^\s*(-?[\d.]+)\s*,\s*(-?[\d.]+)\s*$/.exec(name || '');
  let source = name ? (map.sources || []).find((s) => s.name === name) || null : (map.sources || [])[0] || null;
  if (!source && m) source = {name: '', x: Number(m[1]), y: Number(m[2])};
  v.source = source;
  // The heat map is a named source's: without one there is nothing to offer.
  const named = !!(source && source.name);
  v.ui.heatToggle.parentElement.hidden = !named;
  if (!named) setText(v.ui.heatNote, 'no signal overlay: the source is not one of the map\u2019s named sources');
  if (v.view) { v.view.setSourceOpt(source); drawNow(v); }
  if (trial) paintInfoSoon(v);
}

// The stage as tall as the map's aspect asks, within the window.
function fitStage(v) {
  const {map, ui} = v;
  if (!map) return;
  const w = ui.stage.clientWidth;
  const aspect = (map.height * map.resolution) / (map.width * map.resolution);
  const least = Math.min(320, Math.round(w * 0.6));   // a phone's stage is not much taller than its map
  const hgt = Math.round(Math.max(least, Math.min(w * aspect + 16, window.innerHeight * 0.68)));
  if (Math.abs(ui.stage.clientHeight - hgt) > 1) ui.stage.style.height = hgt + 'px';
  if (v.view) { v.view.resize(); drawNow(v); }
}

// The tooltip of the robot under the mouse.
function showTip(v, e) {
  const {view, ui} = v, f = v.frames.list[v.pos.cur];
  if (!view || !f) return;
  const {canvas, tip} = ui;
  const rect = canvas.getBoundingClientRect();
  const dpr = canvas.width / rect.width;
  const i = view.robotAt((e.clientX - rect.left) * dpr, (e.clientY - rect.top) * dpr, 12 * dpr);
  const r = i >= 0 ? f.robots[i] : null;
  if (!r) { tip.hidden = true; return; }
  fill(tip,
    h('div', {class: 't-title'}, `Robot ${r.id}: ${robotDoing(r)}`),
    h('div', null, `at (${r.x.toFixed(2)}, ${r.y.toFixed(2)}) m`),
    h('div', null, `RSSI ${r.rssi === null || r.rssi === undefined ? 'none' : r.rssi.toFixed(1) + ' dBm'}` +
      ` · best ${r.best_rssi === null || r.best_rssi === undefined ? 'none' : r.best_rssi.toFixed(1) + ' dBm'}`),
    r.knows_found ? h('div', null, 'knows the source is found') : null);
  tip.hidden = false;
  const x = e.clientX - rect.left, y = e.clientY - rect.top;
  tip.style.left = (x + 14 + tip.offsetWidth > rect.width ? x - 14 - tip.offsetWidth : x + 14) + 'px';
  // Above the pointer; above the found banner (at the stage's bottom) where
  // it would cover it.
  let top = Math.max(0, y - tip.offsetHeight - 8);
  if (!ui.banner.hidden) {
    const b = ui.banner.getBoundingClientRect(), left = parseFloat(tip.style.left);
    const bTop = b.top - rect.top, bLeft = b.left - rect.left, bRight = b.right - rect.left;
    const covers = top + tip.offsetHeight > bTop && left < bRight && left + tip.offsetWidth > bLeft;
    if (covers) top = Math.max(0, bTop - tip.offsetHeight - 8);
  }
  tip.style.top = top + 'px';
}

// What a robot is and does, in the legend's words, once: "patroller,
// patrolling", "searcher, searching", "searcher, returning to patrol".
function robotDoing(r) {
  const doing = {patrol: 'patrolling', search: 'searching', return: 'returning to patrol'}[r.mode] || r.mode;
  return `${r.role}, ${doing}`;
}

// The signal heat map on or off (its image is fetched the first time).
async function toggleHeat(v) {
  const {ui, draw: d} = v;
  ui.heatLegend.hidden = !ui.heatToggle.checked;
  if (!v.view) return;
  if (ui.heatToggle.checked && !d.signalLoaded) {
    const {source} = v;
    if (!source || !source.name) { setText(ui.heatNote, 'no named source for this trial'); return; }
    setText(ui.heatNote, 'loading…');
    try {
      const img = await getSignal(v.map.name, source.name);
      if (v.destroyed) return;
      d.signalLoaded = true;
      v.view.setImages({signal: img});
      setText(ui.heatNote, `source ${source.name}`);
    } catch (e) {
      if (e.name !== 'AbortError') setText(ui.heatNote, 'heat map: ' + e.message);
      return;
    }
  }
  v.view.setHeat(ui.heatToggle.checked);
  drawNow(v);
}
