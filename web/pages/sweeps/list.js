// The sweeps page's table: one row per sweep with its state, progress,
// rate, ETA and a Cancel button while it runs. The list is polled
// (loadSweeps: new sweeps, state changes, rows kept and reordered in
// place); each running sweep's progress, rate and ETA come from its SSE
// /events stream. Browsers allow ~6 connections per host, so at most
// MAX_STREAMS sweeps are streamed at once (the newest); the others still
// move with the poll (without rate and ETA). A plain object (newSweepList)
// and functions over it.

import {api, apiPost, openEvents, prefetchSweep} from '../../api.js';
import {h, fill, setText, showError, errorBox, loading, empty, progressBar, stateBadge, markStale, navigate} from '../../dom.js';
import {fmtRate, fmtDuration, fmtTime} from '../../format.js';

const MAX_STREAMS = 3;
const LIVE = new Set(['queued', 'running']);

export function newSweepList(signal) {
  const tbody = h('tbody');
  const picked = [];   // the ticked sweeps' ids, oldest tick first
  const compare = h('button', {id: 'compare-sweeps', type: 'button', disabled: true,
    title: 'Tick two sweeps to compare them side by side',
    onclick: () => navigate(`#/compare?a=${picked[0]}&b=${picked[1]}`)}, 'Compare ticked sweeps');
  return {
    signal, picked, compare,
    compareNote: h('span', {class: 'muted'}, 'Tick two sweeps to compare them.'),
    rows: new Map(),      // sweep id -> {tr, cells..., sweep, rate, eta}
    streams: new Map(),   // sweep id -> {close}
    busy: false,          // a poll is under way
    err: errorBox('sweeps-error'),
    tbody,
    table: h('table', {class: 'data', id: 'sweeps-table'},
      h('thead', null, h('tr', null,
        h('th', {'aria-label': 'compare'}), h('th', {class: 'num'}, 'ID'), h('th', null, 'Name'), h('th', null, 'State'),
        h('th', null, 'Progress'), h('th', {class: 'num'}, 'Trials/s'), h('th', {class: 'num'}, 'ETA'),
        h('th', null, 'Created'), h('th', null, h('span', {class: 'sr-only'}, 'Actions')))),
      tbody),
    body: h('div', null, loading('Loading sweeps…')),
  };
}

export function sweepListSection(sl) {
  return h('section', {class: 'panel'}, sl.err, sl.body);
}

export function closeSweepList(sl) {
  for (const st of sl.streams.values()) st.close();
}

export async function loadSweeps(sl) {
  if (sl.busy) return;
  sl.busy = true;
  try {
    const res = await api('/api/v1/sweeps?page_size=200', {signal: sl.signal});
    showError(sl.err, null);
    const list = res.sweeps || [];
    if (!list.length) {
      fill(sl.body, empty('No sweeps yet — start one from ', h('a', {href: '#/new'}, 'New sweep'), '.'));
      sl.rows.clear();
      return;
    }
    if (!sl.body.contains(sl.table)) {
      fill(sl.body, h('div', {class: 'table-wrap', tabindex: 0, role: 'region', 'aria-label': 'sweeps'}, sl.table),
        h('div', {class: 'sweeps-foot'}, sl.compare, sl.compareNote));
    }
    markStale(sl.tbody, false);
    placeRows(sl, list);
    syncStreams(sl);
  } catch (e) {
    if (e.name !== 'AbortError') showError(sl.err, e, 'Sweeps');
    if (e.status === 0) markStale(sl.tbody, true);   // unreachable: the states shown are the last known
    if (sl.body.querySelector('.loading')) fill(sl.body);
  } finally {
    sl.busy = false;
  }
}

// The table's rows in the list's order: new ones made, gone ones removed.
function placeRows(sl, list) {
  const {rows, tbody} = sl;
  const seen = new Set();
  list.forEach((s, i) => {
    seen.add(s.id);
    let r = rows.get(s.id);
    if (!r) { r = makeRow(sl, s); rows.set(s.id, r); }
    // The stream is fresher than the poll for streamed sweeps.
    if (!sl.streams.has(s.id) || !LIVE.has(s.state)) r.sweep = s;
    paintRow(sl, r);
    if (tbody.children[i] !== r.tr) tbody.insertBefore(r.tr, tbody.children[i] || null);
  });
  for (const [id, r] of rows) {
    if (!seen.has(id)) { r.tr.remove(); rows.delete(id); }
  }
}

// A sweep's link. Pointed at or focused for INTENT_MS (not just passed
// over), or pressed, it asks for the sweep page's answers, so that the
// click opens the page on answers in hand.
const INTENT_MS = 65;
function prefetchingLink(id) {
  let timer = 0;
  const now = () => { clearTimeout(timer); timer = 0; prefetchSweep(id); };
  const soon = () => { clearTimeout(timer); timer = setTimeout(now, INTENT_MS); };
  const cancel = () => { clearTimeout(timer); timer = 0; };
  return h('a', {href: '#/sweeps/' + id, onpointerenter: soon, onpointerleave: cancel, onfocus: soon, onblur: cancel, onpointerdown: now});
}

function makeRow(sl, s) {
  const bar = progressBar();
  const r = {
    sweep: s, rate: null, eta: null, bar,
    name: prefetchingLink(s.id),
    state: h('td', {class: 'state'}),
    progress: h('td', {class: 'progress progress-cell'}),
    ptext: h('div', {class: 'progress-text'}),
    rateTd: h('td', {class: 'rate num'}),
    etaTd: h('td', {class: 'eta num'}),
    created: h('td', {class: 'nowrap muted'}),
    actions: h('td', {class: 'actions'}),
  };
  r.progress.append(bar.el, r.ptext);
  const tick = h('input', {type: 'checkbox', class: 'compare-pick', 'aria-label': `compare sweep ${s.id}`, onchange: () => {
    const i = sl.picked.indexOf(s.id);
    if (tick.checked && i < 0) sl.picked.push(s.id);
    if (!tick.checked && i >= 0) sl.picked.splice(i, 1);
    while (sl.picked.length > 2) {   // a third tick unticks the oldest
      const old = sl.picked.shift(), r0 = sl.rows.get(old);
      if (r0) r0.tick.checked = false;
    }
    sl.compare.disabled = sl.picked.length !== 2;
    setText(sl.compareNote, sl.picked.length === 2 ? `sweep ${sl.picked[0]} (A) and sweep ${sl.picked[1]} (B)` : 'Tick two sweeps to compare them.');
  }});
  r.tick = tick;
  r.tr = h('tr', {dataset: {sweepId: s.id}},
    h('td', null, tick), h('td', {class: 'num'}, String(s.id)), h('td', {class: 'name'}, r.name), r.state, r.progress,
    r.rateTd, r.etaTd, r.created, r.actions);
  return r;
}

function paintRow(sl, r) {
  const s = r.sweep;
  setText(r.name, s.name || '(unnamed)');
  if (r.state.textContent !== s.state) fill(r.state, stateBadge(s.state));
  r.progress.dataset.done = String(s.done);
  r.progress.dataset.total = String(s.total);
  r.progress.dataset.failed = String(s.failed);
  r.bar.set(s.done, s.total, s.failed);
  r.bar.el.classList.toggle('complete', s.state === 'done');
  const pct = s.total ? Math.floor((100 * s.done) / s.total) : 0;
  setText(r.ptext, `${s.done} / ${s.total} (${pct}%)` + (s.failed ? ` · ${s.failed} failed` : ''));
  r.progress.classList.toggle('has-failed', s.failed > 0);
  const live = LIVE.has(s.state);
  setText(r.rateTd, live ? (r.rate !== null ? fmtRate(r.rate) : '—') : '');
  setText(r.etaTd, live && r.eta !== null ? fmtDuration(r.eta) : (live ? '—' : ''));
  setText(r.created, fmtTime(s.created_unix_ms));
  const hasButton = !!r.actions.firstChild;
  if (live && !hasButton) {
    r.actions.append(h('button', {class: 'cancel danger small', type: 'button', title: 'Cancel the sweep: trials not done yet will not run',
      onclick: (e) => cancel(sl, r, e.currentTarget)}, 'Cancel'));
  } else if (!live && hasButton) {
    fill(r.actions);
  }
}

async function cancel(sl, r, button) {
  const s = r.sweep;
  button.disabled = true;
  try {
    const res = await apiPost(`/api/v1/sweeps/${s.id}:cancel`, '', {signal: sl.signal});
    r.sweep = res.sweep;
    paintRow(sl, r);
    syncStreams(sl);
  } catch (e) {
    button.disabled = false;
    if (e.name !== 'AbortError') showError(sl.err, e, `Cancel sweep ${s.id}`);
  }
}

// Streams the newest MAX_STREAMS running sweeps, and no others.
function syncStreams(sl) {
  const {rows, streams} = sl;
  const want = [...rows.values()].filter((r) => LIVE.has(r.sweep.state))
    .sort((a, b) => b.sweep.id - a.sweep.id).slice(0, MAX_STREAMS).map((r) => r.sweep.id);
  for (const [id, st] of streams) {
    if (!want.includes(id)) { st.close(); streams.delete(id); }
  }
  for (const id of want) {
    if (!streams.has(id)) streams.set(id, streamSweep(sl, id));
  }
}

function streamSweep(sl, id) {
  const {rows, streams} = sl;
  return openEvents(`/api/v1/sweeps/${id}/events`, {
    signal: sl.signal,
    onEvent: (name, data) => {
      if (name !== 'progress' || !data || !data.sweep) return;
      const r = rows.get(id);
      if (!r) return;
      r.sweep = data.sweep;
      r.rate = data.trials_per_second;
      r.eta = data.eta_seconds;
      paintRow(sl, r);
    },
    reconnect: () => { const r = rows.get(id); return !!r && LIVE.has(r.sweep.state) && streams.has(id); },
    onEnd: () => { streams.delete(id); },
    onError: () => {},
  });
}
