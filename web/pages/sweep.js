// One sweep (#/sweeps/ID): its progress (live from the SSE /events stream
// while it runs), the paper's figures from GET /results — a Pareto scatter
// of median normalised idleness vs TTF per PM with the front and the knee,
// success rate by communication range — the Mann-Whitney and Fisher
// tables, and the paged trial table. /results is re-read every 5 s while
// the sweep runs (vigild caches it for 5 s) and once when it has ended.

import {api, apiPost, openEvents, getMap} from '../api.js';
import {h, fill, setText, showError, errorBox, loading, progressBar, stateBadge, empty} from '../dom.js';
import {fmtRate, fmtDuration, fmtTime, fmtCount, algorithmName} from '../format.js';
import {paretoPlot, successChart, algorithmColors, markerIcon, shapeOf, DISTRIBUTIONS} from '../charts.js';
import {mannWhitneyTable, fisherTable} from './stats_tables.js';
import {trialTable} from './trial_table.js';

const LIVE = new Set(['queued', 'running']);
const RESULTS_MS = 5000;

export function mount(root, {params}) {
  const id = Number(params.id);
  const ctl = new AbortController();
  const timers = [];
  const destroyers = [];
  let sweep = null, stream = null, report = null, configs = null;
  let resultsBusy = false;

  const pageErr = errorBox('sweep-error');
  root.append(h('div', {class: 'crumbs'}, h('a', {href: '#/sweeps'}, 'Sweeps'), ' / ', `sweep ${id}`), pageErr);
  const body = h('div', null, loading('Loading sweep…'));
  root.append(body);

  // ------------------------------------------------------------ header
  const title = h('h1', {id: 'sweep-title'});
  const stateEl = h('span', {id: 'sweep-state'});
  const cancelBtn = h('button', {id: 'cancel-sweep', type: 'button', class: 'danger', hidden: true,
    title: 'Cancel the sweep: trials not done yet will not run'}, 'Cancel sweep');
  const bar = progressBar();
  const progress = h('div', {id: 'sweep-progress', class: 'big-progress'}, bar.el);
  const stat = (label) => {
    const value = h('div', {class: 'value'}, '—');
    return {value, el: h('div', {class: 'stat'}, h('div', {class: 'label'}, label), value)};
  };
  const sDone = stat('Done'), sFailed = stat('Failed'), sRate = stat('Trials/s'), sEta = stat('ETA'),
    sCreated = stat('Created'), sFinished = stat('Finished');
  const specPre = h('pre');

  // ------------------------------------------------------------ figures
  const resultsErr = errorBox('results-error');
  const resultsNote = h('div', {class: 'muted', id: 'results-note'});
  const showConfigs = h('input', {type: 'checkbox', id: 'show-configurations'});
  // Zoomed by default: the medians crowd near the origin on a 0..1 square
  // (the paper crops its axes too); unticked shows the whole 0..1 range.
  const zoomPareto = h('input', {type: 'checkbox', id: 'pareto-zoom', checked: true});
  // The unit of analysis (docs/STATISTICS.md): every trial (the paper's unit
  // for its tests, and the default), or each configuration's repeats
  // aggregated first. The value is the query string /results gets.
  const resultsUnit = h('select', {id: 'results-unit', 'aria-label': 'unit of analysis'},
    h('option', {value: ''}, 'per trial'),
    h('option', {value: 'unit=configuration'}, 'per configuration (median of repeats)'),
    h('option', {value: 'unit=configuration&aggregate=mean'}, 'per configuration (mean of repeats)'));
  const paretoBox = {true: h('div', {id: 'pareto-pm-true', class: 'plot-box', dataset: {points: '0', knee: ''}}),
    false: h('div', {id: 'pareto-pm-false', class: 'plot-box', dataset: {points: '0', knee: ''}})};
  const kneeText = {true: h('div', {class: 'plot-caption'}), false: h('div', {class: 'plot-caption'})};
  const paretoLegend = h('div', {class: 'legend'});
  const successPlots = {true: h('div', {class: 'plot-box'}), false: h('div', {class: 'plot-box'})};
  const successBox = h('div', {id: 'success-chart', class: 'grid2'},
    h('div', null, h('h3', null, 'PM = true'), successPlots.true),
    h('div', null, h('h3', null, 'PM = false'), successPlots.false));
  const successCaption = h('div', {class: 'plot-caption', id: 'success-caption'});
  const successAlgo = h('select', {'aria-label': 'algorithm for the success chart'});
  const mw = mannWhitneyTable();
  const fisher = fisherTable();
  const trials = trialTable(id, {signal: ctl.signal});

  let plots = null, successCharts = null;

  function buildPage() {
    fill(body,
      h('section', {class: 'panel'},
        h('div', {class: 'page-head'}, title, stateEl, h('span', {class: 'spacer'}), cancelBtn),
        progress,
        h('div', {class: 'stats'}, sDone.el, sFailed.el, sRate.el, sEta.el, sCreated.el, sFinished.el),
        h('details', {class: 'spec', style: {marginTop: '12px'}}, h('summary', null, 'Spec'), specPre)),
      h('section', {class: 'panel'},
        h('div', {class: 'panel-head'}, h('h2', null, 'Pareto fronts: idleness vs time to find'),
          resultsNote, h('span', {class: 'spacer'}),
          h('span', {class: 'chart-controls'},
            h('label', {title: 'What one value is: a trial, or a configuration (all parameters but the repeat) ' +
              'whose repeats are aggregated first; the figures, tests and success rates all follow'}, 'Unit ', resultsUnit),
            h('label', {class: 'check', title: 'Fit both axes to the points instead of 0..1 (or drag a box on a plot; double-click resets)'},
              zoomPareto, 'zoom to the points'),
            h('label', {class: 'check', title: 'Every configuration (all parameters but the repeat) as a faint dot'},
              showConfigs, 'show every configuration'))),
        resultsErr,
        h('div', {class: 'grid2'},
          h('div', null, h('h3', null, 'PM = true ', h('span', {class: 'muted'}, '(patrollers also measure the signal)')),
            paretoBox.true, kneeText.true),
          h('div', null, h('h3', null, 'PM = false ', h('span', {class: 'muted'}, '(only searchers measure)')),
            paretoBox.false, kneeText.false)),
        paretoLegend,
        h('div', {class: 'plot-caption'}, 'Each marker is the median over an algorithm × distribution group, normalised per (map, N): ' +
          '0 = best. Dashed: the Pareto front (outlined markers); red ring: the knee (front point nearest the origin). ' +
          'Hover a marker for its bootstrap rates; drag a box to zoom, double-click to reset.')),
      h('section', {class: 'panel'},
        h('div', {class: 'panel-head'}, h('h2', null, 'Search success rate by communication range'),
          h('span', {class: 'spacer'}), h('label', {class: 'chart-controls'}, 'Algorithm', successAlgo)),
        successBox, successCaption),
      h('section', {class: 'panel'}, h('h2', null, 'Mann-Whitney U tests'), mw.el),
      h('section', {class: 'panel'}, h('h2', null, 'Fisher\u2019s exact tests (source found)'), fisher.el),
      h('section', {class: 'panel'}, h('div', {class: 'panel-head'}, h('h2', null, 'Trials')), trials.el));
    plots = {true: paretoPlot(paretoBox.true), false: paretoPlot(paretoBox.false)};
    successCharts = {true: successChart(successPlots.true), false: successChart(successPlots.false)};
    for (const c of [...Object.values(plots), ...Object.values(successCharts)]) c.message('Loading results…');
    destroyers.push(() => { for (const p of Object.values(plots)) p.destroy(); for (const c of Object.values(successCharts)) c.destroy(); });
  }

  function paintSweep(s, rate, eta) {
    sweep = {...sweep, ...s};
    setText(title, sweep.name || `sweep ${id}`);
    document.title = `${sweep.name || 'sweep ' + id} — vigil`;
    if (stateEl.textContent !== sweep.state) fill(stateEl, stateBadge(sweep.state));
    progress.dataset.done = String(sweep.done);
    progress.dataset.total = String(sweep.total);
    progress.dataset.failed = String(sweep.failed);
    bar.set(sweep.done, sweep.total, sweep.failed);
    bar.el.classList.toggle('complete', sweep.state === 'done');
    const pct = sweep.total ? ((100 * sweep.done) / sweep.total).toFixed(1) : '0';
    setText(sDone.value, `${sweep.done} / ${sweep.total} (${pct}%)`);
    setText(sFailed.value, String(sweep.failed));
    sFailed.value.style.color = sweep.failed ? 'var(--bad)' : '';
    const live = LIVE.has(sweep.state);
    if (rate !== undefined) setText(sRate.value, live ? fmtRate(rate) : '—');
    if (eta !== undefined) setText(sEta.value, live ? fmtDuration(eta) : '—');
    if (!live) { setText(sRate.value, '—'); setText(sEta.value, '—'); }
    setText(sCreated.value, fmtTime(sweep.created_unix_ms));
    setText(sFinished.value, sweep.finished_unix_ms ? fmtTime(sweep.finished_unix_ms) : '—');
    cancelBtn.hidden = !live;
  }

  cancelBtn.addEventListener('click', async () => {
    cancelBtn.disabled = true;
    try {
      const res = await apiPost(`/api/v1/sweeps/${id}:cancel`, '', {signal: ctl.signal});
      paintSweep(res.sweep);
      onEnded();
    } catch (e) {
      if (e.name !== 'AbortError') showError(pageErr, e, 'Cancel');
    } finally {
      cancelBtn.disabled = false;
    }
  });

  // --------------------------------------------------------- results
  function algorithmsOf(rep) {
    return [...new Set([...(rep.points || []), ...(rep.success || [])].map((p) => p.algorithm))];
  }

  function paintLegend(colors) {
    fill(paretoLegend,
      h('span', {class: 'group-label'}, 'Algorithm'),
      [...colors].map(([a, c]) => h('span', {class: 'item'}, h('span', {class: 'swatch', style: {background: c}}), algorithmName(a))),
      h('span', {class: 'group-label', style: {marginLeft: '12px'}}, 'Distribution'),
      DISTRIBUTIONS.map((d) => h('span', {class: 'item'}, markerIcon(shapeOf(d), '#52606d'), d)),
      h('span', {class: 'item', style: {marginLeft: '12px'}}, h('span', {class: 'line-swatch'}), 'Pareto front'),
      h('span', {class: 'item'}, h('span', {class: 'swatch', style: {border: '2px solid #dc2626', borderRadius: '50%', background: 'transparent'}}), 'knee'));
  }

  // An empty plot: none yet, or (the sweep has ended) none at all.
  function noTrials(pm) {
    return sweep && !LIVE.has(sweep.state) && resultsNote.dataset.final === 'true'
      ? `No done trials with PM = ${pm} in this sweep.` : `No finished trials with PM = ${pm} yet.`;
  }

  function paintFigures() {
    if (!report || !plots) return;
    const colors = algorithmColors(algorithmsOf(report));
    for (const pm of [true, false]) {
      const pts = (report.points || []).filter((p) => p.pm === pm);
      const cf = showConfigs.checked && configs ? configs.filter((c) => c.pm === pm) : null;
      plots[pm].update({points: pts, configs: cf, colors, zoom: zoomPareto.checked});
      plots[pm].message(pts.length ? '' : noTrials(pm));
      const knee = pts.find((p) => p.knee);
      setText(kneeText[pm], knee
        ? `Knee: ${algorithmName(knee.algorithm)} · ${knee.distribution} — knee in ${(100 * knee.knee_rate).toFixed(0)}% ` +
          `of bootstrap samples, on the front in ${(100 * knee.pareto_rate).toFixed(0)}%.`
        : (pts.length ? 'No knee.' : noTrials(pm)));
    }
    paintLegend(colors);
    // success: pick or pool algorithms
    const algos = [...algorithmColors((report.success || []).map((r) => r.algorithm)).keys()];
    if (successAlgo.options.length !== algos.length + 1) {
      const keep = successAlgo.options.length ? successAlgo.value : (algos.includes('pso') ? 'pso' : '');
      fill(successAlgo, h('option', {value: ''}, 'all algorithms (pooled)'),
        algos.map((a) => h('option', {value: a}, algorithmName(a))));
      successAlgo.value = algos.includes(keep) ? keep : '';
    }
    paintSuccess();
  }

  function paintSuccess() {
    if (!report || !successCharts) return;
    const a = successAlgo.value;
    const rows = (report.success || []).filter((r) => !a || r.algorithm === a);
    for (const pm of [true, false]) {
      const mine = rows.filter((r) => r.pm === pm);
      successCharts[pm].update(mine);
      successCharts[pm].message(mine.length ? '' : noTrials(pm));
    }
    const byConfig = report.unit === 'configuration';
    setText(successCaption,
      (a ? `${algorithmName(a)} only` : `All algorithms pooled (${byConfig ? 'configurations' : 'trials'} and finds summed)`) +
      (byConfig ? ': share of configurations whose source was found in more than half of their repeats, per distribution. '
        : ': share of trials whose source was found, per distribution. ') +
      (a === 'pso' ? 'PSO is the only algorithm whose search depends on communication. ' : '') +
      'Hover for counts.');
  }
  successAlgo.addEventListener('change', paintSuccess);

  // The faint dots follow the unit too: under the configuration unit they
  // are the very values the markers' medians are taken over.
  async function loadConfigs() {
    try {
      const query = resultsUnit.value;
      const res = await api(`/api/v1/sweeps/${id}/configurations${query ? '?' + query : ''}`, {signal: ctl.signal});
      if (query !== resultsUnit.value) return;  // the unit changed meanwhile; its own load follows
      configs = res.configurations || [];
      paintFigures();
    } catch (e) {
      if (e.name !== 'AbortError') showError(resultsErr, e, 'Configurations');
    }
  }
  zoomPareto.addEventListener('change', paintFigures);
  showConfigs.addEventListener('change', () => {
    if (showConfigs.checked && !configs) loadConfigs();
    else paintFigures();
  });

  let resultsAgain = false;  // the unit changed while a report was loading
  resultsUnit.addEventListener('change', () => {
    loadResults();
    if (configs) {
      configs = null;
      if (showConfigs.checked) loadConfigs();
    }
  });

  async function loadResults() {
    if (resultsBusy) {
      resultsAgain = true;
      return;
    }
    resultsBusy = true;
    resultsAgain = false;
    try {
      const query = resultsUnit.value;
      const res = await api(`/api/v1/sweeps/${id}/results${query ? '?' + query : ''}`, {signal: ctl.signal});
      if (query !== resultsUnit.value) return;  // changed meanwhile: the finally block reloads
      showError(resultsErr, null);
      // No report (null) until a trial is done.
      report = res.report || {};
      const final = paintResultsNote(res.trials ?? report.trials ?? 0);
      if (!final && sweep && !LIVE.has(sweep.state)) finalSoon();
      paintFigures();
      mw.update(report.mann_whitney);
      fisher.update(report.fisher);
      if (showConfigs.checked && sweep && LIVE.has(sweep.state)) loadConfigs();
    } catch (e) {
      if (e.name !== 'AbortError') {
        showError(resultsErr, e, 'Results');
        if (!report && plots) for (const c of [...Object.values(plots), ...Object.values(successCharts)]) c.message('No results.');
      }
    } finally {
      resultsBusy = false;
      if (resultsAgain) loadResults();
    }
  }

  // What the figures are of. Until they cover the whole sweep (it has
  // ended and the report holds every trial it finished) they say so:
  // "85,326 of 87,480 trials analysed · updating"; then the final count,
  // and what the sweep did not finish. Returns whether it is final.
  function paintResultsNote(n) {
    const total = sweep ? sweep.total : 0;
    const ended = sweep && !LIVE.has(sweep.state);
    const final = ended && n === sweep.done;
    const b = report.bootstrap || {};
    const units = report.unit === 'configuration'
      ? ` as ${fmtCount(report.units ?? 0)} configurations (${report.aggregate || 'median'} of repeats)` : '';
    const extra = (b.resamples ? ` · ${fmtCount(b.resamples)} bootstrap resamples` : '') + (final ? '' : ' · updating');
    let text;
    if (!n) {
      text = final ? 'no finished trials' : `no finished trials yet (0 of ${fmtCount(total)}) · updating`;
    } else if (final && n === total) {
      text = `${fmtCount(n)} trials analysed${units}${extra}`;
    } else if (final) {
      const notRun = total - n - (sweep.failed || 0);
      const missing = [sweep.failed ? `${fmtCount(sweep.failed)} failed` : '',
        notRun > 0 ? `${fmtCount(notRun)} not run (${sweep.state})` : ''].filter(Boolean).join(', ');
      text = `${fmtCount(n)} of ${fmtCount(total)} trials analysed${units}${extra}` + (missing ? ` · ${missing}` : '');
    } else {
      text = `${fmtCount(n)} of ${fmtCount(total)} trials analysed${units}${extra}`;
    }
    setText(resultsNote, text);
    resultsNote.dataset.final = String(!!final);
    return final;
  }

  // The sweep has ended but the report in hand is an earlier one (asked
  // while it ran, or a result came in after its end): read the sweep and
  // its report again shortly, until they agree.
  let finalTimer = 0, finalTries = 0;
  function finalSoon() {
    if (finalTimer || finalTries >= 60) return;
    finalTries++;
    finalTimer = setTimeout(async () => {
      finalTimer = 0;
      try {
        paintSweep((await api(`/api/v1/sweeps/${id}`, {signal: ctl.signal})).sweep);
      } catch (_) { /* the results call below shows what is wrong */ }
      loadResults();
    }, 1000);
  }

  // ------------------------------------------------------------- live
  let ended = false;
  function onEnded() {
    if (ended) return;
    ended = true;
    timers.forEach(clearInterval);
    timers.length = 0;
    if (stream) { stream.close(); stream = null; }
    loadResults();
    trials.refresh();
  }

  function startLive() {
    stream = openEvents(`/api/v1/sweeps/${id}/events`, {
      signal: ctl.signal,
      onEvent: (name, data) => {
        if (name !== 'progress' || !data || !data.sweep) return;
        paintSweep(data.sweep, data.trials_per_second, data.eta_seconds);
        if (!LIVE.has(data.sweep.state)) onEnded();
      },
      reconnect: () => !ended && LIVE.has(sweep.state),
      onEnd: async () => {
        // The stream closes when the sweep ends: read its final state.
        try {
          const res = await api(`/api/v1/sweeps/${id}`, {signal: ctl.signal});
          paintSweep(res.sweep);
          if (!LIVE.has(res.sweep.state)) onEnded();
        } catch (_) { /* shown by the next poll */ }
      },
      onError: (e) => { if (e.status) showError(pageErr, e, 'Progress stream'); },
    });
    timers.push(setInterval(() => { loadResults(); trials.refresh(); }, RESULTS_MS));
  }

  (async () => {
    try {
      const res = await api(`/api/v1/sweeps/${id}`, {signal: ctl.signal});
      buildPage();
      sweep = res.sweep;
      paintSweep(res.sweep);
      specPre.textContent = JSON.stringify(res.sweep.spec ?? {}, null, 2);
      // Warm the map cache for the trial viewer (one small PNG per map).
      for (const m of (res.sweep.spec && res.sweep.spec.maps) || []) if (m && m.map) getMap(m.map).catch(() => {});
      loadResults();
      if (LIVE.has(res.sweep.state)) startLive();
      else ended = true;
    } catch (e) {
      if (e.name === 'AbortError') return;
      fill(body, e.status === 404 ? empty(`No sweep ${id}. `, h('a', {href: '#/sweeps'}, 'Back to the sweeps')) : '');
      showError(pageErr, e, `Sweep ${id}`);
    }
  })();

  return {
    unmount() {
      ctl.abort();
      timers.forEach(clearInterval);
      clearTimeout(finalTimer);
      if (stream) stream.close();
      destroyers.forEach((d) => d());
      document.title = 'vigil';
    },
  };
}
