// The page's plots, all on uPlot (web/vendor/uplot): the Pareto scatter per
// PM, success rate by communication range, and the viewer's small time
// series. uPlot draws axes, grid and scales; the scatter's markers, front
// and knee ring are drawn in its draw hook with u.valToPos, because uPlot's
// own series are lines over one shared x array. Each chart is built once and
// then fed with setData / a moved cursor line, never rebuilt per update.
// Colours and marker shapes come from palette.js by name (colour: the
// algorithm; shape: the distribution), so they mean the same everywhere.
// Each chart's canvas is an image to screen readers (role="img" and a label
// saying what it shows), and the numbers it draws are in a visually hidden
// table beside it.

import uPlot from './vendor/uplot/uPlot.esm.js';
import {h, fill} from './dom.js';
import {algorithmName, fmtNorm, fmtPct, fmtInt, isNum} from './format.js';
import {colorOf, namedColors, shapeOf, dashOf, DISTRIBUTIONS} from './palette.js';

// The algorithms given, each with its fixed colour (palette.js), in a
// fixed order for legends and pickers: the named ones first, as palette.js
// lists them, then the others by name.
export function algorithmColors(algorithms) {
  const known = namedColors('algorithm').map(([a]) => a);
  const list = [...new Set(algorithms)].sort((a, b) => {
    const ia = known.indexOf(a), ib = known.indexOf(b);
    return (ia < 0 ? 99 : ia) - (ib < 0 ? 99 : ib) || String(a).localeCompare(String(b));
  });
  return new Map(list.map((a) => [a, colorOf(a)]));
}

// Traces a marker of `shape` centred at (x, y) with radius r.
export function markerPath(ctx, shape, x, y, r) {
  ctx.beginPath();
  switch (shape) {
    case 'square': ctx.rect(x - r * 0.85, y - r * 0.85, r * 1.7, r * 1.7); break;
    case 'triangle':
      ctx.moveTo(x, y - r * 1.1); ctx.lineTo(x + r, y + r * 0.75); ctx.lineTo(x - r, y + r * 0.75); ctx.closePath(); break;
    case 'triangle-down':
      ctx.moveTo(x, y + r * 1.1); ctx.lineTo(x + r, y - r * 0.75); ctx.lineTo(x - r, y - r * 0.75); ctx.closePath(); break;
    case 'diamond':
      ctx.moveTo(x, y - r * 1.2); ctx.lineTo(x + r, y); ctx.lineTo(x, y + r * 1.2); ctx.lineTo(x - r, y); ctx.closePath(); break;
    default: ctx.arc(x, y, r, 0, 2 * Math.PI);
  }
}

// A little canvas with one marker, for legends (its text says what it is:
// the canvas is hidden from screen readers).
export function markerIcon(shape, color, size = 14) {
  const c = h('canvas', {width: size * 2, height: size * 2, 'aria-hidden': 'true', style: {width: size + 'px', height: size + 'px'}});
  const ctx = c.getContext('2d');
  ctx.scale(2, 2);
  markerPath(ctx, shape, size / 2, size / 2, size * 0.32);
  ctx.fillStyle = color;
  ctx.fill();
  ctx.strokeStyle = '#fff';
  ctx.lineWidth = 1;
  ctx.stroke();
  return c;
}

// A legend icon for a line series: a short line in its dash with its marker.
export function lineIcon(shape, dash, color, width = 34, size = 14) {
  const c = h('canvas', {width: width * 2, height: size * 2, 'aria-hidden': 'true', style: {width: width + 'px', height: size + 'px'}});
  const ctx = c.getContext('2d');
  ctx.scale(2, 2);
  ctx.beginPath();
  ctx.moveTo(1, size / 2);
  ctx.lineTo(width - 1, size / 2);
  ctx.setLineDash(dash);
  ctx.strokeStyle = color;
  ctx.lineWidth = 2;
  ctx.stroke();
  ctx.setLineDash([]);
  markerPath(ctx, shape, width / 2, size / 2, size * 0.3);
  ctx.fillStyle = color;
  ctx.fill();
  ctx.strokeStyle = '#fff';
  ctx.lineWidth = 1;
  ctx.stroke();
  return c;
}

// The chart's canvas as an image with a label, and a visually hidden table
// of its numbers next to it; returns describe(label, caption, head, rows).
function accessible(container, u) {
  const canvas = u.ctx.canvas;
  canvas.setAttribute('role', 'img');
  const table = h('table');
  container.appendChild(h('div', {class: 'sr-only'}, table));
  return (label, caption, head, rows) => {
    canvas.setAttribute('aria-label', label);
    fill(table, h('caption', null, caption),
      h('thead', null, h('tr', null, head.map((c) => h('th', {scope: 'col'}, c)))),
      h('tbody', null, rows.map((r) => h('tr', null, r.map((c) => h('td', null, c))))));
  };
}

const AXIS = {
  stroke: '#52606d',
  grid: {stroke: '#eceff3', width: 1},
  ticks: {stroke: '#dfe3e8', width: 1, size: 4},
  font: '11px system-ui, sans-serif',
  labelFont: '600 12px system-ui, sans-serif',
};

// A message over a chart ("Loading…", "No finished trials yet"); '' hides it.
function overlay(container) {
  const el = h('div', {class: 'plot-empty', hidden: true});
  container.appendChild(el);
  return (text) => { el.hidden = !text; el.textContent = text || ''; };
}

// Keeps a chart as wide as its container (`width`: the width it was made
// with, so the observer's first call, of the same width, draws nothing).
function autoSize(container, u, height, width = 0) {
  let last = width;
  const ro = new ResizeObserver(() => {
    const w = Math.floor(container.clientWidth);
    if (w > 0 && w !== last) { last = w; u.setSize({width: w, height}); }
  });
  ro.observe(container);
  return ro;
}

// ---------------------------------------------------------------- Pareto

// The Pareto scatter of one PM. update({points, configs, pm}) redraws;
// points are the report's points of this PM, configs (or null) the
// configurations of this PM as faint dots. onPick(point): a click on a
// marker (the nearest within 14 px).
// width: the container's width when the caller has read it already (one
// layout for several charts); else it is read here.
export function paretoPlot(container, {height = 420, onPick = null, width = container.clientWidth} = {}) {
  let pts = [], front = [], configs = null, knee = null, zoom = false;
  const colors = {get: (a) => colorOf(a)};
  const tip = h('div', {class: 'tooltip', hidden: true});

  // The axis range: 0..1, or (zoom) the points' extent with a margin.
  function bounds(key, ckey) {
    if (!zoom || !pts.length) return [-0.02, 1.02];
    let lo = Infinity, hi = -Infinity;
    for (const p of pts) if (isNum(p[key])) { lo = Math.min(lo, p[key]); hi = Math.max(hi, p[key]); }
    if (configs) for (const c of configs) if (isNum(c[ckey])) { lo = Math.min(lo, c[ckey]); hi = Math.max(hi, c[ckey]); }
    if (!(hi >= lo)) return [-0.02, 1.02];
    // At least 0.05 wide, centred on the points: a single point (a sweep's
    // first results) would otherwise get ticks closer than their labels'
    // three decimals ("0.006 0.006 0.006").
    const MIN_SPAN = 0.05;
    if (hi - lo < MIN_SPAN) {
      const mid = (lo + hi) / 2;
      lo = Math.max(0, mid - MIN_SPAN / 2);
      hi = Math.min(1, lo + MIN_SPAN);
      lo = Math.min(lo, hi - MIN_SPAN);
    }
    const span = hi - lo;
    const pad = span * 0.08;
    return [Math.max(-span * 0.04, lo - pad), Math.min(1.02, hi + pad)];
  }

  function draw(u) {
    const ctx = u.ctx;
    const {left, top, width, height: hh} = u.bbox;
    const px = (v) => u.valToPos(v, 'x', true);
    const py = (v) => u.valToPos(v, 'y', true);
    const dpr = uPlot.pxRatio;
    ctx.save();
    ctx.beginPath();
    ctx.rect(left, top, width, hh);
    ctx.clip();
    if (configs) {
      for (const c of configs) {
        if (!isNum(c.idleness) || !isNum(c.ttf)) continue;
        ctx.fillStyle = colors.get(c.algorithm) || '#888';
        ctx.globalAlpha = 0.16;
        ctx.fillRect(px(c.idleness) - 1.5 * dpr, py(c.ttf) - 1.5 * dpr, 3 * dpr, 3 * dpr);
      }
      ctx.globalAlpha = 1;
    }
    if (front.length > 1) {
      ctx.beginPath();
      front.forEach((p, i) => {
        const x = px(p.median_idleness), y = py(p.median_ttf);
        if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y);
      });
      ctx.setLineDash([6 * dpr, 4 * dpr]);
      ctx.strokeStyle = '#334155';
      ctx.lineWidth = 1.5 * dpr;
      ctx.stroke();
      ctx.setLineDash([]);
    }
    for (const p of pts) {
      const x = px(p.median_idleness), y = py(p.median_ttf);
      markerPath(ctx, shapeOf(p.distribution), x, y, 6 * dpr);
      ctx.fillStyle = colors.get(p.algorithm) || '#888';
      ctx.globalAlpha = p.pareto ? 1 : 0.55;
      ctx.fill();
      ctx.globalAlpha = 1;
      ctx.lineWidth = (p.pareto ? 1.5 : 1) * dpr;
      ctx.strokeStyle = p.pareto ? '#111827' : '#ffffff';
      ctx.stroke();
    }
    if (knee) {
      ctx.beginPath();
      ctx.arc(px(knee.median_idleness), py(knee.median_ttf), 13 * dpr, 0, 2 * Math.PI);
      ctx.strokeStyle = '#000000';
      ctx.lineWidth = 2.5 * dpr;
      ctx.stroke();
    }
    ctx.restore();
  }

  function nearest(u, left, top) {
    let best = null, bd = 14 * 14;
    for (const p of pts) {
      const dx = u.valToPos(p.median_idleness, 'x') - left, dy = u.valToPos(p.median_ttf, 'y') - top;
      const d = dx * dx + dy * dy;
      if (d < bd) { bd = d; best = p; }
    }
    return best;
  }

  function hover(u) {
    const {left, top} = u.cursor;
    if (left === undefined || left < 0 || !pts.length) { tip.hidden = true; return; }
    const best = nearest(u, left, top);
    if (!best) { tip.hidden = true; return; }
    fill(tip,
      h('div', {class: 't-title'}, `${algorithmName(best.algorithm)} · ${best.distribution}`),
      h('div', null, `trials ${fmtInt(best.trials)}`),
      h('div', null, `median idleness ${fmtNorm(best.median_idleness)} · median TTF ${fmtNorm(best.median_ttf)}`),
      isNum(best.raw_idleness) ? h('div', null, `raw: median idleness ${best.raw_idleness.toFixed(2)} steps · median TTF ${fmtInt(best.raw_ttf)} steps`) : null,
      onPick ? h('div', {class: 'muted'}, 'click: show these trials in the table') : null,
      h('div', null, `P(front) = ${fmtNorm(best.pareto_rate)} · P(knee) = ${fmtNorm(best.knee_rate)}`),
      h('div', null, (best.pareto ? 'on the Pareto front' : 'not on the front') + (best.knee ? ' · knee' : '')),
      h('div', null, `within ${algorithmName(best.algorithm)}: P(front) = ${fmtNorm(best.algorithm_pareto_rate)}, ` +
        `P(knee) = ${fmtNorm(best.algorithm_knee_rate)}` + (best.algorithm_knee ? ' (its knee)' : '')));
    tip.hidden = false;
    const x = u.valToPos(best.median_idleness, 'x'), y = u.valToPos(best.median_ttf, 'y');
    const ow = u.over.clientWidth;
    const tw = tip.offsetWidth, th = tip.offsetHeight;
    tip.style.left = (x + 14 + tw > ow ? x - 14 - tw : x + 14) + 'px';
    tip.style.top = Math.max(0, Math.min(y - th / 2, u.over.clientHeight - th)) + 'px';
  }

  const u = new uPlot({
    width: Math.max(300, width || 500),
    height,
    legend: {show: false},
    cursor: {drag: {x: true, y: true, uni: 20, setScale: true}, points: {show: false}, x: false, y: false},
    scales: {x: {time: false, range: () => bounds('median_idleness', 'idleness')},
      y: {range: () => bounds('median_ttf', 'ttf')}},
    axes: [
      {...AXIS, label: 'median normalised idleness (0 = best)', labelSize: 22, size: 40},
      {...AXIS, label: 'median normalised TTF (0 = best)', labelSize: 22, size: 46},
    ],
    series: [{}, {label: 'y', show: true, stroke: 'transparent', points: {show: false}}],
    hooks: {draw: [draw], setCursor: [hover]},
  }, [[0, 1], [null, null]], container);
  u.over.appendChild(tip);
  u.over.addEventListener('mouseleave', () => { tip.hidden = true; });
  // A click, not the end of a zoom drag (uPlot moves the select box then).
  let downAt = null;
  u.over.addEventListener('mousedown', (e) => { downAt = [e.clientX, e.clientY]; });
  u.over.addEventListener('click', (e) => {
    if (!onPick || !downAt || Math.hypot(e.clientX - downAt[0], e.clientY - downAt[1]) > 4) return;
    const r = u.over.getBoundingClientRect();
    const p = nearest(u, e.clientX - r.left, e.clientY - r.top);
    if (p) onPick(p);
  });
  const ro = autoSize(container, u, height, u.width);
  const message = overlay(container);
  const describe = accessible(container, u);

  return container.vigilPlot = {
    message,
    // The canvas position of a point (tests click it), in CSS px of u.over.
    pointPos(p) { return [u.valToPos(p.median_idleness, 'x'), u.valToPos(p.median_ttf, 'y')]; },
    get over() { return u.over; },
    update(data) {
      pts = data.points || [];
      configs = data.configs || null;
      front = pts.filter((p) => p.pareto && isNum(p.median_idleness) && isNum(p.median_ttf))
        .sort((a, b) => a.median_idleness - b.median_idleness || a.median_ttf - b.median_ttf);
      knee = pts.find((p) => p.knee) || null;
      zoom = !!data.zoom;
      u.setData([[0, 1], [null, null]], true);
      container.dataset.points = String(pts.length);
      container.dataset.knee = knee ? `${knee.algorithm}|${knee.distribution}` : '';
      const name = (p) => `${algorithmName(p.algorithm)} · ${p.distribution}`;
      describe(`Pareto scatter, PM = ${data.pm}: median normalised idleness against median normalised TTF ` +
        `of ${pts.length} algorithm and distribution groups (0 = best)` +
        (knee ? `; the knee is ${name(knee)} at (${fmtNorm(knee.median_idleness)}, ${fmtNorm(knee.median_ttf)})` : '') +
        '. The numbers are in the table that follows.',
        `Pareto points, PM = ${data.pm}`,
        ['algorithm', 'distribution', 'trials', 'median idleness', 'median TTF', 'on the front', 'knee'],
        pts.map((p) => [algorithmName(p.algorithm), p.distribution, fmtInt(p.trials), fmtNorm(p.median_idleness),
          fmtNorm(p.median_ttf), p.pareto ? 'yes' : 'no', p.knee ? 'yes' : 'no']));
    },
    destroy() { ro.disconnect(); u.destroy(); },
  };
}

// ----------------------------------------------------- success vs range

function rangeOrder(a, b) {
  const na = Number(a), nb = Number(b);
  const fa = Number.isFinite(na), fb = Number.isFinite(nb);
  if (fa && fb) return na - nb;
  if (fa) return -1;
  if (fb) return 1;
  return String(a).localeCompare(String(b));
}

// Success rate by communication range, one line per distribution: the
// line's dash and marker are the distribution's (palette.js), its colour
// the algorithm's (or the pooled one). uPlot draws the axes; the lines and
// markers are drawn in its draw hook, and the legend is the page's (the
// figure's), so it shows the real markers. update(rows, {color, pm, what})
// takes {distribution, comm_range, trials, units, found} rows (one PM,
// already pooled or picked by algorithm); the rate is found / units (units
// are trials or, under the configuration unit, configurations).
export function successChart(container, {height = 300, width = container.clientWidth} = {}) {
  let cats = [];
  let byDist = new Map();   // distribution -> counts per category
  let color = colorOf('pooled', 'series');
  const tip = h('div', {class: 'tooltip', hidden: true});
  const rate = (c) => (c && c.trials ? c.found / c.trials : null);

  function draw(u) {
    const ctx = u.ctx;
    const {left, top, width, height: hh} = u.bbox;
    const dpr = uPlot.pxRatio;
    ctx.save();
    ctx.beginPath();
    ctx.rect(left - 10 * dpr, top - 10 * dpr, width + 20 * dpr, hh + 20 * dpr);
    ctx.clip();
    for (const d of DISTRIBUTIONS) {
      const counts = byDist.get(d) || [];
      const pts = counts.map((c, i) => [i, rate(c)]).filter(([, r]) => r !== null)
        .map(([i, r]) => [u.valToPos(i, 'x', true), u.valToPos(r, 'y', true)]);
      if (!pts.length) continue;
      ctx.beginPath();
      pts.forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
      ctx.setLineDash(dashOf(d).map((v) => v * dpr));
      ctx.strokeStyle = color;
      ctx.lineWidth = 2 * dpr;
      ctx.stroke();
      ctx.setLineDash([]);
      for (const [x, y] of pts) {
        markerPath(ctx, shapeOf(d), x, y, 5 * dpr);
        ctx.fillStyle = color;
        ctx.fill();
        ctx.strokeStyle = '#fff';
        ctx.lineWidth = 1 * dpr;
        ctx.stroke();
      }
    }
    ctx.restore();
  }

  function hover(u) {
    const {left} = u.cursor;
    if (left === undefined || left < 0 || !cats.length) { tip.hidden = true; return; }
    const i = Math.round(u.posToVal(left, 'x'));
    if (i < 0 || i >= cats.length) { tip.hidden = true; return; }
    const lines = DISTRIBUTIONS.map((d) => [d, (byDist.get(d) || [])[i]]).filter(([, c]) => c && c.trials);
    if (!lines.length) { tip.hidden = true; return; }
    fill(tip, h('div', {class: 't-title'}, `range ${cats[i]}`),
      lines.map(([d, c]) => h('div', null, `${d}: ${fmtPct(rate(c), 0)} (${c.found}/${c.trials})`)));
    tip.hidden = false;
    const x = u.valToPos(i, 'x');
    const tw = tip.offsetWidth;
    tip.style.left = (x + 14 + tw > u.over.clientWidth ? Math.max(0, x - 14 - tw) : x + 14) + 'px';
    tip.style.top = '4px';
  }

  const u = new uPlot({
    width: Math.max(300, width || 500),
    height,
    legend: {show: false},
    cursor: {drag: {x: false, y: false, setScale: false}, points: {show: false}, y: false},
    scales: {x: {time: false, range: () => [-0.3, Math.max(1, cats.length) - 0.7]}, y: {range: [0, 1.04]}},
    axes: [
      {...AXIS, label: 'communication range (m)', labelSize: 22, size: 40,
        splits: () => cats.map((_, i) => i), values: (_, sp) => sp.map((i) => cats[i] ?? '')},
      {...AXIS, label: 'success rate', labelSize: 22, size: 50, values: (_, sp) => sp.map((v) => Math.round(v * 100) + '%')},
    ],
    series: [{}, {label: 'y', show: true, stroke: 'transparent', points: {show: false}}],
    hooks: {draw: [draw], setCursor: [hover]},
  }, [[0, 1], [null, null]], container);
  u.over.appendChild(tip);
  u.over.addEventListener('mouseleave', () => { tip.hidden = true; });
  const ro = autoSize(container, u, height, u.width);
  const message = overlay(container);
  const describe = accessible(container, u);
  return {
    message,
    update(rows, {color: c, pm = '', what = ''} = {}) {
      if (c) color = c;
      cats = [...new Set(rows.map((r) => String(r.comm_range)))].sort(rangeOrder);
      byDist = new Map();
      for (const d of DISTRIBUTIONS) byDist.set(d, cats.map(() => ({trials: 0, found: 0})));
      for (const r of rows) {
        const arr = byDist.get(r.distribution);
        if (!arr) continue;
        const cnt = arr[cats.indexOf(String(r.comm_range))];
        cnt.trials += r.units ?? r.trials; cnt.found += r.found;
      }
      const shown = DISTRIBUTIONS.filter((d) => byDist.get(d).some((cnt) => cnt.trials > 0));
      container.dataset.series = shown.join('|');
      container.dataset.color = color;
      u.setData([[0, 1], [null, null]], true);
      u.redraw();
      describe(`Search success rate by communication range, PM = ${pm}, ${what}: one line per distribution ` +
        `(${shown.join(', ') || 'none yet'}) over ${cats.length} ranges. The rates are in the table that follows.`,
        `Success rate by communication range, PM = ${pm}, ${what}`,
        ['distribution', ...cats.map((cat) => `range ${cat}`)],
        shown.map((d) => [d, ...byDist.get(d).map((cnt) => (cnt.trials ? `${fmtPct(rate(cnt), 0)} (${cnt.found}/${cnt.trials})` : '—'))]));
    },
    destroy() { ro.disconnect(); u.destroy(); },
  };
}

// --------------------------------------------------------- time series

// One line over steps with a cursor line at the viewer's step. setData()
// is cheap enough for a few calls a second; setStep() only moves a div.
export function timeSeries(container, {label, color, height = 170, yLabel, fmt, onSeek}) {
  const line = h('div', {class: 'cursor-line', hidden: true});
  let step = null, u = null;
  const place = () => {
    if (!u || step === null) { line.hidden = true; return; }
    const x = u.valToPos(step, 'x');
    line.hidden = !(x >= 0 && x <= u.over.clientWidth);
    line.style.left = x + 'px';
  };
  u = new uPlot({
    width: Math.max(300, container.clientWidth || 500),
    height,
    legend: {show: false},
    cursor: {drag: {x: false, y: false, setScale: false}, points: {size: 6}, y: false},
    // x over every frame (both charts alike, even where a series is null)
    scales: {x: {time: false, range: (uu) => { const d = uu.data[0]; return d.length > 1 ? [d[0], d[d.length - 1]] : [0, 1]; }},
      y: {auto: true}},
    axes: [
      {...AXIS, label: 'step', labelSize: 18, size: 32},
      {...AXIS, label: yLabel, labelSize: 18, size: 54, values: fmt ? (_, s) => s.map(fmt) : undefined},
    ],
    series: [{}, {label, stroke: color, width: 1.5, fill: color + '18', fillTo: (uu, si, min) => min,
      points: {show: false}, spanGaps: false}],
    hooks: {draw: [place], setSize: [place]},
  }, [[], []], container);
  u.over.appendChild(line);
  u.ctx.canvas.setAttribute('role', 'img');
  u.ctx.canvas.setAttribute('aria-label', `${label} by step` + (onSeek ? '; a click on the chart moves the replay to that step' : ''));
  if (onSeek) {
    u.over.style.cursor = 'pointer';
    u.over.addEventListener('click', () => {
      const left = u.cursor.left;
      if (left === undefined || left < 0) return;
      onSeek(Math.round(u.posToVal(left, 'x')));
    });
  }
  const ro = autoSize(container, u, height, u.width);
  return {
    setData(xs, ys) { u.setData([xs, ys]); },
    setStep(s) { if (s !== step) { step = s; place(); } },
    destroy() { ro.disconnect(); u.destroy(); },
  };
}
