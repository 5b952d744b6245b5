// One sweep (#/sweeps/ID): its progress (live from the SSE /events stream
// while it runs), the paper's figures from GET /results — a Pareto scatter
// of median normalised idleness vs TTF per PM with the front and the knee,
// success rate by communication range — the Mann-Whitney and Fisher
// tables, and the paged trial table. /results is re-read every 5 s while
// the sweep runs (vigild caches it for 5 s) and once when it has ended.
// mount composes the page's parts, one concept per module under sweep/:
// the header (header.js), the figures (figures.js) and what loads them
// (results.js), the live progress (progress.js); and the statistics and
// trial tables. Each is a plain object with functions over it; what they
// share is the sweep as known, merged from each answer. A click on a
// Pareto marker filters the trial table to its trials. While vigild cannot
// be reached (an error box says so), the page asks for the sweep every
// RETRY_MS and marks its state badges stale; once it answers, the errors
// clear and everything is read again.

import {api, apiPost, getMap} from '../api.js';
import {h, fill, showError, errorBox, loading, empty, skipLink, markStale} from '../dom.js';
import {algorithmName} from '../format.js';
import {mannWhitneyTable, fisherTable} from './stats_tables.js';
import {trialTable} from './trial_table.js';
import {newHeader, headerSection, paintHeader, paintSpec} from './sweep/header.js';
import {newFigures, figureSections, buildFigures, makeCharts, destroyFigures} from './sweep/figures.js';
import {newResults, loadResults, startResults, earlyReport, stopResults} from './sweep/results.js';
import {LIVE, newProgress, watchProgress, progressEnded, stopProgress} from './sweep/progress.js';

export function mount(root, {params}) {
  const id = Number(params.id);
  const ctl = new AbortController();
  const signal = ctl.signal;
  let sweep = null;   // the sweep as known: each answer merged in

  const pageErr = errorBox('sweep-error');
  root.append(h('div', {class: 'crumbs'}, h('a', {href: '#/sweeps'}, 'Sweeps'), ' / ', `sweep ${id}`), pageErr);
  const body = h('div', null, loading('Loading sweep…'));
  root.append(body);
  // The second skip link: past the figures and the tables' heads, to the
  // first trial row (its link opens the trial).
  const skip = skipLink('skip-trials', 'Skip to the trial rows',
    () => body.querySelector('#trial-table tbody a') || body.querySelector('#trials-heading'));
  document.getElementById('skip-links')?.append(skip);

  const paintSweep = (s, rate, eta) => {
    sweep = {...sweep, ...s};
    paintHeader(header, sweep, rate, eta);
  };
  const header = newHeader(id, async () => {
    try {
      paintSweep((await apiPost(`/api/v1/sweeps/${id}:cancel`, '', {signal})).sweep);
      progressEnded(progress);
    } catch (e) {
      if (e.name !== 'AbortError') showError(pageErr, e, 'Cancel');
    }
  });
  const fig = newFigures((p) => trials.setFilters({algorithm: algorithmName(p.algorithm), distribution: p.distribution, pm: String(p.pm)}));
  const mw = mannWhitneyTable();
  const fisher = fisherTable();
  const trials = trialTable(id, {signal});
  const results = newResults(id, {
    signal, fig, mw, fisher,
    sweep: () => sweep,
    refreshSweep: async () => paintSweep((await api(`/api/v1/sweeps/${id}`, {signal})).sweep),
  });
  const refresh = () => { loadResults(results); trials.refresh(); };
  const progress = newProgress(id, {
    signal, paint: paintSweep, tick: refresh, ended: refresh,
    live: () => LIVE.has(sweep.state),
    error: (e) => showError(pageErr, e, 'Progress stream'),
  });

  const retry = setInterval(() => retryUnreachable(root, id, signal, () => {
    if (!sweep) { start(); return; }   // the first GET failed: the page is still to build
    refresh();
    if (sweep && !LIVE.has(sweep.state)) results.refreshSweep().catch(() => {});
  }), RETRY_MS);

  // Settles once the first report is drawn (or failed): app.js then loads
  // the other pages' modules.
  let drawnNow;
  const drawn = new Promise((resolve) => { drawnNow = resolve; });

  startResults(results);
  const start = async () => {
    try {
      fill(body, loading('Loading sweep…'));
      const res = await api(`/api/v1/sweeps/${id}`, {signal});
      // The charts' boxes are measured (a layout) while the page holds
      // only the header and the figures. The charts and the tables'
      // thousands of cells go in with the report, which was asked for with
      // the sweep, or REPORT_WAIT_MS after the sweep without it: the page is
      // then laid out and each chart drawn once, not once before the report
      // and again with it.
      fill(body, headerSection(header), ...figureSections(fig));
      buildFigures(fig);
      const tables = tableSections(mw, fisher, trials);
      earlyReport(results, REPORT_WAIT_MS).then(() => {
        if (signal.aborted) return;
        makeCharts(fig);
        body.append(...tables);
      });
      paintSweep(res.sweep);
      paintSpec(header, res.sweep.spec);
      loadResults(results).finally(drawnNow);
      // Warm the map cache for the trial viewer (one small PNG per map,
      // decoded) in a task of its own, while the page waits for its report:
      // a trial clicked as soon as its row shows finds its map.
      const maps = ((res.sweep.spec && res.sweep.spec.maps) || []).filter((m) => m && m.map);
      setTimeout(() => { if (!signal.aborted) for (const m of maps) getMap(m.map).catch(() => {}); }, 0);
      if (LIVE.has(res.sweep.state)) watchProgress(progress);
      else progressEnded(progress, true);
    } catch (e) {
      drawnNow();
      if (e.name === 'AbortError') return;
      fill(body, e.status === 404 ? empty(`No sweep ${id}. `, h('a', {href: '#/sweeps'}, 'Back to the sweeps')) : '');
      showError(pageErr, e, `Sweep ${id}`);
    }
  };
  start();

  return {
    drawn,
    unmount() {
      clearInterval(retry);
      ctl.abort();
      skip.remove();
      stopProgress(progress);
      stopResults(results);
      destroyFigures(fig);
      document.title = 'vigil';
    },
  };
}

const RETRY_MS = 2000;
const REPORT_WAIT_MS = 150;
const UNREACHABLE = 'cannot reach vigild';

// Any error box of the page says vigild cannot be reached: badges stale,
// and one GET of the sweep; when it answers, the boxes clear and `back` runs.
async function retryUnreachable(root, id, signal, back) {
  const boxes = [...root.querySelectorAll('.error-box')].filter((b) => !b.hidden && b.textContent.includes(UNREACHABLE));
  if (!boxes.length || root.dataset.retrying) return;
  markStale(root, true);
  root.dataset.retrying = 'true';
  try {
    await api(`/api/v1/sweeps/${id}`, {signal});
    for (const b of boxes) showError(b, null);
    markStale(root, false);
    back();
  } catch (_) { /* still unreachable: the next tick asks again */ } finally {
    delete root.dataset.retrying;
  }
}

function tableSections(mw, fisher, trials) {
  return [
    h('section', {class: 'panel'}, h('h2', null, 'Mann-Whitney U tests'), mw.el),
    h('section', {class: 'panel'}, h('h2', null, 'Fisher\u2019s exact tests (source found)'), fisher.el),
    h('section', {class: 'panel'}, h('div', {class: 'panel-head'}, h('h2', {id: 'trials-heading'}, 'Trials')), trials.el),
  ];
}
