// A sweep's results: GET /results (in the unit of analysis the figures'
// picker names) into the figures and the statistics tables, GET
// /configurations for the faint dots, and the note of what the figures
// cover. A plain object (newResults) and functions over it. One load at a
// time: a unit changed during a load loads again after it. The sweep has
// ended but the report in hand is an earlier one (asked while it ran, or a
// result came in after its end): the sweep and its report are read again
// each second, up to FINAL_TRIES times, until they agree.

import {api} from '../../api.js';
import {setText, showError} from '../../dom.js';
import {fmtCount} from '../../format.js';
import {paintFigures, figuresMessage, setPmTotals} from './figures.js';
import {LIVE} from './progress.js';

const FINAL_MS = 1000;
const FINAL_TRIES = 60;

// id: the sweep. fig: newFigures(). mw, fisher: the statistics tables.
// sweep(): the page's sweep as known (null before GET sweep answers).
// refreshSweep(): reads it again.
export function newResults(id, {signal, fig, mw, fisher, sweep, refreshSweep}) {
  const res = {
    id, signal, fig, mw, fisher, sweep, refreshSweep,
    report: null, configs: null,
    busy: false, again: false,   // again: the unit changed while a report was loading
    finalTimer: 0, finalTries: 0,
    pmCounted: false,
  };
  fig.showConfigs.addEventListener('change', () => {
    if (fig.showConfigs.checked && !res.configs) loadConfigs(res);
    else paintFigures(fig, res.report, res.configs);
  });
  fig.unit.addEventListener('change', () => {
    loadResults(res);
    if (res.configs) {
      res.configs = null;
      if (fig.showConfigs.checked) loadConfigs(res);
    }
  });
  return res;
}

// Asks for the default report now, before the page is built (a deep
// link's figures then wait for the report or for their charts, whichever
// is later, not for both one after the other); the first loadResults
// takes the answer.
export function startResults(res) {
  res.early = api(`/api/v1/sweeps/${res.id}/results`, {signal: res.signal});
  res.early.catch(() => {});   // loadResults reports it
}

// Settles when the early report is in (or failed), or after `ms`.
export function earlyReport(res, ms) {
  if (!res.early) return Promise.resolve();
  return Promise.race([res.early.catch(() => {}), new Promise((resolve) => setTimeout(resolve, ms))]);
}

export function stopResults(res) {
  clearTimeout(res.finalTimer);
}

const hasEnded = (s) => !!s && !LIVE.has(s.state);

export async function loadResults(res) {
  const {fig} = res;
  if (res.busy) {
    res.again = true;
    return;
  }
  res.busy = true;
  res.again = false;
  if (!res.pmCounted) { res.pmCounted = true; countPm(res); }
  const stopWaiting = computingNote(res);
  try {
    const query = fig.unit.value;
    const rawCall = rawMedians(res);
    // The page's first report may have been asked for already (startResults).
    const early = !query && res.early;
    res.early = null;
    const got = await (early || api(`/api/v1/sweeps/${res.id}/results${query ? '?' + query : ''}`, {signal: res.signal}));
    if (query !== fig.unit.value) return;  // changed meanwhile: the finally block reloads
    showError(fig.err, null);
    // No report (null) until a trial is done.
    const report = res.report = got.report || {};
    // The raw medians follow the figures (the tooltips read them when shown).
    rawCall.then((raw) => {
      if (res.report !== report || !raw) return;
      addRaw(report, raw);
      res.mw.refresh(['raw1', 'raw2']);
    });
    const final = paintNote(res, got.trials ?? report.trials ?? 0);
    if (!final && hasEnded(res.sweep())) finalSoon(res);
    paintFigures(fig, report, res.configs);
    // The charts draw (uPlot commits in a microtask) before the tables'
    // hundreds of rows go in: a canvas's font is resolved against the
    // page's style, which would otherwise be restyled with every new row.
    await null;
    res.mw.update(report.mann_whitney);
    res.fisher.update(report.fisher);
    const s = res.sweep();
    if (fig.showConfigs.checked && s && LIVE.has(s.state)) loadConfigs(res);
  } catch (e) {
    if (e.name !== 'AbortError') {
      showError(fig.err, e, 'Results');
      if (!res.report) figuresMessage(fig, 'No results.');
    }
  } finally {
    stopWaiting();
    res.busy = false;
    if (res.again) loadResults(res);
  }
}

// How many of the sweep's trials (any state) have each PM value: one
// one-row page of GET /trials each, for the figures' empty messages.
async function countPm(res) {
  try {
    const totals = {};
    await Promise.all([true, false].map(async (pm) => {
      const got = await api(`/api/v1/sweeps/${res.id}/trials?page_size=1&filter=${encodeURIComponent('pm=' + pm)}`, {signal: res.signal});
      totals[pm] = got.total_size ?? 0;
    }));
    setPmTotals(res.fig, totals);
  } catch (e) {
    if (e.name !== 'AbortError') res.pmCounted = false;   // asked again with the next report
  }
}

// While /results is being computed (the first visit after vigild starts
// analyses the sweep: seconds for the paper's), the figures say so, with
// the time waited, rather than stay blank. Returns what ends it.
function computingNote(res) {
  const {fig} = res, t0 = performance.now();
  let timer = setTimeout(function tick() {
    const secs = Math.round((performance.now() - t0) / 1000);
    const text = `Computing the analysis… ${secs ? secs + ' s' : ''}`;
    if (!res.report) figuresMessage(fig, text);
    setText(fig.note, (res.report ? 'updating · ' : '') + text);
    fig.note.dataset.computing = 'true';
    timer = setTimeout(tick, 500);
  }, 300);
  return () => { clearTimeout(timer); delete fig.note.dataset.computing; };
}

// The raw (not normalised) medians per (PM, algorithm, distribution) of
// the done trials, from the trial table's groups; a map keyed
// "pm|algorithm|distribution", or null when they cannot be had.
async function rawMedians(res) {
  try {
    const q = new URLSearchParams({group_by: 'pm,algorithm,distribution', filter: 'state=done'});
    const got = await api(`/api/v1/sweeps/${res.id}/trials?${q}`, {signal: res.signal});
    const m = new Map();
    for (const g of got.groups || []) m.set(g.values.join('|'), g);
    return m;
  } catch (_) {
    return null;   // a very large sweep's table: the figures go without
  }
}

function addRaw(report, raw) {
  if (!raw) return;
  const at = (pm, a, d) => raw.get(`${pm}|${a}|${d}`);
  for (const p of report.points || []) {
    const g = at(p.pm, p.algorithm, p.distribution);
    if (g) { p.raw_idleness = g.median_idleness; p.raw_ttf = g.median_ttf; }
  }
  for (const r of report.mann_whitney || []) {
    const key = r.metric === 'ttf' ? 'median_ttf' : 'median_idleness';
    const g1 = at(r.pm, r.algorithm, r.group1), g2 = at(r.pm, r.algorithm, r.group2);
    r.raw1 = g1 ? g1[key] : null;
    r.raw2 = g2 ? g2[key] : null;
  }
}

// The faint dots follow the unit too: under the configuration unit they
// are the very values the markers' medians are taken over.
async function loadConfigs(res) {
  const {fig} = res;
  try {
    const query = fig.unit.value;
    const got = await api(`/api/v1/sweeps/${res.id}/configurations${query ? '?' + query : ''}`, {signal: res.signal});
    if (query !== fig.unit.value) return;  // the unit changed meanwhile; its own load follows
    res.configs = got.configurations || [];
    paintFigures(fig, res.report, res.configs);
  } catch (e) {
    if (e.name !== 'AbortError') showError(fig.err, e, 'Configurations');
  }
}

// What the figures are of. Until they cover the whole sweep (it has
// ended and the report holds every trial it finished) they say so:
// "85,326 of 87,480 trials analysed · updating"; then the final count,
// and what the sweep did not finish. Returns whether it is final.
function paintNote(res, n) {
  const s = res.sweep(), report = res.report, note = res.fig.note;
  const total = s ? s.total : 0;
  const final = hasEnded(s) && n === s.done;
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
    const notRun = total - n - (s.failed || 0);
    const missing = [s.failed ? `${fmtCount(s.failed)} failed` : '',
      notRun > 0 ? `${fmtCount(notRun)} not run (${s.state})` : ''].filter(Boolean).join(', ');
    text = `${fmtCount(n)} of ${fmtCount(total)} trials analysed${units}${extra}` + (missing ? ` · ${missing}` : '');
  } else {
    text = `${fmtCount(n)} of ${fmtCount(total)} trials analysed${units}${extra}`;
  }
  setText(note, text);
  note.dataset.final = String(!!final);
  return final;
}

function finalSoon(res) {
  if (res.finalTimer || res.finalTries >= FINAL_TRIES) return;
  res.finalTries++;
  res.finalTimer = setTimeout(async () => {
    res.finalTimer = 0;
    try {
      await res.refreshSweep();
    } catch (_) { /* the results call below shows what is wrong */ }
    loadResults(res);
  }, FINAL_MS);
}
