// The sweep page's trial table: one server-side page at a time from
// GET /sweeps/{id}/trials (offset, page_size, order_by, filter), so a
// 87,480-trial sweep never comes to the browser whole. Click a header to
// sort (again to reverse), type in a column's filter box (Enter or change
// applies: "OP VALUE" with OP one of = != < <= > >= ~, where ~ is "contains"
// for text columns; a bare value means "=" — exact, so "pso" does not also
// match "hcpso"), click a row to open the trial. A filter takes values as
// the table shows them: "HC-PSO" is the algorithm hcpso, "12.35" an
// idleness shown so. The foot jumps to a page or to a row of the order,
// and a new page size keeps the first row shown. "Group by" asks the
// server for the filtered rows' groups (counts and raw medians); a click
// on a group filters the table to it. The CSV button downloads
// results.csv through fetch + Blob so the token stays in a header.
// One plain object (trialTable builds it: the query, its elements) and
// functions over it; the page gets {el, refresh}.

import {api, downloadFile, getMap, noteTrialState, prefetchEvents, replayPath} from '../api.js';
import {h, fill, afterFrame, setText, showError, errorBox, stateBadge, navigate, sortButton, markSorted} from '../dom.js';
import {fmtIdle, fmtInt, fmtCount, algorithmName} from '../format.js';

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
  {col: 'roles', label: 'Roles', type: TEXT, title: 'role policy (k is the initial split)'},
  {col: 'idleness', label: 'Idleness', type: NUM, title: 'mean node idleness (steps)'},
  {col: 'ttf', label: 'TTF', type: NUM, title: 'time to find (steps)'},
  {col: 'found', label: 'Found', type: BOOL},
  {col: 'role_switches', label: 'Switches', type: NUM, title: 'role switches (robots changing between patrol and search)'},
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
    case 'role_switches': return v === null || v === undefined ? '—' : fmtInt(v);
    case 'worker': return v === null || v === undefined ? '' : String(v);
    case 'algorithm': return v === null || v === undefined ? '' : algorithmName(v);
    default: return v === null || v === undefined ? '' : String(v);
  }
}

const DISTRIBUTION_NAMES = ['All Patrol', 'Patrol Skew', '50/50', 'Search Skew', 'All Search'];

// A value as typed (as the table shows it) to the value vigild compares:
// algorithm display names to their stored names ("HC-PSO" -> "hcpso"),
// other text and booleans matched without regard to case.
function storedValue(col, v) {
  switch (col) {
    case 'algorithm': return v.toLowerCase().replace(/[-\s]/g, '');
    case 'state': case 'pm': case 'found': case 'roles': return v.toLowerCase();
    case 'comm_range': return /^(global|∞|inf)$/i.test(v) ? 'global' : v;
    case 'distribution': return DISTRIBUTION_NAMES.find((d) => d.toLowerCase() === v.toLowerCase()) || v;
    default: return v;
  }
}

// "<=5" -> ["col<=5"]; "~Skew" -> ["col~Skew"]; "5" -> ["col=5"]; "" -> [].
// An idleness typed as shown (two decimals) matches what rounds to it.
export function filterTerms(col, raw) {
  const v = raw.trim();
  if (!v) return [];
  const m = /^(!=|<=|>=|=|<|>|~)\s*(.*)$/.exec(v);
  const op = m ? m[1] : '=', value = storedValue(col, (m ? m[2] : v).trim());
  if (col === 'idleness' && op === '=' && /^-?\d+\.\d{1,2}$/.test(value)) {
    const half = 0.5 * Math.pow(10, -value.split('.')[1].length), x = Number(value);
    return [`${col}>=${x - half}`, `${col}<${x + half}`];
  }
  return [col + op + value];
}

// The first term of filterTerms, or null.
export function filterTerm(col, raw) {
  return filterTerms(col, raw)[0] || null;
}

const GROUPABLE = ['state', 'map', 'n', 'k', 'algorithm', 'comm_range', 'pm', 'source', 'repeat', 'distribution', 'roles', 'found', 'worker', 'attempts'];

export function trialTable(sweepId, {signal, pageSize = 50} = {}) {
  const t = {
    sweepId, signal,
    offset: 0, order: 'index', desc: false, filter: '', size: pageSize, groupBy: '',
    total: 0, seq: 0, groupSeq: 0,   // seq: the newest load; answers to earlier ones are dropped
    err: errorBox('trial-error'),
    heads: new Map(), inputs: new Map(),
    tbody: h('tbody'),
    rowOf: new WeakMap(),   // tr -> its trial row (listenRows)
    count: h('span', {id: 'trial-count', class: 'nowrap'}, 'Loading…'),
    prefetchedMaps: new Set(),
  };
  t.table = h('table', {id: 'trial-table', class: 'data compact'}, h('thead', null, headRow(t), filterRow(t)), t.tbody);
  t.prev = h('button', {id: 'trial-prev', type: 'button', disabled: true, onclick: () => go(t, -1)}, '‹ Prev');
  t.next = h('button', {id: 'trial-next', type: 'button', disabled: true, onclick: () => go(t, 1)}, 'Next ›');
  t.emptyRow = h('tr', null, h('td', {colspan: COLUMNS.length, class: 'empty'}, 'No trials match.'));
  t.pageInput = h('input', {id: 'trial-page', type: 'number', min: 1, step: 1, value: 1, class: 'narrow', 'aria-label': 'page'});
  t.pages = h('span', {class: 'muted nowrap', id: 'trial-pages'}, 'of —');
  t.rowInput = h('input', {id: 'trial-row', type: 'number', min: 1, step: 1, class: 'narrow', placeholder: 'row',
    'aria-label': 'go to row', title: 'Go to this row of the table as sorted and filtered (Enter)'});
  const onEnter = (el, fn) => {
    el.addEventListener('keydown', (e) => { if (e.key === 'Enter') fn(); });
    el.addEventListener('change', fn);
  };
  onEnter(t.pageInput, () => jumpToPage(t, Number(t.pageInput.value)));
  onEnter(t.rowInput, () => { if (t.rowInput.value !== '') jumpToRow(t, Number(t.rowInput.value)); });
  const sizeSel = h('select', {id: 'trial-page-size', 'aria-label': 'rows per page', onchange: (e) => {
    t.size = Number(e.target.value);   // the first row shown stays first
    load(t);
  }}, [25, 50, 100, 200].map((n) => h('option', {value: n, selected: n === t.size}, n + ' / page')));
  const clearBtn = h('button', {type: 'button', class: 'small', onclick: () => {
    for (const i of t.inputs.values()) i.value = '';
    apply(t);
  }}, 'Clear filters');
  t.groupSel = h('select', {id: 'trial-group', 'aria-label': 'group by', onchange: () => { t.groupBy = t.groupSel.value; loadGroups(t); }},
    h('option', {value: ''}, 'no grouping'),
    GROUPABLE.map((c) => h('option', {value: c}, 'by ' + COLUMNS.find((x) => x.col === c).label.toLowerCase())));
  t.groupBox = h('div', {id: 'trial-groups', hidden: true});

  markSort(t);
  listenRows(t);
  t.tbody.append(h('tr', null, h('td', {colspan: COLUMNS.length, class: 'empty'}, 'Loading trials…')));
  const el = h('div', null,
    h('div', {class: 'table-foot'}, h('label', null, 'Group ', t.groupSel), h('span', {class: 'spacer'})),
    t.groupBox,
    t.err,
    h('div', {class: 'table-wrap trial-wrap', tabindex: 0, role: 'region', 'aria-label': 'trial table'}, t.table),
    h('div', {class: 'table-foot'}, t.count, t.prev, t.next,
      h('label', {class: 'nowrap'}, 'Page ', t.pageInput, ' ', t.pages), h('label', {class: 'nowrap'}, 'Row ', t.rowInput),
      sizeSel, clearBtn, h('span', {class: 'spacer'}),
      h('span', {class: 'muted'}, 'Click a row to open the trial viewer.'), csvButton(t)));
  load(t);
  return {
    el,
    refresh: () => { load(t); if (t.groupBy) loadGroups(t); },
    // Filters to these values (as the table shows them), the others cleared.
    setFilters(values) {
      for (const [col, input] of t.inputs) input.value = values[col] !== undefined ? String(values[col]) : '';
      apply(t);
      t.table.scrollIntoView({block: 'nearest'});
    },
  };
}

function jumpToPage(t, n) {
  const pages = Math.max(1, Math.ceil(t.total / t.size));
  if (!Number.isFinite(n)) return;
  const p = Math.min(Math.max(1, Math.round(n)), pages);
  t.offset = (p - 1) * t.size;
  load(t);
}

// Row n (1-based, in the table's order) on the page, marked.
function jumpToRow(t, n) {
  if (!Number.isFinite(n) || t.total <= 0) return;
  const row = Math.min(Math.max(1, Math.round(n)), t.total) - 1;
  t.offset = Math.floor(row / t.size) * t.size;
  t.markRow = row;
  load(t);
}

function headRow(t) {
  return h('tr', null, COLUMNS.map((c) => {
    const th = h('th', {dataset: {col: c.col}, class: 'sortable' + (c.type === NUM ? ' num' : ''),
      title: (c.title ? c.title + ' — ' : '') + 'click to sort', onclick: () => sortBy(t, c.col)}, sortButton(c.label));
    t.heads.set(c.col, th);
    return th;
  }));
}

function filterRow(t) {
  return h('tr', {class: 'filters'}, COLUMNS.map((c) => {
    const input = h('input', {
      type: 'text', class: 'filter', dataset: {col: c.col}, 'aria-label': 'filter ' + c.col,
      placeholder: c.type === TEXT ? '= or ~' : '=',
      title: c.type === TEXT ? 'a bare value must match exactly; ~VALUE = contains, !=VALUE = anything else (Enter applies)'
        : 'a bare value means =; or !=, <, <=, >, >= VALUE (Enter applies)',
    });
    input.addEventListener('keydown', (e) => { if (e.key === 'Enter') apply(t); });
    input.addEventListener('change', () => apply(t));
    t.inputs.set(c.col, input);
    return h('th', null, input);
  }));
}

function csvButton(t) {
  const {sweepId} = t;
  const csv = h('button', {id: 'trial-csv', type: 'button', title: 'The whole trial table as CSV (vigil export)'}, 'Download CSV');
  csv.addEventListener('click', async () => {
    csv.disabled = true;
    setText(csv, 'Downloading…');
    try {
      await downloadFile(`/api/v1/sweeps/${sweepId}/results.csv`, `vigil-sweep-${sweepId}.csv`, {signal: t.signal});
    } catch (e) {
      if (e.name !== 'AbortError') showError(t.err, e, 'CSV');
    } finally {
      csv.disabled = false;
      setText(csv, 'Download CSV');
    }
  });
  return csv;
}

function markSort(t) {
  for (const [col, th] of t.heads) markSorted(th, col === t.order ? (t.desc ? 'desc' : 'asc') : null);
}

function sortBy(t, col) {
  if (col === t.order) t.desc = !t.desc;
  else { t.order = col; t.desc = false; }
  t.offset = 0;
  markSort(t);
  load(t);
}

function apply(t) {
  const terms = [];
  for (const c of COLUMNS) {
    const input = t.inputs.get(c.col);
    input.classList.remove('bad');
    terms.push(...filterTerms(c.col, input.value));
  }
  const f = terms.join(';');
  if (f === t.filter) return;
  t.filter = f;
  t.offset = 0;
  load(t);
  if (t.groupBy) loadGroups(t);
}

// The filtered rows' groups by t.groupBy (none: the box hidden).
async function loadGroups(t) {
  const my = ++t.groupSeq, col = t.groupBy;
  if (!col) { t.groupBox.hidden = true; fill(t.groupBox); return; }
  const q = new URLSearchParams({group_by: col});
  if (t.filter) q.set('filter', t.filter);
  t.groupBox.hidden = false;
  t.groupBox.classList.add('busy');
  try {
    const res = await api(`/api/v1/sweeps/${t.sweepId}/trials?${q}`, {signal: t.signal});
    if (my !== t.groupSeq) return;
    const c = COLUMNS.find((x) => x.col === col);
    const shown = (v) => (col === 'algorithm' ? algorithmName(v) : v);
    const groups = res.groups || [];
    fill(t.groupBox, h('div', {class: 'table-wrap scroll-y', tabindex: 0, role: 'region', 'aria-label': 'trial groups'}, h('table', {class: 'data compact', id: 'trial-group-table'},
      h('thead', null, h('tr', null, h('th', null, c.label), h('th', {class: 'num'}, 'Trials'), h('th', {class: 'num'}, 'Done'),
        h('th', {class: 'num'}, 'Found'), h('th', {class: 'num', title: 'median of the done trials\u2019 mean node idleness'}, 'Median idleness (steps)'),
        h('th', {class: 'num', title: 'median of the done trials\u2019 time to find'}, 'Median TTF (steps)'))),
      h('tbody', null, groups.map((g) => h('tr', {class: 'clickable', dataset: {value: g.values[0]},
        title: 'Filter the table to this group', onclick: () => {
          t.inputs.get(col).value = shown(g.values[0]);
          t.groupSel.value = ''; t.groupBy = '';
          loadGroups(t);
          apply(t);
        }},
      h('td', null, h('button', {type: 'button', class: 'link'}, shown(g.values[0]))), h('td', {class: 'num'}, fmtCount(g.trials)), h('td', {class: 'num'}, fmtCount(g.done)),
      h('td', {class: 'num'}, g.done ? `${fmtCount(g.found)} (${Math.round((100 * g.found) / g.done)}%)` : '—'),
      h('td', {class: 'num'}, fmtIdle(g.median_idleness)), h('td', {class: 'num'}, fmtInt(g.median_ttf))))))),
    h('div', {class: 'plot-caption'}, `${fmtCount(groups.length)} groups of ${fmtCount(res.total_size)} trials` +
      (res.more ? ' (only the first 2,000 shown)' : '') + '. Click a group to filter the table to it.'));
  } catch (e) {
    if (e.name === 'AbortError' || my !== t.groupSeq) return;
    fill(t.groupBox);
    showError(t.err, e, 'Group by');
  } finally {
    if (my === t.groupSeq) t.groupBox.classList.remove('busy');
  }
}

function go(t, dir) {
  t.offset = Math.max(0, t.offset + dir * t.size);
  load(t);
}

// A done trial's replay starts at the press of the button on its row
// (the click comes tens of milliseconds later, at the release), and
// vigild re-runs it while the page changes; the viewer takes the stream.
function prefetch(t, r) {
  noteTrialState(t.sweepId, r.index, r.state, r.map, r.source, r.idleness, r.worker);
  if (r.state === 'done') prefetchEvents(replayPath(`/api/v1/sweeps/${t.sweepId}/trials/${r.index}`));
}

function open(t, r) {
  prefetch(t, r);
  navigate(`#/sweeps/${t.sweepId}/trials/${r.index}`);
}

// The maps of the rows shown, fetched and decoded while the page is idle,
// so a click on a row draws the trial without waiting for its map.
function prefetchMaps(t, rows) {
  const names = [...new Set(rows.map((r) => r.map).filter((m) => m && !t.prefetchedMaps.has(m)))];
  if (!names.length) return;
  const fetchAll = () => { for (const m of names) { t.prefetchedMaps.add(m); getMap(m).catch(() => t.prefetchedMaps.delete(m)); } };
  if (window.requestIdleCallback) requestIdleCallback(fetchAll, {timeout: 1000}); else setTimeout(fetchAll, 200);
}

async function load(t) {
  const my = ++t.seq;
  const q = new URLSearchParams({offset: String(t.offset), page_size: String(t.size), order_by: t.order + (t.desc ? ' desc' : '')});
  if (t.filter) q.set('filter', t.filter);
  t.table.classList.add('busy');
  try {
    const res = await api(`/api/v1/sweeps/${t.sweepId}/trials?${q}`, {signal: t.signal});
    if (my !== t.seq) return;
    showError(t.err, null);
    t.total = res.total_size || 0;
    const rows = res.trials || [];
    if (!rows.length && t.offset > 0 && t.total > 0) {   // the filter shrank the table under us
      t.offset = Math.max(0, Math.floor((t.total - 1) / t.size) * t.size);
      load(t);
      return;
    }
    fillRows(t, rows, my, t.markRow !== undefined);
    if (t.markRow !== undefined) {
      const tr = t.tbody.children[t.markRow - t.offset];
      if (tr && tr.dataset.index !== undefined) { tr.classList.add('marked'); tr.scrollIntoView({block: 'nearest'}); }
      t.markRow = undefined;
    }
    prefetchMaps(t, rows);
    setText(t.count, t.total ? `${fmtCount(t.offset + 1)}–${fmtCount(t.offset + rows.length)} of ${fmtCount(t.total)}` : '0 of 0');
    t.table.dataset.offset = String(t.offset);
    const pages = Math.max(1, Math.ceil(t.total / t.size));
    t.pageInput.max = String(pages);
    if (document.activeElement !== t.pageInput) t.pageInput.value = String(Math.floor(t.offset / t.size) + 1);
    setText(t.pages, `of ${fmtCount(pages)}`);
    t.prev.disabled = t.offset <= 0;
    t.next.disabled = t.offset + rows.length >= t.total;
  } catch (e) {
    if (e.name === 'AbortError' || my !== t.seq) return;
    showError(t.err, e, 'Trials');
    // vigild unreachable: the rows shown stay (the retry reloads them).
    if (e.status === 0) return;
    // The rows shown were of the previous query: not of this one.
    fill(t.tbody, h('tr', null, h('td', {colspan: COLUMNS.length, class: 'empty'}, 'No rows: the query failed (see above).')));
    setText(t.count, '—');
    setText(t.pages, 'of —');
    t.total = 0;
    t.prev.disabled = true;
    t.next.disabled = true;
    const m = /'([a-z_]+)\s*(!=|<=|>=|=|<|>|~)/.exec(e.message || '');
    if (e.status === 400 && m && t.inputs.has(m[1])) t.inputs.get(m[1]).classList.add('bad');
  } finally {
    if (my === t.seq) t.table.classList.remove('busy');
  }
}

// The page's rows into the table. The box shows about 21 rows (its
// max-height in style.css), so the first FIRST_ROWS go in now and the rest
// of the page in a task after the frame that draws them: the first frame
// lays out and paints only the rows in view, not the whole page of 50 (or
// 1,000). `all` puts every row in at once (a row to be scrolled to). A
// newer load (seq) drops the rest of an older one.
function fillRows(t, rows, seq, all) {
  if (!rows.length) { fill(t.tbody, t.emptyRow); return; }
  const now = all ? rows.length : FIRST_ROWS;
  fill(t.tbody, rows.slice(0, now).map((r) => trialRow(t, r)));
  if (rows.length <= now) return;
  afterFrame(() => {
    if (seq !== t.seq || t.signal?.aborted) return;
    const frag = document.createDocumentFragment();
    for (const r of rows.slice(now)) frag.appendChild(trialRow(t, r));
    t.tbody.appendChild(frag);
  });
}

const FIRST_ROWS = 24;

// A row is a clone of one template row (ROW) with its texts set; the
// clicks and presses on rows are heard once, on the tbody (listenRows).
const ROW = h('tr', {class: 'clickable'}, COLUMNS.map((c) => h('td', {dataset: {col: c.col}, class: c.type === NUM ? 'num' : ''})));

function trialRow(t, r) {
  const tr = ROW.cloneNode(true);
  tr.dataset.index = r.index;
  t.rowOf.set(tr, r);
  const tds = tr.children;
  for (let i = 0; i < COLUMNS.length; ++i) {
    const col = COLUMNS[i].col, td = tds[i], text = cellText(col, r);
    if (col === 'state') td.append(stateBadge(text));
    else if (col === 'index') td.append(h('a', {href: `#/sweeps/${t.sweepId}/trials/${r.index}`}, text));
    else if (col === 'algorithm') { td.textContent = text; td.title = text; }
    else td.textContent = text;
    if (col === 'found' && r.found === true) td.classList.add('yes');
  }
  return tr;
}

// A press on a row prefetches its trial; a click opens it. A click on the
// row's link with a modifier is the browser's (a new tab or window).
function listenRows(t) {
  const rowAt = (e) => {
    const tr = e.target.closest('tr');
    return tr ? t.rowOf.get(tr) : undefined;
  };
  t.tbody.addEventListener('pointerdown', (e) => {
    const r = rowAt(e);
    if (r && e.button === 0 && !e.ctrlKey && !e.metaKey && !e.shiftKey) prefetch(t, r);
  });
  t.tbody.addEventListener('click', (e) => {
    const r = rowAt(e);
    if (!r) return;
    if (e.target.closest('a') && (e.ctrlKey || e.metaKey || e.shiftKey)) return;
    e.preventDefault();
    open(t, r);
  });
}
