// A sweep's figures: the two Pareto panels (median normalised idleness vs
// TTF per PM, the front and the knee, the legend, the unit / zoom /
// configurations controls) and the success rate by communication range
// with its algorithm picker. A plain object (newFigures: its elements, its
// charts once built, what it was last given) and functions over it: the
// page puts figureSections into the DOM, buildFigures measures their boxes,
// and paintFigures (with the first report) or makeCharts makes the uPlots;
// paintFigures draws a report; loading reports is results.js's.
// Colours are the algorithms' and markers the distributions' (palette.js),
// the same in both figures and in every sweep.

import {h, fill, setText, errorBox} from '../../dom.js';
import {algorithmName} from '../../format.js';
import {paretoPlot, successChart, algorithmColors, markerIcon, lineIcon} from '../../charts.js';
import {colorOf, shapeOf, dashOf, DISTRIBUTIONS} from '../../palette.js';

// onPick(point): a click on a Pareto marker.
export function newFigures(onPick = null) {
  const fig = {
    onPick,
    err: errorBox('results-error'),
    note: h('div', {class: 'muted', id: 'results-note'}),
    showConfigs: h('input', {type: 'checkbox', id: 'show-configurations'}),
    // Zoomed by default: the medians crowd near the origin on a 0..1 square
    // (the paper crops its axes too); unticked shows the whole 0..1 range.
    zoom: h('input', {type: 'checkbox', id: 'pareto-zoom', checked: true}),
    // The unit of analysis (docs/STATISTICS.md): every trial (the paper's unit
    // for its tests, and the default), or each configuration's repeats
    // aggregated first. The value is the query string /results gets.
    unit: h('select', {id: 'results-unit', 'aria-label': 'unit of analysis'},
      h('option', {value: ''}, 'per trial'),
      h('option', {value: 'unit=configuration'}, 'per configuration (median of repeats)'),
      h('option', {value: 'unit=configuration&aggregate=mean'}, 'per configuration (mean of repeats)')),
    paretoBox: {true: h('div', {id: 'pareto-pm-true', class: 'plot-box', dataset: {points: '0', knee: ''}}),
      false: h('div', {id: 'pareto-pm-false', class: 'plot-box', dataset: {points: '0', knee: ''}})},
    kneeText: {true: h('div', {class: 'plot-caption'}), false: h('div', {class: 'plot-caption'})},
    legend: h('div', {class: 'legend'}),
    successPlots: {true: h('div', {class: 'plot-box'}), false: h('div', {class: 'plot-box'})},
    successCaption: h('div', {class: 'plot-caption', id: 'success-caption'}),
    successLegend: h('div', {class: 'legend', id: 'success-legend'}),
    pmTotals: {},   // pm -> the sweep's trials with it (any state), once known
    successAlgo: h('select', {id: 'success-algorithm', 'aria-label': 'algorithm for the success chart'}),
    plots: null, successCharts: null,   // made by makeCharts
    widths: null, message: '', destroyed: false,   // the boxes' widths; the charts' message
    report: null, configs: null,   // what paintFigures was given last
  };
  fig.successAlgo.addEventListener('change', () => paintSuccess(fig));
  fig.zoom.addEventListener('change', () => paintFigures(fig, fig.report, fig.configs));
  return fig;
}

// The two panels, to go into the page before buildFigures.
export function figureSections(fig) {
  const pmBox = (pm, what) => h('div', null, h('h3', null, `PM = ${pm} `, h('span', {class: 'muted'}, what)),
    fig.paretoBox[pm], fig.kneeText[pm]);
  return [
    h('section', {class: 'panel'},
      h('div', {class: 'panel-head'}, h('h2', null, 'Pareto fronts: idleness vs time to find'),
        fig.note, h('span', {class: 'spacer'}),
        h('span', {class: 'chart-controls'},
          h('label', {title: 'What one value is: a trial, or a configuration (all parameters but the repeat) ' +
            'whose repeats are aggregated first; the figures, tests and success rates all follow'}, 'Unit ', fig.unit),
          h('label', {class: 'check', title: 'Fit both axes to the points instead of 0..1 (or drag a box on a plot; double-click resets)'},
            fig.zoom, 'zoom to the points'),
          h('label', {class: 'check', title: 'Every configuration (all parameters but the repeat) as a faint dot'},
            fig.showConfigs, 'show every configuration'))),
      fig.err,
      h('div', {class: 'grid2'},
        pmBox(true, '(patrollers also measure the signal)'),
        pmBox(false, '(only searchers measure)')),
      fig.legend,
      h('div', {class: 'plot-caption'}, 'Each marker is the median over an algorithm × distribution group, normalised per (map, N): ' +
        '0 = best. Dashed: the Pareto front (outlined markers); black ring: the knee (front point nearest the origin). ' +
        'Hover a marker for its bootstrap rates and raw medians; click it to list its trials below; drag a box to zoom, double-click to reset.')),
    h('section', {class: 'panel'},
      h('div', {class: 'panel-head'}, h('h2', null, 'Search success rate by communication range'),
        h('span', {class: 'spacer'}), h('label', {class: 'chart-controls'}, 'Algorithm', fig.successAlgo)),
      h('div', {id: 'success-chart', class: 'grid2'},
        h('div', null, h('h3', null, 'PM = true'), fig.successPlots.true),
        h('div', null, h('h3', null, 'PM = false'), fig.successPlots.false)),
      fig.successLegend,
      fig.successCaption),
  ];
}

// Measures the charts' boxes (they are in the page now: one layout of the
// page for the four, not one per chart). The charts are made by the first
// paintFigures with a report or by makeCharts, whichever comes first: a
// report in hand then is drawn with each chart's first uPlot commit, not
// after an empty one. Until then the boxes keep the charts' heights, so
// nothing moves when they go in.
export function buildFigures(fig) {
  const w = (box) => box.clientWidth;
  fig.widths = {pareto: {true: w(fig.paretoBox.true), false: w(fig.paretoBox.false)},
    success: {true: w(fig.successPlots.true), false: w(fig.successPlots.false)}};
  fig.message = 'Loading results\u2026';
  for (const pm of [true, false]) {
    fig.paretoBox[pm].style.minHeight = PARETO_HEIGHT + 'px';
    fig.successPlots[pm].style.minHeight = SUCCESS_HEIGHT + 'px';
  }
}

const PARETO_HEIGHT = 420, SUCCESS_HEIGHT = 300;

// Makes the charts (once; after buildFigures), showing the figures' message.
export function makeCharts(fig) {
  if (fig.plots || fig.destroyed || !fig.widths) return;
  const {pareto: pw, success: sw} = fig.widths;
  fig.plots = {true: paretoPlot(fig.paretoBox.true, {onPick: fig.onPick, width: pw.true, height: PARETO_HEIGHT}),
    false: paretoPlot(fig.paretoBox.false, {onPick: fig.onPick, width: pw.false, height: PARETO_HEIGHT})};
  fig.successCharts = {true: successChart(fig.successPlots.true, {width: sw.true, height: SUCCESS_HEIGHT}),
    false: successChart(fig.successPlots.false, {width: sw.false, height: SUCCESS_HEIGHT})};
  for (const pm of [true, false]) {
    fig.paretoBox[pm].style.minHeight = '';
    fig.successPlots[pm].style.minHeight = '';
  }
  figuresMessage(fig, fig.message);
}

const allCharts = (fig) => [...Object.values(fig.plots), ...Object.values(fig.successCharts)];

// The same message on every chart ('' clears it); kept for charts not yet
// made.
export function figuresMessage(fig, text) {
  fig.message = text;
  if (fig.plots) for (const c of allCharts(fig)) c.message(text);
}

export function destroyFigures(fig) {
  fig.destroyed = true;
  if (fig.plots) for (const c of allCharts(fig)) c.destroy();
}

// report: /results' report (null: none yet); configs: /configurations'
// list, or null.
export function paintFigures(fig, report, configs) {
  fig.report = report;
  fig.configs = configs;
  if (!report || !fig.widths) return;
  makeCharts(fig);
  const colors = algorithmColors(algorithmsOf(report));
  for (const pm of [true, false]) paintPareto(fig, pm);
  paintLegend(fig, colors);
  pickAlgorithms(fig);
  paintSuccess(fig);
}

function algorithmsOf(rep) {
  return [...new Set([...(rep.points || []), ...(rep.success || [])].map((p) => p.algorithm))];
}

// The sweep's trials per PM value (from GET /trials' counts): a PM value
// with none gets "no trials with PM = ..." rather than "none finished yet".
// Only a count of zero changes what is shown (noTrials), so only a count
// that becomes or stops being zero repaints.
export function setPmTotals(fig, totals) {
  const changed = Object.entries(totals).some(([pm, n]) => (fig.pmTotals[pm] === 0) !== (n === 0));
  Object.assign(fig.pmTotals, totals);
  if (changed && fig.report) paintFigures(fig, fig.report, fig.configs);
}

// An empty plot: none yet, or (the note is final: the sweep has ended and
// the report holds all it did) none at all.
function noTrials(fig, pm) {
  if (fig.pmTotals[pm] === 0) return `This sweep has no trials with PM = ${pm}.`;
  return fig.note.dataset.final === 'true'
    ? `No done trials with PM = ${pm} in this sweep.` : `No finished trials with PM = ${pm} yet.`;
}

function paintPareto(fig, pm) {
  const pts = (fig.report.points || []).filter((p) => p.pm === pm);
  const cf = fig.showConfigs.checked && fig.configs ? fig.configs.filter((c) => c.pm === pm) : null;
  fig.plots[pm].update({points: pts, configs: cf, pm, zoom: fig.zoom.checked});
  fig.plots[pm].message(pts.length ? '' : noTrials(fig, pm));
  const knee = pts.find((p) => p.knee);
  setText(fig.kneeText[pm], knee
    ? `Knee: ${algorithmName(knee.algorithm)} · ${knee.distribution} — knee in ${(100 * knee.knee_rate).toFixed(0)}% ` +
      `of bootstrap samples, on the front in ${(100 * knee.pareto_rate).toFixed(0)}%.`
    : (pts.length ? 'No knee.' : noTrials(fig, pm)));
}

function paintLegend(fig, colors) {
  fill(fig.legend,
    h('span', {class: 'group-label'}, 'Algorithm'),
    [...colors].map(([a, c]) => h('span', {class: 'item', dataset: {algorithm: a, color: c}},
      h('span', {class: 'swatch', style: {background: c}}), algorithmName(a))),
    h('span', {class: 'group-label', style: {marginLeft: '12px'}}, 'Distribution'),
    DISTRIBUTIONS.map((d) => h('span', {class: 'item', dataset: {distribution: d, shape: shapeOf(d)}}, markerIcon(shapeOf(d), '#52606d'), d)),
    h('span', {class: 'item', style: {marginLeft: '12px'}}, h('span', {class: 'line-swatch'}), 'Pareto front'),
    h('span', {class: 'item'}, h('span', {class: 'swatch', style: {border: '2px solid #000', borderRadius: '50%', background: 'transparent'}}), 'knee'));
}

// The success chart's picker follows the report's algorithms (PSO first
// picked: the only one whose search depends on communication; a sweep of
// one algorithm picks that one, drawn in its colour).
function pickAlgorithms(fig) {
  const sel = fig.successAlgo;
  const algos = [...algorithmColors((fig.report.success || []).map((r) => r.algorithm)).keys()];
  if (sel.options.length !== algos.length + 1) {
    const first = algos.includes('pso') ? 'pso' : (algos.length === 1 ? algos[0] : '');
    const keep = sel.options.length > 1 ? sel.value : first;
    fill(sel, h('option', {value: ''}, 'all algorithms (pooled)'),
      algos.map((a) => h('option', {value: a}, algorithmName(a))));
    sel.value = algos.includes(keep) ? keep : '';
  }
}

function paintSuccess(fig) {
  const {report} = fig;
  if (!report || !fig.successCharts) return;
  const a = fig.successAlgo.value;
  const rows = (report.success || []).filter((r) => !a || r.algorithm === a);
  const color = a ? colorOf(a) : colorOf('pooled', 'series');
  const what = a ? algorithmName(a) : 'all algorithms pooled';
  const shown = new Set();
  for (const pm of [true, false]) {
    const mine = rows.filter((r) => r.pm === pm);
    fig.successCharts[pm].update(mine, {color, pm, what});
    fig.successCharts[pm].message(mine.length ? '' : noTrials(fig, pm));
    for (const r of mine) shown.add(r.distribution);
  }
  fill(fig.successLegend,
    h('span', {class: 'group-label'}, what),
    DISTRIBUTIONS.filter((d) => shown.has(d)).map((d) => h('span', {class: 'item', dataset: {distribution: d, shape: shapeOf(d), color}},
      lineIcon(shapeOf(d), dashOf(d), color), d)));
  const byConfig = report.unit === 'configuration';
  setText(fig.successCaption,
    (a ? `${algorithmName(a)} only` : `All algorithms pooled (${byConfig ? 'configurations' : 'trials'} and finds summed)`) +
    (byConfig ? ': share of configurations whose source was found in more than half of their repeats, per distribution. '
      : ': share of trials whose source was found, per distribution. ') +
    (a === 'pso' ? 'PSO is the only algorithm whose search depends on communication. ' : '') +
    'Hover for counts.');
}
