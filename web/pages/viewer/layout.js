// The viewer's page structure: the DOM (built once, its elements kept in
// one plain object `ui` that the other viewer modules write to), the trial
// details panel, the status line, the error and notice boxes, and the work
// that waits for the first frame. Everything here is DOM; nothing here
// knows how frames arrive or are played.
//
// What can wait until the first frame is on screen (the charts; the
// trial's details while a replay is starting) runs two animation frames
// after it, or after DEFER_MS without one: building two uPlots costs a
// layout and tens of milliseconds, and the details panel a layout, that
// would otherwise stand before the first frame.

import {api} from '../../api.js';
import {h, fill, setText, errorBox, stateBadge} from '../../dom.js';
import {fmtIdle, fmtInt, fmtNum, algorithmName} from '../../format.js';
import {ROBOT_COLORS, ROBOT_LEGEND, rampCss, SIGNAL_CSS} from '../../map_draw.js';
import {roleLanesBox, paintRoleLanes} from './role_lanes.js';

// 1× is one simulated step (one second) per second.
export const SPEEDS = ['0.25', '0.5', '1', '2', '4', '8', '16', '32', '64', '128', '256'];
export const DEFAULT_SPEED = '16';
// Work that can wait for the first frame waits for it at most this long.
const DEFER_MS = 600;

const legendItem = (color, text, shape = 'dot') => h('div', {class: 'item'},
  shape === 'dot' ? h('span', {class: 'swatch', style: {background: color, borderRadius: '50%'}})
    : shape === 'line' ? h('span', {style: {width: '16px', borderTop: `2px solid ${color}`, opacity: 0.6}})
      : shape === 'cross' ? h('span', {style: {fontWeight: 700, color, width: '12px', textAlign: 'center'}}, '×')
        : h('span', {style: {color: '#ca8a04', width: '12px', textAlign: 'center'}}, '★'),
  text);

// Builds the viewer's page into root; returns its elements.
export function buildLayout(root, sweepId, index) {
  const ui = {
    status: h('span', {id: 'viewer-status'}, 'loading'),
    detail: h('span', {class: 'muted', id: 'viewer-detail'}),
    viewerErr: h('div', {id: 'viewer-error', class: 'error-box', role: 'alert', hidden: true}),
    viewerNotice: h('div', {id: 'viewer-notice', class: 'notice-box', role: 'status', hidden: true}),
    pageErr: errorBox('trial-load-error'),
    canvas: h('canvas', {id: 'map-canvas', role: 'img',
      'aria-label': 'the trial on its map: the patrol graph\u2019s nodes coloured by idleness, the robots coloured by role and mode, the source as a star; the step is under it'}),
    banner: h('div', {class: 'found-banner', hidden: true}),
    tip: h('div', {class: 'tooltip', hidden: true}),
    playBtn: h('button', {id: 'play-toggle', type: 'button', title: 'Play / pause (space)', disabled: true}, '▶ Play'),
    backBtn: h('button', {id: 'step-back', type: 'button', title: 'One step back (←)', disabled: true}, '‹'),
    fwdBtn: h('button', {id: 'step-forward', type: 'button', title: 'One step forward (→)', disabled: true}, '›'),
    speedSel: h('select', {id: 'speed-select', title: 'Playback speed: 1× = one simulated second (one step) per second (− / + keys)'},
      SPEEDS.map((s) => h('option', {value: s, selected: s === DEFAULT_SPEED}, s + '×')),
      h('option', {value: 'custom', hidden: true}, 'custom')),
    playInSecs: h('input', {id: 'play-in-seconds', type: 'number', min: 1, max: 3600, step: 1, value: 10,
      class: 'narrow', 'aria-label': 'seconds to play the range in'}),
    playInBtn: h('button', {id: 'play-in', type: 'button', class: 'small', disabled: true,
      title: 'Play the range (the whole trial when no range is set) in this many seconds'}, 'Play in'),
    rangeFrom: h('input', {id: 'range-from', type: 'number', min: 0, step: 1, class: 'narrow', placeholder: 'first',
      'aria-label': 'range: first step'}),
    rangeTo: h('input', {id: 'range-to', type: 'number', min: 0, step: 1, class: 'narrow', placeholder: 'last',
      'aria-label': 'range: last step'}),
    loopToggle: h('input', {id: 'loop-toggle', type: 'checkbox'}),
    timeline: h('input', {id: 'timeline', type: 'range', min: 0, max: 0, step: 1, value: 0, disabled: true, 'aria-label': 'step'}),
    stepLabel: h('span', {id: 'step-label'}, 'step —'),
    followBtn: h('button', {id: 'follow-live', type: 'button', hidden: true, class: 'small'}, 'Follow live'),
    replayBtn: h('button', {id: 'replay-now', type: 'button', hidden: true, class: 'small'}, 'Replay from the start'),
    heatToggle: h('input', {type: 'checkbox', id: 'heat-toggle'}),
    heatNote: h('span', {class: 'muted'}),
    idleChartBox: h('div', {id: 'idleness-chart', class: 'plot-box'}),
    rssiChartBox: h('div', {id: 'rssi-chart', class: 'plot-box'}),
    idleNow: h('span', {class: 'muted'}),
    rssiNow: h('span', {class: 'muted'}),
    info: h('dl', {class: 'kv'}),
    outcomeBox: h('div'),
    allParams: h('tbody'),
    patrolLegend: h('div', {class: 'muted', id: 'patrol-legend'}),
    rampLabels: h('div', {class: 'ramp-labels', id: 'idle-scale'}, h('span', null, '0'), h('span', null, '…')),
    heatLegend: h('div', {hidden: true},
      h('div', {class: 'ramp', style: {background: SIGNAL_CSS}}),
      h('div', {class: 'ramp-labels'}, h('span', {class: 'sig-lo'}, '−90 dBm'), h('span', {class: 'sig-hi'}, '−20 dBm'))),
    title: h('h1', {id: 'trial-title'}, `Trial ${index}`),
  };
  ui.stage = h('div', {class: 'map-stage viewer'}, ui.canvas, ui.banner, ui.tip);
  root.append(
    h('div', {class: 'crumbs'}, h('a', {href: '#/sweeps'}, 'Sweeps'), ' / ',
      h('a', {href: `#/sweeps/${sweepId}`}, `sweep ${sweepId}`), ' / ', `trial ${index}`),
    ui.pageErr,
    ui.layoutEl = h('div', {class: 'viewer-layout'},
      h('div', null,
        h('section', {class: 'panel'},
          h('div', {class: 'status-line'}, ui.title, h('span', {style: {flex: 1}}),
            ui.status, ui.detail, ui.followBtn, ui.replayBtn),
          ui.viewerErr,
          ui.viewerNotice,
          ui.stage,
          h('div', {class: 'timeline'}, ui.playBtn, ui.backBtn, ui.fwdBtn,
            h('label', {for: 'speed-select', class: 'sr-only'}, 'Speed'), ui.speedSel, ui.timeline, ui.stepLabel),
          h('div', {class: 'timeline range-controls'},
            h('span', {class: 'muted'}, 'Steps'), ui.rangeFrom, '–', ui.rangeTo,
            h('label', {class: 'check', title: 'Start the range again at its end (L)'}, ui.loopToggle, 'loop'),
            h('span', {class: 'nowrap'}, ui.playInBtn, ' ', ui.playInSecs, h('span', {class: 'muted'}, ' s')),
            h('span', {class: 'spacer'}),
            h('span', {class: 'muted key-help', id: 'viewer-keys'},
              'Keys: Space play/pause · ← or , one frame back · → or . one forward · Home / End · − / + speed · L loop'))),
        roleLanesBox(ui),
        h('div', {class: 'mini-charts'},
          h('section', {class: 'panel'}, h('h2', {class: 'h3'}, 'Mean node idleness (steps) ', ui.idleNow), ui.idleChartBox),
          h('section', {class: 'panel'}, h('h2', {class: 'h3'}, 'Team\u2019s best RSSI (dBm) ', ui.rssiNow), ui.rssiChartBox))),
      h('aside', {class: 'side'},
        h('section', {class: 'panel'},
          h('h2', {class: 'h3'}, 'Trial'), ui.info, ui.outcomeBox,
          h('details', {style: {marginTop: '10px'}}, h('summary', {class: 'muted'}, 'All parameters'),
            h('table', {class: 'data compact'}, ui.allParams))),
        h('section', {class: 'panel'},
          h('h2', {class: 'h3'}, 'Layers'),
          h('label', {class: 'check'}, ui.heatToggle, 'signal heat map'), h('div', null, ui.heatNote), ui.heatLegend,
          h('h3', null, 'Legend'),
          h('div', {class: 'legend-col'},
            ROBOT_LEGEND.map(([k, text]) => legendItem(ROBOT_COLORS[k], text)),
            legendItem('#475569', 'robot \u2192 its goal', 'line'),
            legendItem('#475569', 'robot\u2019s best estimate of the source', 'cross'),
            legendItem('#facc15', 'the source', 'star')),
          ui.patrolLegend,
          h('h3', null, 'Node idleness (steps since visited)'),
          h('div', {class: 'ramp', style: {background: rampCss()}}), ui.rampLabels))));
  return ui;
}

// ------------------------------------------------------------ status
export function setStatus(ui, text, cls = '') {
  setText(ui.status, text);
  ui.status.className = cls;
}

export function fail(ui, msg, ...more) {
  ui.viewerErr.hidden = false;
  fill(ui.viewerErr, msg, ...more);
}

// What the user should know that is not an error (null hides it).
export function notice(ui, ...content) {
  ui.viewerNotice.hidden = content[0] === null;
  fill(ui.viewerNotice, ...(content[0] === null ? [] : content));
}

// The stored and the replayed outcome side by side, differences marked.
export function outcomeTable(o) {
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

// ------------------------------------------------------------ info
// The details panel from v.trial, v.source and what the frames found.
export function paintInfo(v) {
  const {trial, ui} = v;
  if (!trial) return;
  const p = trial.params || {};
  const r = trial.result;
  const {source} = v, {signalStep, foundStep, foundBefore} = v.frames;
  const dd = (k, val) => [h('dt', null, k), h('dd', null, val)];
  fill(ui.info,
    dd('state', stateBadge(trial.state)),
    dd('map', p.map || '—'),
    dd('N robots', p.n ?? '—'),
    dd('k searchers', p.k ?? '—'),
    dd('algorithm', algorithmName(p.algorithm || '—')),
    dd('patrol', p.patrol || '—'),
    dd('comm. range', p.comm_range ? p.comm_range + (p.comm_range === 'global' ? '' : ' m') : '—'),
    dd('PM', p.pm ?? '—'),
    dd('roles', p.roles ? p.roles + roleConfig(p) : '—'),
    dd('source', source ? source.name || `(${source.x}, ${source.y})` : (p.source || '—')),
    dd('seed', p.seed ?? '—'),
    dd('worker', workerName(v)),
    dd('attempts', String(trial.attempts ?? '—')),
    signalStep !== null ? dd('signal on', 'step ' + signalStep) : null,
    foundStep !== null ? dd('found at', (foundBefore ? 'before step ' : 'step ') + foundStep) : null);
  fill(ui.outcomeBox, r ? h('dl', {class: 'kv', style: {marginTop: '10px'}},
    dd('idleness', fmtIdle(r.idleness) + ' steps'),
    dd('TTF', fmtInt(r.ttf) + ' steps'),
    dd('found', String(r.found)),
    r.visit_idleness != null ? dd('visit idleness', fmtIdle(r.visit_idleness) + ' steps (worst node ' +
      fmtIdle(r.visit_idleness_worst) + ', sd ' + fmtIdle(r.visit_idleness_sd) + ', max ' + fmtIdle(r.visit_idleness_max) + ')') : null,
    r.interference != null ? dd('interference', fmtInt(r.interference) + ' robot-steps') : null,
    r.role_switches != null ? dd('role switches', fmtInt(r.role_switches)) : null,
    r.robot_search_steps ? dd('search time', searchTime(r.robot_search_steps)) : null) : null);
  paintRoleLanes(v);
  setText(ui.patrolLegend, p.patrol ? `patrollers patrol with ${p.patrol}` : '');
  fill(ui.allParams, Object.keys(p).sort().map((k) => h('tr', null, h('td', null, k), h('td', {class: 'num'}, String(p[k])))));
  setText(ui.title, `Trial ${v.index}` + (p.algorithm ? ` · ${algorithmName(p.algorithm)}, N = ${p.n}, k = ${p.k}` : ''));
}

// The role policy's own parameters, as they differ by policy.
const ROLE_PARAMS = {
  'give-up': ['give_up_after'],
  recruit: ['recruit_rssi', 'recruit_cap'],
  threshold: ['threshold_signal', 'threshold_idleness', 'role_period'],
  'threshold-learn': ['threshold_signal', 'threshold_idleness', 'threshold_learning', 'role_period'],
};
function roleConfig(p) {
  const names = ROLE_PARAMS[p.roles] || [];
  const set = names.filter((k) => p[k] !== undefined).map((k) => `${k} ${p[k]}`);
  return set.length ? ` (${set.join(', ')})` : '';
}

// Per robot steps in search mode: their mean and largest.
function searchTime(steps) {
  if (!steps.length) return '—';
  const sum = steps.reduce((a, b) => a + b, 0);
  return `mean ${fmtInt(Math.round(sum / steps.length))}, max ${fmtInt(Math.max(...steps))} steps per robot`;
}

// GET trial names the worker by its id, the trial table by its name (as
// vigil-worker --name gave it): the details show the name, read from the
// trial's row of GET /trials, so both say the same. '…' until it is known.
function workerName(v) {
  const id = v.trial.worker, w = v.worker;
  if (!id) return '—';
  if (w.id === id) return w.name;
  if (w.asking !== id) {
    w.asking = id;
    const filter = encodeURIComponent(`index=${v.index}`);
    api(`/api/v1/sweeps/${v.sweepId}/trials?page_size=1&filter=${filter}`, {signal: v.signal}).then((res) => {
      const row = (res.trials || [])[0];
      Object.assign(w, {id, name: (row && row.worker) || String(id), asking: null});
      if (!v.destroyed) paintInfo(v);
    }).catch(() => { w.asking = null; });
  }
  return '…';
}

// The details, now or (a replay whose first frame is on its way) after it.
export function paintInfoSoon(v) {
  const later = v.later;
  if (v.mode !== 'replay' || v.frames.list.length || later.shown) { paintInfo(v); return; }
  if (later.infoQueued) return;
  later.infoQueued = true;
  afterFirstFrame(v, () => { later.infoQueued = false; paintInfo(v); });
}

// ------------------------------------------------------------ deferred
export function newDeferred() {
  return {fns: [], shown: false, queued: false, infoQueued: false, fallback: 0};
}

export function startDeferred(v) {
  v.later.fallback = setTimeout(() => runDeferred(v), DEFER_MS);
}

export function stopDeferred(v) {
  clearTimeout(v.later.fallback);
}

export function afterFirstFrame(v, fn) {
  if (v.later.shown) fn(); else v.later.fns.push(fn);
}

// Called when the first frame has been drawn.
export function firstFrameDrawn(v) {
  if (v.later.queued) return;
  v.later.queued = true;
  requestAnimationFrame(() => requestAnimationFrame(() => setTimeout(() => runDeferred(v), 0)));
}

function runDeferred(v) {
  const later = v.later;
  if (later.shown || v.destroyed) return;
  later.shown = true;
  clearTimeout(later.fallback);
  for (const fn of later.fns.splice(0)) {
    try { fn(); } catch (e) { console.warn(e); }
  }
}
