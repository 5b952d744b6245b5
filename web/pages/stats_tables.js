// The sweep page's statistics tables (Mann-Whitney U and Fisher's exact
// test) from the results report. They have at most a few hundred rows, so
// they are sorted in the browser: click a header to sort, again to reverse.
// p-values show 3 significant digits and p < 0.05 is highlighted. Each
// table scrolls in a box about 14 rows high, and only the rows in and near
// that view are in the DOM (WINDOW rows, moved as the box scrolls; the
// rows in view go in first, the rest of the window a frame later; empty
// rows of the right height stand for the others, and aria-rowcount /
// aria-rowindex tell screen readers where they are): laying out the
// thousands of cells of every row made up most of the sweep page's load.

import {h, fill, afterFrame, sortButton, markSorted} from '../dom.js';
import {algorithmName, fmtP, fmtNorm, fmtNum, fmtInt} from '../format.js';

// columns: [{key, label, num?, fmt?(row), sortValue?(row), title?}]
function sortableTable(id, label, columns, {pCol = 'p'} = {}) {
  let rows = [], key = null, desc = false;
  const tbody = h('tbody');
  const ths = columns.map((c) => h('th', {
    class: 'sortable' + (c.num ? ' num' : ''), dataset: {col: c.key}, title: c.title || 'click to sort',
    onclick: () => { if (key === c.key) desc = !desc; else { key = c.key; desc = false; } render(); },
  }, sortButton(c.label)));
  const table = h('table', {id, class: 'data compact'}, h('thead', null, h('tr', {'aria-rowindex': '1'}, ths)), tbody);
  const note = h('div', {class: 'plot-caption'}, 'Loading…');

  // One row's cells, cloned from a template (cloning one row and setting
  // its texts costs a fraction of building each cell).
  const template = h('tr', null, columns.map((c) => h('td', {class: (c.num ? 'num' : '') + (c.key === pCol ? ' p-cell' : ''), dataset: {col: c.key}})));
  const text = (c, r) => (c.fmt ? c.fmt(r) : String(r[c.key] ?? ''));
  const wrap = h('div', {class: 'table-wrap scroll-y', tabindex: 0, role: 'region', 'aria-label': label}, table);
  let shown = [];          // the rows in table order
  let first = 0, count = 0;   // the window: shown[first .. first + count)
  let rowHeight = 0;       // measured on the first scroll (0: not yet)
  const trs = new Map();   // row -> its tr while in the window, for refresh

  function rowOf(r, i) {
    const tr = template.cloneNode(true);
    tr.setAttribute('aria-rowindex', String(i + 2));   // the head is row 1
    const sig = typeof r[pCol] === 'number' && r[pCol] < 0.05;
    if (sig) tr.className = 'sig-row';
    const tds = tr.children;
    for (let k = 0; k < columns.length; ++k) {
      tds[k].textContent = text(columns[k], r);
      if (sig && columns[k].key === pCol) tds[k].classList.add('sig');
    }
    trs.set(r, tr);
    return tr;
  }

  const gap = (rowsLeft) => h('tr', {class: 'gap', 'aria-hidden': 'true', style: {height: `${rowsLeft * (rowHeight || ROW_GUESS)}px`}},
    h('td', {colspan: columns.length}));

  // The rows from `from` (odd when not 0, so that the zebra stripes, which
  // count the gap row above, fall on the same rows as without it). `now`
  // rows go in at once; when that is fewer than the window, the whole window
  // follows in a task after the frame that draws them (a newer paint drops
  // it).
  let paints = 0;
  function paintWindow(from, now = WINDOW) {
    const my = ++paints;
    first = from > 0 ? from | 1 : 0;
    if (first >= shown.length) first = 0;
    const full = Math.min(WINDOW, shown.length - first);
    count = Math.min(now, full);
    if (count < full) afterFrame(() => { if (my === paints) paintWindow(first); });
    trs.clear();
    const frag = document.createDocumentFragment();
    if (first > 0) frag.appendChild(gap(first));
    for (let i = first; i < first + count; ++i) frag.appendChild(rowOf(shown[i], i));
    if (first + count < shown.length) frag.appendChild(gap(shown.length - first - count));
    fill(tbody, frag);
  }

  // On scroll: the window follows when the view nears its edge. The first
  // scroll measures a row and fixes the columns' widths (the rows in the
  // window would otherwise size them anew with each move).
  let pending = false;
  wrap.addEventListener('scroll', () => {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => {
      pending = false;
      if (!rowHeight) {
        const tr = trs.values().next().value;
        if (!tr) return;
        rowHeight = tr.offsetHeight || ROW_GUESS;
        for (const th of ths) th.style.minWidth = th.offsetWidth + 'px';
      }
      const top = Math.floor(wrap.scrollTop / rowHeight), seen = Math.ceil(wrap.clientHeight / rowHeight);
      if (top < first + MARGIN && first > 0 || top + seen > first + count - MARGIN && first + count < shown.length) {
        paintWindow(Math.max(0, top - Math.floor((WINDOW - seen) / 2)));
      }
    });
  }, {passive: true});

  function render() {
    ths.forEach((th, i) => markSorted(th, columns[i].key === key ? (desc ? 'desc' : 'asc') : null));
    shown = rows;
    if (key) {
      const c = columns.find((x) => x.key === key);
      const val = c.sortValue || ((r) => r[c.key]);
      shown = [...rows].sort((a, b) => {
        const va = val(a), vb = val(b);
        if (va === vb) return 0;
        if (va === null || va === undefined) return 1;
        if (vb === null || vb === undefined) return -1;
        const d = typeof va === 'number' && typeof vb === 'number' ? va - vb : String(va).localeCompare(String(vb));
        return desc ? -d : d;
      });
    }
    table.setAttribute('aria-rowcount', String(shown.length + 1));
    // Before the first scroll (the view at the top), the rows in view first.
    if (rowHeight) paintWindow(Math.floor(wrap.scrollTop / rowHeight) - MARGIN);
    else paintWindow(0, FIRST_ROWS);
    const nSig = rows.filter((r) => typeof r[pCol] === 'number' && r[pCol] < 0.05).length;
    note.textContent = rows.length ? `${rows.length} comparisons, ${nSig} with p < 0.05 (highlighted; no multiple-comparison correction).`
      : 'No comparisons yet.';
  }

  return {
    el: h('div', null, wrap, note),
    update(r) { rows = r || []; render(); },
    // The same rows with new values in the columns `keys`: the cells shown
    // are written again in place (the whole table when it is sorted by one).
    refresh(keys) {
      if (keys.includes(key)) { render(); return; }
      const at = keys.map((k) => columns.findIndex((c) => c.key === k)).filter((i) => i >= 0);
      for (const [r, tr] of trs) for (const i of at) tr.children[i].textContent = text(columns[i], r);
    },
  };
}

// The window: WINDOW rows in the DOM (the box shows about 14), moved when
// the view comes within MARGIN rows of its edge; ROW_GUESS px a row until
// one is measured.
const WINDOW = 32, MARGIN = 6, ROW_GUESS = 29;
// The rows of a first paint at the top, before the rest of the window.
const FIRST_ROWS = 16;

const fmtRaw = (v) => (typeof v === 'number' ? fmtNum(v, 5) : '—');
const pm = {key: 'pm', label: 'PM', fmt: (r) => String(r.pm)};
const algo = {key: 'algorithm', label: 'Algorithm', fmt: (r) => algorithmName(r.algorithm)};

export function mannWhitneyTable() {
  return sortableTable('mann-whitney-table', 'Mann-Whitney U tests', [
    pm, algo,
    {key: 'metric', label: 'Metric'},
    {key: 'group1', label: 'Group 1'},
    {key: 'group2', label: 'Group 2'},
    {key: 'n1', label: 'n₁', num: true},
    {key: 'n2', label: 'n₂', num: true},
    {key: 'median1', label: 'Median 1', num: true, fmt: (r) => fmtNorm(r.median1), title: 'normalised median of group 1'},
    {key: 'median2', label: 'Median 2', num: true, fmt: (r) => fmtNorm(r.median2), title: 'normalised median of group 2'},
    {key: 'raw1', label: 'Raw 1', num: true, fmt: (r) => fmtRaw(r.raw1), title: 'median of group 1\u2019s trials, raw (steps)'},
    {key: 'raw2', label: 'Raw 2', num: true, fmt: (r) => fmtRaw(r.raw2), title: 'median of group 2\u2019s trials, raw (steps)'},
    {key: 'u', label: 'U', num: true, fmt: (r) => fmtNum(r.u, 6)},
    {key: 'z', label: 'z', num: true, fmt: (r) => fmtNum(r.z, 3)},
    {key: 'p', label: 'p', num: true, fmt: (r) => fmtP(r.p)},
    {key: 'exact', label: 'Exact', fmt: (r) => (r.exact ? 'yes' : 'no'), title: 'exact p-value (else normal approximation)'},
    {key: 'rank_biserial', label: 'r', num: true, fmt: (r) => fmtNum(r.rank_biserial, 3), title: 'rank-biserial correlation (effect size)'},
  ]);
}

export function fisherTable() {
  return sortableTable('fisher-table', 'Fisher\u2019s exact tests', [
    pm, algo,
    {key: 'comm_range', label: 'Range', num: true, sortValue: (r) => (Number.isFinite(Number(r.comm_range)) ? Number(r.comm_range) : 1e9)},
    {key: 'group1', label: 'Group 1'},
    {key: 'group2', label: 'Group 2'},
    {key: 'found1', label: 'Found 1', num: true, fmt: (r) => `${fmtInt(r.found1)} / ${fmtInt(r.n1)}`, sortValue: (r) => (r.n1 ? r.found1 / r.n1 : null)},
    {key: 'found2', label: 'Found 2', num: true, fmt: (r) => `${fmtInt(r.found2)} / ${fmtInt(r.n2)}`, sortValue: (r) => (r.n2 ? r.found2 / r.n2 : null)},
    {key: 'odds_ratio', label: 'Odds ratio', num: true, fmt: (r) => fmtNum(r.odds_ratio, 3), title: 'odds ratio of finding the source, group 1 vs group 2 (— = undefined: a zero cell)'},
    {key: 'p', label: 'p', num: true, fmt: (r) => fmtP(r.p)},
  ]);
}
