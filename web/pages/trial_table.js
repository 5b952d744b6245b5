// The sweep page's trial table: one server-side page at a time from
// GET /sweeps/{id}/trials (offset, page_size, order_by, filter), so a
// 87,480-trial sweep never comes to the browser whole. Click a header to
// sort (again to reverse), type in a column's filter box (Enter or change
// applies: "OP VALUE" with OP one of = != < <= > >= ~, where ~ is "contains"
// for text columns; a bare value means "=" — exact, so "pso" does not also
// match "hcpso"), click a row to open the trial. The CSV button downloads
// results.csv through fetch + Blob so the token stays in a header.

import {api, downloadFile, getMap, noteTrialState, prefetchEvents, replayPath} from '../api.js';
import {h, fill, setText, showError, errorBox, stateBadge, navigate} from '../dom.js';
import {fmtIdle, fmtInt, algorithmName} from '../format.js';

const TEXT = 'text', NUM = 'num', BOOL = 'bool';
const COLUMNS = [
  {col: 'index', label: '#', type: NUM},
  {col: 'state', label: 'State', type: TEXT},
  {col: 'map', label: 'Map', type: TEXT},
  {col: 'n', label: 'N', type: NUM},
  {col: 'k', label: 'k', type: NUM},
  {col: 'algorithm', label: 'Algorithm', type: TEXT},
  {col: 'comm_range', label: 'Range', type: NUM, title: 'communication range (m or global)'},
  {col: 'pm', label: 'PM', type: BOOL, title: 'patrollers measure the signal'},
  {col: 'source', label: 'Source', type: TEXT},
  {col: 'repeat', label: 'Rep', type: NUM, title: 'repeat'},
  {col: 'seed', label: 'Seed', type: NUM},
  {col: 'distribution', label: 'Distribution', type: TEXT},
  {col: 'idleness', label: 'Idleness', type: NUM, title: 'mean node idleness (steps)'},
  {col: 'ttf', label: 'TTF', type: NUM, title: 'time to find (steps)'},
  {col: 'found', label: 'Found', type: BOOL},
  {col: 'worker', label: 'Worker', type: TEXT},
  {col: 'attempts', label: 'Att.', type: NUM, title: 'attempts (leases)'},
];

function cellText(col, row) {
  const v = row[col];
  switch (col) {
    case 'seed': return row.seed_text !== undefined ? String(row.seed_text) : (v ?? '');
    case 'idleness': return v === null || v === undefined ? '—' : fmtIdle(v);
    case 'ttf': return v === null || v === undefined ? '—' : fmtInt(v);
    case 'found': return v === null || v === undefined ? '—' : String(v);
    case 'worker': return v === null || v === undefined ? '' : String(v);
    case 'algorithm': return v ?? '';
    default: return v === null || v === undefined ? '' : String(v);
  }
}

// "<=5" -> "col<=5"; "~Skew" -> "col~Skew"; "5" -> "col=5"; "" -> null.
export function filterTerm(col, raw) {
  const v = raw.trim();
  if (!v) return null;
  const m = /^(!=|<=|>=|=|<|>|~)\s*(.*)$/.exec(v);
  if (m) return col + m[1] + m[2].trim();
  return col + '=' + v;
}

export function trialTable(sweepId, {signal, pageSize = 50} = {}) {
  let offset = 0, order = 'index', desc = false, filter = '';
  let total = 0, seq = 0, size = pageSize;
  const err = errorBox('trial-error');
  const heads = new Map();
  const inputs = new Map();

  const headRow = h('tr', null, COLUMNS.map((c) => {
    const th = h('th', {dataset: {col: c.col}, class: 'sortable' + (c.type === NUM ? ' num' : ''),
      title: (c.title ? c.title + ' — ' : '') + 'click to sort', onclick: () => sortBy(c.col)}, c.label);
    heads.set(c.col, th);
    return th;
  }));
  const filterRow = h('tr', {class: 'filters'}, COLUMNS.map((c) => {
    const input = h('input', {
      type: 'text', class: 'filter', dataset: {col: c.col}, 'aria-label': 'filter ' + c.col,
      placeholder: c.type === TEXT ? '= or ~' : '=',
      title: c.type === TEXT ? 'a bare value must match exactly; ~VALUE = contains, !=VALUE = anything else (Enter applies)'
        : 'a bare value means =; or !=, <, <=, >, >= VALUE (Enter applies)',
    });
    input.addEventListener('keydown', (e) => { if (e.key === 'Enter') apply(); });
    input.addEventListener('change', apply);
    inputs.set(c.col, input);
    return h('th', null, input);
  }));
  const tbody = h('tbody');
  const table = h('table', {id: 'trial-table', class: 'data compact'}, h('thead', null, headRow, filterRow), tbody);
  const count = h('span', {id: 'trial-count', class: 'nowrap'}, 'Loading…');
  const prev = h('button', {id: 'trial-prev', type: 'button', disabled: true, onclick: () => go(-1)}, '‹ Prev');
  const next = h('button', {id: 'trial-next', type: 'button', disabled: true, onclick: () => go(1)}, 'Next ›');
  const csv = h('button', {id: 'trial-csv', type: 'button', title: 'The whole trial table as CSV (vigil export)'}, 'Download CSV');
  const sizeSel = h('select', {'aria-label': 'rows per page', onchange: (e) => { size = Number(e.target.value); offset = 0; load(); }},
    [25, 50, 100, 200].map((n) => h('option', {value: n, selected: n === size}, n + ' / page')));
  const clearBtn = h('button', {type: 'button', class: 'small', onclick: () => {
    for (const i of inputs.values()) i.value = '';
    apply();
  }}, 'Clear filters');
  const emptyRow = h('tr', null, h('td', {colspan: COLUMNS.length, class: 'empty'}, 'No trials match.'));

  csv.addEventListener('click', async () => {
    csv.disabled = true;
    setText(csv, 'Downloading…');
    try {
      await downloadFile(`/api/v1/sweeps/${sweepId}/results.csv`, `vigil-sweep-${sweepId}.csv`, {signal});
    } catch (e) {
      if (e.name !== 'AbortError') showError(err, e, 'CSV');
    } finally {
      csv.disabled = false;
      setText(csv, 'Download CSV');
    }
  });

  function markSort() {
    for (const [col, th] of heads) {
      if (col === order) th.dataset.sort = desc ? 'desc' : 'asc';
      else delete th.dataset.sort;
    }
  }

  function sortBy(col) {
    if (col === order) desc = !desc;
    else { order = col; desc = false; }
    offset = 0;
    markSort();
    load();
  }

  function apply() {
    const terms = [];
    for (const c of COLUMNS) {
      const t = filterTerm(c.col, inputs.get(c.col).value);
      inputs.get(c.col).classList.remove('bad');
      if (t) terms.push(t);
    }
    const f = terms.join(';');
    if (f === filter) return;
    filter = f;
    offset = 0;
    load();
  }

  function go(dir) {
    offset = Math.max(0, offset + dir * size);
    load();
  }

  // A done trial's replay starts at the press of the button on its row
  // (the click comes tens of milliseconds later, at the release), and
  // vigild re-runs it while the page changes; the viewer takes the stream.
  function prefetch(r) {
    noteTrialState(sweepId, r.index, r.state, r.map, r.source);
    if (r.state === 'done') prefetchEvents(replayPath(`/api/v1/sweeps/${sweepId}/trials/${r.index}`));
  }
  function open(r) {
    prefetch(r);
    navigate(`#/sweeps/${sweepId}/trials/${r.index}`);
  }
  const pressed = (r) => (e) => {
    if (e.button === 0 && !e.ctrlKey && !e.metaKey && !e.shiftKey) prefetch(r);
  };

  // The maps of the rows shown, fetched and decoded while the page is idle,
  // so a click on a row draws the trial without waiting for its map.
  const prefetchedMaps = new Set();
  function prefetchMaps(rows) {
    const names = [...new Set(rows.map((r) => r.map).filter((m) => m && !prefetchedMaps.has(m)))];
    if (!names.length) return;
    const go = () => { for (const m of names) { prefetchedMaps.add(m); getMap(m).catch(() => prefetchedMaps.delete(m)); } };
    if (window.requestIdleCallback) requestIdleCallback(go, {timeout: 1000}); else setTimeout(go, 200);
  }

  async function load() {
    const my = ++seq;
    const q = new URLSearchParams({offset: String(offset), page_size: String(size), order_by: order + (desc ? ' desc' : '')});
    if (filter) q.set('filter', filter);
    table.classList.add('busy');
    try {
      const res = await api(`/api/v1/sweeps/${sweepId}/trials?${q}`, {signal});
      if (my !== seq) return;
      showError(err, null);
      total = res.total_size || 0;
      const rows = res.trials || [];
      if (!rows.length && offset > 0 && total > 0) {   // the filter shrank the table under us
        offset = Math.max(0, Math.floor((total - 1) / size) * size);
        load();
        return;
      }
      fill(tbody, rows.length ? rows.map((r) => h('tr', {dataset: {index: r.index}, class: 'clickable', onpointerdown: pressed(r), onclick: () => open(r)},
        COLUMNS.map((c) => {
          const text = cellText(c.col, r);
          const td = h('td', {dataset: {col: c.col}, class: c.type === NUM ? 'num' : ''});
          if (c.col === 'state') td.append(stateBadge(text));
          else if (c.col === 'index') td.append(h('a', {href: `#/sweeps/${sweepId}/trials/${r.index}`, onclick: (e) => {
            e.stopPropagation();
            if (e.ctrlKey || e.metaKey || e.shiftKey) return;   // a new tab: let the link be
            e.preventDefault();
            open(r);
          }}, text));
          else if (c.col === 'algorithm') { td.textContent = text; td.title = algorithmName(text); }
          else td.textContent = text;
          if (c.col === 'found' && r.found === true) td.classList.add('yes');
          return td;
        }))) : [emptyRow]);
      prefetchMaps(rows);
      setText(count, total ? `${offset + 1}–${offset + rows.length} of ${total}` : '0 of 0');
      prev.disabled = offset <= 0;
      next.disabled = offset + rows.length >= total;
    } catch (e) {
      if (e.name === 'AbortError' || my !== seq) return;
      showError(err, e, 'Trials');
      const m = /'([a-z_]+)\s*(!=|<=|>=|=|<|>|~)/.exec(e.message || '');
      if (e.status === 400 && m && inputs.has(m[1])) inputs.get(m[1]).classList.add('bad');
    } finally {
      if (my === seq) table.classList.remove('busy');
    }
  }

  markSort();
  tbody.append(h('tr', null, h('td', {colspan: COLUMNS.length, class: 'empty'}, 'Loading trials…')));
  const el = h('div', null,
    err,
    h('div', {class: 'table-wrap trial-wrap'}, table),
    h('div', {class: 'table-foot'}, count, prev, next, sizeSel, clearBtn, h('span', {class: 'spacer'}),
      h('span', {class: 'muted'}, 'Click a row to open the trial viewer.'), csv));
  load();
  return {el, refresh: load};
}
