// A sweep's header panel: its name and state, the progress bar, the
// counters (done, failed, rate, ETA, created, finished), the Cancel button
// and the spec. A plain object of its elements (newHeader) and functions
// that paint whatever sweep they are given; where the sweep comes from
// (GET, the progress stream, the cancel answer) is the page's business.

import {h, fill, setText, progressBar, stateBadge} from '../../dom.js';
import {fmtRate, fmtDuration, fmtTime} from '../../format.js';
import {LIVE} from './progress.js';

// onCancel: run on a click of Cancel (the button is disabled until it
// settles).
export function newHeader(id, onCancel) {
  const stat = (label) => {
    const value = h('div', {class: 'value'}, '—');
    return {value, el: h('div', {class: 'stat'}, h('div', {class: 'label'}, label), value)};
  };
  const hd = {
    id,
    title: h('h1', {id: 'sweep-title'}),
    state: h('span', {id: 'sweep-state'}),
    cancel: h('button', {id: 'cancel-sweep', type: 'button', class: 'danger', hidden: true,
      title: 'Cancel the sweep: trials not done yet will not run'}, 'Cancel sweep'),
    bar: progressBar(),
    done: stat('Done'), failed: stat('Failed'), rate: stat('Trials/s'), eta: stat('ETA'),
    created: stat('Created'), finished: stat('Finished'),
    spec: h('pre'),
    variants: h('ul', {id: 'sweep-variants', class: 'variants', hidden: true}),
  };
  hd.progress = h('div', {id: 'sweep-progress', class: 'big-progress'}, hd.bar.el);
  hd.cancel.addEventListener('click', async () => {
    hd.cancel.disabled = true;
    try {
      await onCancel();
    } finally {
      hd.cancel.disabled = false;
    }
  });
  return hd;
}

export function headerSection(hd) {
  return h('section', {class: 'panel'},
    h('div', {class: 'page-head'}, hd.title, hd.state, h('span', {class: 'spacer'}), hd.cancel),
    hd.progress,
    h('div', {class: 'stats'}, hd.done.el, hd.failed.el, hd.rate.el, hd.eta.el, hd.created.el, hd.finished.el),
    hd.variants,
    h('details', {class: 'spec', style: {marginTop: '12px'}}, h('summary', null, 'Spec'), hd.spec));
}

// sweep: the whole sweep as known; rate and eta from the progress stream
// (undefined: keep what is shown).
export function paintHeader(hd, sweep, rate, eta) {
  const {id} = hd;
  setText(hd.title, sweep.name || `sweep ${id}`);
  document.title = `${sweep.name || 'sweep ' + id} — vigil`;
  if (hd.state.textContent !== sweep.state) fill(hd.state, stateBadge(sweep.state));
  hd.progress.dataset.done = String(sweep.done);
  hd.progress.dataset.total = String(sweep.total);
  hd.progress.dataset.failed = String(sweep.failed);
  hd.bar.set(sweep.done, sweep.total, sweep.failed);
  hd.bar.el.classList.toggle('complete', sweep.state === 'done');
  const pct = sweep.total ? ((100 * sweep.done) / sweep.total).toFixed(1) : '0';
  setText(hd.done.value, `${sweep.done} / ${sweep.total} (${pct}%)`);
  setText(hd.failed.value, String(sweep.failed));
  hd.failed.value.style.color = sweep.failed ? 'var(--bad)' : '';
  const live = LIVE.has(sweep.state);
  if (rate !== undefined) setText(hd.rate.value, live ? fmtRate(rate) : '—');
  if (eta !== undefined) setText(hd.eta.value, live ? fmtDuration(eta) : '—');
  if (!live) { setText(hd.rate.value, '—'); setText(hd.eta.value, '—'); }
  setText(hd.created.value, fmtTime(sweep.created_unix_ms));
  setText(hd.finished.value, sweep.finished_unix_ms ? fmtTime(sweep.finished_unix_ms) : '—');
  hd.cancel.hidden = !live;
}

export function paintSpec(hd, spec) {
  hd.spec.textContent = JSON.stringify(spec ?? {}, null, 2);
  // A spec with variants is a union of grids (docs/SWEEPS.md): one line
  // per variant, its own parameters as the spec gives them.
  const variants = Array.isArray(spec && spec.variants) ? spec.variants : [];
  fill(hd.variants, variants.map((v, i) => h('li', null, `variant ${i}: ${variantLabel(v)}`)));
  hd.variants.hidden = !variants.length;
}

// "roles=give-up give_up_after=[100, 300] k=[2, 6]", as `vigil sweep expand` prints it.
export function variantLabel(v) {
  if (!v || typeof v !== 'object') return String(v);
  const text = (x) => (Array.isArray(x) ? `[${x.map(text).join(', ')}]`
    : x && typeof x === 'object' ? JSON.stringify(x) : String(x));
  const keys = Object.keys(v).filter((k) => k !== 'k').sort();
  if ('k' in v) keys.push('k');
  return keys.map((k) => `${k}=${text(v[k])}`).join(' ') || '(the grid)';
}
