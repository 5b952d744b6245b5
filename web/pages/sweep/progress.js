// A running sweep's live progress: vigild's SSE /events stream (progress
// events; it closes when the sweep ends, so its end reads the sweep once
// more) and a timer that re-reads what is slower to change every
// RESULTS_MS (vigild caches /results for as long). Both stop when the
// sweep has ended, and the page hears of the end once. A plain object
// (newProgress) and functions over it.

import {api, openEvents} from '../../api.js';

export const LIVE = new Set(['queued', 'running']);
const RESULTS_MS = 5000;

// id: the sweep. signal: aborts the requests. live(): whether the page's
// sweep still runs. paint(sweep, rate, eta): a progress update. tick():
// every RESULTS_MS. ended(): once, when the sweep has ended. error(e): the
// stream failed.
export function newProgress(id, {signal, live, paint, tick, ended, error}) {
  return {id, signal, live, paint, tick, ended, error, stream: null, timer: 0, done: false};
}

export function watchProgress(w) {
  const {id, signal} = w;
  w.stream = openEvents(`/api/v1/sweeps/${id}/events`, {
    signal,
    onEvent: (name, data) => {
      if (name !== 'progress' || !data || !data.sweep) return;
      w.paint(data.sweep, data.trials_per_second, data.eta_seconds);
      if (!LIVE.has(data.sweep.state)) progressEnded(w);
    },
    reconnect: () => !w.done && w.live(),
    onEnd: async () => {
      // The stream closes when the sweep ends: read its final state.
      try {
        const res = await api(`/api/v1/sweeps/${id}`, {signal});
        w.paint(res.sweep);
        if (!LIVE.has(res.sweep.state)) progressEnded(w);
      } catch (_) { /* shown by the next poll */ }
    },
    onError: (e) => { if (e.status) w.error(e); },
  });
  w.timer = setInterval(w.tick, RESULTS_MS);
}

// The sweep has ended: stop watching and tell the page (once). quiet: it
// had ended before the page watched, nothing to tell.
export function progressEnded(w, quiet = false) {
  if (w.done) return;
  w.done = true;
  stopProgress(w);
  if (!quiet) w.ended();
}

export function stopProgress(w) {
  if (w.timer) { clearInterval(w.timer); w.timer = 0; }
  if (w.stream) { w.stream.close(); w.stream = null; }
}
