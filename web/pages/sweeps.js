// Sweeps page (#/sweeps): every sweep with its live progress, and the
// workers vigild has heard from. The list is polled every few seconds (new
// sweeps, state changes); each running sweep's progress, rate and ETA come
// from its SSE /events stream. Browsers allow ~6 connections per host, so
// at most MAX_STREAMS sweeps are streamed at once; the others still move
// with the poll (without rate and ETA).
// mount composes the two panels, each a module under sweeps/: the sweeps
// table with its streams (list.js) and the workers (workers.js).

import {h} from '../dom.js';
import {newSweepList, sweepListSection, loadSweeps, closeSweepList} from './sweeps/list.js';
import {newWorkers, workersSection, loadWorkers, tickHeard} from './sweeps/workers.js';

const POLL_MS = 3000;

export function mount(root) {
  const ctl = new AbortController();
  const list = newSweepList(ctl.signal);
  const workers = newWorkers(ctl.signal);
  root.append(
    h('div', {class: 'page-head'}, h('h1', null, 'Sweeps'), h('span', {class: 'spacer'}),
      h('a', {href: '#/new', class: 'button primary'}, 'New sweep')),
    sweepListSection(list),
    workersSection(workers));

  const drawn = loadSweeps(list);   // app.js: the page is drawn once the list is
  loadWorkers(workers);
  const timers = [
    setInterval(() => { loadSweeps(list); loadWorkers(workers); }, POLL_MS),
    setInterval(() => tickHeard(workers), 1000),
  ];

  return {
    drawn,
    unmount() {
      ctl.abort();
      timers.forEach(clearInterval);
      closeSweepList(list);
    },
  };
}
