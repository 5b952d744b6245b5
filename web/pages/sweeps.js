// Sweeps page (#/sweeps): every sweep with its live progress, and the
// workers vigild has heard from. The list is polled every few seconds (new
// sweeps, state changes); each running sweep's progress, rate and ETA come
// from its SSE /events stream. Browsers allow ~6 connections per host, so
// at most MAX_STREAMS sweeps are streamed at once; the others still move
// with the poll (without rate and ETA).

import {api, apiPost, openEvents} from '../api.js';
import {h, fill, setText, showError, errorBox, loading, empty, progressBar, stateBadge} from '../dom.js';
import {fmtRate, fmtDuration, fmtAgo, fmtTime} from '../format.js';

const POLL_MS = 3000;
const MAX_STREAMS = 3;
const LIVE = new Set(['queued', 'running']);

export function mount(root) {
  const ctl = new AbortController();
  const rows = new Map();      // sweep id -> {tr, cells..., sweep, rate, eta}
  const streams = new Map();   // sweep id -> {close}
  let workers = [];
  let showGone = false;
  const timers = [];

  const sweepsErr = errorBox('sweeps-error');
  const tbody = h('tbody');
  const table = h('table', {class: 'data', id: 'sweeps-table'},
    h('thead', null, h('tr', null,
      h('th', {class: 'num'}, 'ID'), h('th', null, 'Name'), h('th', null, 'State'),
      h('th', null, 'Progress'), h('th', {class: 'num'}, 'Trials/s'), h('th', {class: 'num'}, 'ETA'),
      h('th', null, 'Created'), h('th', null, ''))),
    tbody);
  const sweepsBody = h('div', null, loading('Loading sweeps…'));

  const workersErr = errorBox('workers-error');
  const wbody = h('tbody');
  const wtable = h('table', {class: 'data', id: 'workers-table'},
    h('thead', null, h('tr', null,
      h('th', null, 'Name'), h('th', null, 'Host'), h('th', {class: 'num'}, 'Threads'),
      h('th', {class: 'num'}, 'Trials/s'), h('th', {class: 'num'}, 'Leased'), h('th', {class: 'num'}, 'Done'),
      h('th', null, 'Last heard'), h('th', null, 'Health'))),
    wbody);
  const workersBody = h('div', null, loading('Loading workers…'));
  const goneToggle = h('input', {type: 'checkbox', onchange: (e) => { showGone = e.target.checked; renderWorkers(); }});
  const goneLabel = h('span');
  const workerSummary = h('span', {class: 'muted'});

  root.append(
    h('div', {class: 'page-head'}, h('h1', null, 'Sweeps'), h('span', {class: 'spacer'}),
      h('a', {href: '#/new', class: 'button primary'}, 'New sweep')),
    h('section', {class: 'panel'}, sweepsErr, sweepsBody),
    h('section', {class: 'panel'},
      h('div', {class: 'panel-head'}, h('h2', null, 'Workers'), workerSummary, h('span', {class: 'spacer'}),
        h('label', {class: 'check', hidden: true}, goneToggle, goneLabel)),
      workersErr, workersBody));

  function makeRow(s) {
    const bar = progressBar();
    const r = {
      sweep: s, rate: null, eta: null, bar,
      name: h('a', {href: '#/sweeps/' + s.id}),
      state: h('td', {class: 'state'}),
      progress: h('td', {class: 'progress progress-cell'}),
      ptext: h('div', {class: 'progress-text'}),
      rateTd: h('td', {class: 'rate num'}),
      etaTd: h('td', {class: 'eta num'}),
      created: h('td', {class: 'nowrap muted'}),
      actions: h('td', {class: 'actions'}),
    };
    r.progress.append(bar.el, r.ptext);
    r.tr = h('tr', {dataset: {sweepId: s.id}},
      h('td', {class: 'num'}, String(s.id)), h('td', {class: 'name'}, r.name), r.state, r.progress,
      r.rateTd, r.etaTd, r.created, r.actions);
    return r;
  }

  function paint(r) {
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
        onclick: (e) => cancel(r, e.currentTarget)}, 'Cancel'));
    } else if (!live && hasButton) {
      fill(r.actions);
    }
  }

  async function cancel(r, button) {
    const s = r.sweep;
    button.disabled = true;
    try {
      const res = await apiPost(`/api/v1/sweeps/${s.id}:cancel`, '', {signal: ctl.signal});
      r.sweep = res.sweep;
      paint(r);
      syncStreams();
    } catch (e) {
      button.disabled = false;
      if (e.name !== 'AbortError') showError(sweepsErr, e, `Cancel sweep ${s.id}`);
    }
  }

  function syncStreams() {
    const want = [...rows.values()].filter((r) => LIVE.has(r.sweep.state))
      .sort((a, b) => b.sweep.id - a.sweep.id).slice(0, MAX_STREAMS).map((r) => r.sweep.id);
    for (const [id, st] of streams) {
      if (!want.includes(id)) { st.close(); streams.delete(id); }
    }
    for (const id of want) {
      if (streams.has(id)) continue;
      const st = openEvents(`/api/v1/sweeps/${id}/events`, {
        signal: ctl.signal,
        onEvent: (name, data) => {
          if (name !== 'progress' || !data || !data.sweep) return;
          const r = rows.get(id);
          if (!r) return;
          r.sweep = data.sweep;
          r.rate = data.trials_per_second;
          r.eta = data.eta_seconds;
          paint(r);
        },
        reconnect: () => { const r = rows.get(id); return !!r && LIVE.has(r.sweep.state) && streams.has(id); },
        onEnd: () => { streams.delete(id); },
        onError: () => {},
      });
      streams.set(id, st);
    }
  }

  let busy = false;
  async function loadSweeps() {
    if (busy) return;
    busy = true;
    try {
      const res = await api('/api/v1/sweeps?page_size=200', {signal: ctl.signal});
      showError(sweepsErr, null);
      const list = res.sweeps || [];
      if (!list.length) {
        fill(sweepsBody, empty('No sweeps yet — start one from ', h('a', {href: '#/new'}, 'New sweep'), '.'));
        rows.clear();
        return;
      }
      if (!sweepsBody.contains(table)) fill(sweepsBody, h('div', {class: 'table-wrap'}, table));
      const seen = new Set();
      list.forEach((s, i) => {
        seen.add(s.id);
        let r = rows.get(s.id);
        if (!r) { r = makeRow(s); rows.set(s.id, r); }
        // The stream is fresher than the poll for streamed sweeps.
        if (!streams.has(s.id) || !LIVE.has(s.state)) r.sweep = s;
        paint(r);
        if (tbody.children[i] !== r.tr) tbody.insertBefore(r.tr, tbody.children[i] || null);
      });
      for (const [id, r] of rows) {
        if (!seen.has(id)) { r.tr.remove(); rows.delete(id); }
      }
      syncStreams();
    } catch (e) {
      if (e.name !== 'AbortError') showError(sweepsErr, e, 'Sweeps');
      if (sweepsBody.querySelector('.loading')) fill(sweepsBody);
    } finally {
      busy = false;
    }
  }

  function renderWorkers() {
    const connected = workers.filter((w) => w.connected);
    const gone = workers.length - connected.length;
    setText(goneLabel, `show disconnected (${gone})`);
    goneToggle.parentElement.hidden = gone === 0;
    const threads = connected.reduce((a, w) => a + (w.threads || 0), 0);
    const rate = connected.reduce((a, w) => a + (w.trials_per_second || 0), 0);
    setText(workerSummary, connected.length
      ? `${connected.length} connected · ${threads} thread${threads === 1 ? '' : 's'} · ${fmtRate(rate)} trials/s` : '');
    const shown = showGone ? workers : connected;
    if (!shown.length) {
      fill(workersBody, empty('No workers connected. Start one with ',
        h('code', null, 'vigil-worker --server HOST:PORT'), '.'));
      return;
    }
    if (!workersBody.contains(wtable)) fill(workersBody, h('div', {class: 'table-wrap'}, wtable));
    const now = Date.now();
    fill(wbody, shown.map((w) => h('tr', {dataset: {workerId: w.id}, class: w.connected ? '' : 'muted'},
      h('td', {class: 'name'}, h('span', {class: 'dot' + (w.connected ? ' on' : ''), title: w.connected ? 'connected' : 'not heard within the lease period'}), w.name || '(unnamed)'),
      h('td', {class: 'host'}, w.host || ''),
      h('td', {class: 'threads num'}, String(w.threads)),
      h('td', {class: 'rate num'}, fmtRate(w.trials_per_second)),
      h('td', {class: 'leased num'}, String(w.leased ?? '')),
      h('td', {class: 'done num'}, String(w.done ?? '')),
      h('td', {class: 'heard nowrap', dataset: {ms: w.last_heard_unix_ms}}, fmtAgo(w.last_heard_unix_ms, now)),
      // A worker's own errors (a map it cannot get, no memory) are charged to
      // it, never to its trials; vigild pauses one that keeps failing.
      h('td', {class: 'health', title: w.last_error || ''},
        w.healthy === false
          ? h('span', {class: 'badge state-failed'}, `unhealthy · ${w.recent_errors} error${w.recent_errors === 1 ? '' : 's'}`)
          : h('span', {class: 'badge state-done'}, 'ok')))));
  }

  async function loadWorkers() {
    try {
      const res = await api('/api/v1/workers', {signal: ctl.signal});
      showError(workersErr, null);
      workers = res.workers || [];
      renderWorkers();
    } catch (e) {
      if (e.name !== 'AbortError') showError(workersErr, e, 'Workers');
      if (workersBody.querySelector('.loading')) fill(workersBody);
    }
  }

  // "3 s ago" keeps counting between polls.
  function tickHeard() {
    const now = Date.now();
    for (const td of wbody.querySelectorAll('td.heard')) setText(td, fmtAgo(Number(td.dataset.ms), now));
  }

  loadSweeps();
  loadWorkers();
  timers.push(setInterval(() => { loadSweeps(); loadWorkers(); }, POLL_MS));
  timers.push(setInterval(tickHeard, 1000));

  return {
    unmount() {
      ctl.abort();
      timers.forEach(clearInterval);
      for (const st of streams.values()) st.close();
    },
  };
}
