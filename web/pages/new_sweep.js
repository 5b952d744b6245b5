// New sweep page (#/new): a JSON editor for a sweep spec (docs/SWEEPS.md),
// filled from a preset or pasted. "Expand" asks vigild for the trial count
// per (map, N) without storing anything; "Submit" creates the sweep and
// opens it. vigild's validator is the only judge of a spec: its 400 message
// has one "path: message" per line, shown beside the editor; a small JSON
// scanner maps each JSON pointer back to text offsets so the offending value
// can be selected in the textarea (best effort: a plain textarea can only
// show a selection, not colours).

import {api, apiPost} from '../api.js';
import {h, fill, showError, errorBox, loading, navigate} from '../dom.js';

export function mount(root) {
  const ctl = new AbortController();
  let presets = new Map();
  let pending = null;   // a preset picked before /presets answered

  const select = h('select', {id: 'preset-select', 'aria-label': 'Start from a preset'},
    h('option', {value: ''}, '— start from a preset —'),
    h('option', {value: 'demo'}, 'demo'),
    h('option', {value: 'paper'}, 'paper'));
  const editor = h('textarea', {
    id: 'spec-editor', spellcheck: 'false', autocomplete: 'off', wrap: 'off',
    placeholder: 'Paste a sweep spec (JSON) here, or start from a preset above.\n\n' +
      '{\n  "name": "my sweep",\n  "base_seed": 1,\n  "repeats": 3,\n  "maps": [{"map": "cumberland", "n": [6]}],\n' +
      '  "grid": {"k": "all", "algorithm": ["pso"]}\n}',
    'aria-label': 'Sweep spec (JSON)',
  });
  const telemetry = h('input', {type: 'checkbox', id: 'record-telemetry'});
  const expandBtn = h('button', {id: 'expand-button', type: 'button'}, 'Expand');
  const submitBtn = h('button', {id: 'submit-button', type: 'button', class: 'primary'}, 'Submit sweep');
  const busy = h('span', {class: 'muted'});
  const presetErr = errorBox('preset-error');
  const submitErr = errorBox('submit-error');

  const expandBody = h('tbody');
  const expandTotal = h('td', {id: 'expand-total', class: 'num'});
  const expandTable = h('table', {id: 'expand-result', class: 'data compact', hidden: true},
    h('thead', null, h('tr', null, h('th', null, 'Map'), h('th', {class: 'num'}, 'N'), h('th', {class: 'num'}, 'Trials'))),
    expandBody,
    h('tfoot', null, h('tr', null, h('td', {colspan: 2}, 'Total'), expandTotal)));
  const expandNote = h('p', {class: 'muted', id: 'expand-note'},
    'Expand counts the trials per map and team size; nothing is stored.');

  const errorList = h('ul', {id: 'spec-errors'});
  const errorHead = h('h2', null, 'Problems in the spec');
  const errorPanel = h('section', {class: 'panel', hidden: true, id: 'spec-error-panel'}, errorHead, submitErr, errorList);

  root.append(
    h('div', {class: 'page-head'}, h('h1', null, 'New sweep')),
    presetErr,
    h('div', {class: 'editor-layout'},
      h('section', {class: 'panel'},
        h('div', {class: 'toolbar'}, select,
          h('label', {class: 'check', title: 'Workers stream every trial\u2019s telemetry (more traffic); without it only watched trials stream'},
            telemetry, 'record telemetry of every trial'),
          h('span', {class: 'spacer'}), busy, expandBtn, submitBtn),
        editor),
      h('aside', null,
        errorPanel,
        h('section', {class: 'panel'}, h('h2', null, 'Trials'), expandNote, expandTable,
          h('p', {class: 'muted', id: 'spec-help'}, 'The spec format is described in docs/SWEEPS.md: ',
            h('code', null, 'name, base_seed, repeats, maps[], grid{}, fixed{}'), '.')))));

  function fillPreset(name) {
    const p = presets.get(name);
    if (!p) { pending = name; return; }
    editor.value = prettyJson(specOrder(p.spec)) + '\n';
    editor.scrollTop = 0;
    clearErrors();
    expandTable.hidden = true;
  }

  select.addEventListener('change', () => { if (select.value) fillPreset(select.value); });

  (async () => {
    try {
      const res = await api('/api/v1/presets', {signal: ctl.signal});
      presets = new Map((res.presets || []).map((p) => [p.name, p]));
      const keep = select.value;
      fill(select, h('option', {value: ''}, '— start from a preset —'),
        [...presets.values()].map((p) => h('option', {value: p.name}, `${p.name} (${p.trials} trials)`)));
      select.value = keep;
      if (pending) { const n = pending; pending = null; fillPreset(n); }
    } catch (e) {
      if (e.name !== 'AbortError') showError(presetErr, e, 'Presets');
    }
  })();

  editor.addEventListener('input', () => {
    if (!expandTable.hidden) expandTable.classList.add('stale');
    expandNote.textContent = expandTable.hidden ? expandNote.textContent
      : 'The spec changed since this count: expand again.';
  });
  // Tab inserts two spaces instead of leaving the editor.
  editor.addEventListener('keydown', (e) => {
    if (e.key === 'Tab' && !e.shiftKey && !e.ctrlKey && !e.metaKey) {
      e.preventDefault();
      editor.setRangeText('  ', editor.selectionStart, editor.selectionEnd, 'end');
    }
  });

  function clearErrors() {
    fill(errorList);
    errorPanel.hidden = true;
    showError(submitErr, null);
  }

  // Shows a 400's lines; anything else goes in the red box.
  function showSpecError(e, what) {
    clearErrors();
    errorPanel.hidden = false;
    errorHead.hidden = e.status !== 400;
    if (e.status !== 400) { showError(submitErr, e, what); return; }
    const text = editor.value;
    let firstSpan = null;
    for (const line of String(e.message).split('\n')) {
      if (!line.trim()) continue;
      const {path, rest} = splitPath(line);
      const span = locate(text, path, line);
      if (span && !firstSpan) firstSpan = span;
      const where = span ? h('span', {class: 'where'}, 'line ' + lineOf(text, span[0])) : null;
      errorList.append(h('li', {
        dataset: {path},
        title: span ? 'Click to select it in the editor' : '',
        onclick: () => { if (span) selectSpan(span); },
      }, path ? [h('code', null, path), ': ' + rest] : line, where));
    }
    if (firstSpan) selectSpan(firstSpan);
  }

  function selectSpan([a, b]) {
    editor.focus();
    editor.setSelectionRange(a, b);
    const lh = parseFloat(getComputedStyle(editor).lineHeight) || 18;
    const line = lineOf(editor.value, a) - 1;
    editor.scrollTop = Math.max(0, line * lh - editor.clientHeight / 3);
  }

  async function run(btn, label, fn) {
    expandBtn.disabled = submitBtn.disabled = true;
    busy.textContent = label;
    try { await fn(); } finally {
      expandBtn.disabled = submitBtn.disabled = false;
      busy.textContent = '';
    }
  }

  expandBtn.addEventListener('click', () => run(expandBtn, 'Expanding…', async () => {
    try {
      const res = await apiPost('/api/v1/sweeps:expand', editor.value, {signal: ctl.signal});
      clearErrors();
      fill(expandBody, (res.groups || []).map((g) =>
        h('tr', {dataset: {map: g.map, n: g.n}},
          h('td', {class: 'map'}, g.map), h('td', {class: 'n num'}, String(g.n)),
          h('td', {class: 'trials num'}, String(g.trials)))));
      expandTotal.textContent = String(res.total);
      expandTable.hidden = false;
      expandTable.classList.remove('stale');
      expandNote.textContent = `${res.total} trials in ${(res.groups || []).length} (map, N) groups.`;
    } catch (e) {
      if (e.name === 'AbortError') return;
      expandTable.hidden = true;
      expandNote.textContent = 'Expand counts the trials per map and team size; nothing is stored.';
      showSpecError(e, 'Expand');
    }
  }));

  submitBtn.addEventListener('click', () => run(submitBtn, 'Submitting…', async () => {
    try {
      const q = telemetry.checked ? '?record_telemetry=true' : '';
      const res = await apiPost('/api/v1/sweeps' + q, editor.value, {signal: ctl.signal});
      navigate('#/sweeps/' + res.sweep.id);
    } catch (e) {
      if (e.name !== 'AbortError') showSpecError(e, 'Submit');
    }
  }));

  return {unmount() { ctl.abort(); }};
}

// The spec with its keys in docs/SWEEPS.md's order (vigild sends them
// sorted): name, description, base_seed, repeats, maps, grid, fixed.
function specOrder(spec) {
  const order = (o, keys) => {
    if (!o || typeof o !== 'object' || Array.isArray(o)) return o;
    const out = {};
    for (const k of keys) if (k in o) out[k] = o[k];
    for (const k of Object.keys(o)) if (!(k in out)) out[k] = o[k];
    return out;
  };
  const s = order(spec, ['name', 'description', 'base_seed', 'repeats', 'maps', 'grid', 'fixed']);
  if (s && Array.isArray(s.maps)) s.maps = s.maps.map((m) => order(m, ['map', 'n', 'sources']));
  if (s && s.grid) s.grid = order(s.grid, ['k']);
  return s;
}

// JSON.stringify(v, null, 2), but a short array of plain values stays on
// one line ("n": [6, 12]) so a spec reads like docs/SWEEPS.md.
export function prettyJson(v, indent = '') {
  if (Array.isArray(v)) {
    if (!v.length) return '[]';
    if (v.every((x) => x === null || typeof x !== 'object')) {
      const one = '[' + v.map((x) => JSON.stringify(x)).join(', ') + ']';
      if (one.length + indent.length <= 90) return one;
    }
    const inner = indent + '  ';
    return '[\n' + v.map((x) => inner + prettyJson(x, inner)).join(',\n') + '\n' + indent + ']';
  }
  if (v && typeof v === 'object') {
    const keys = Object.keys(v);
    if (!keys.length) return '{}';
    const inner = indent + '  ';
    return '{\n' + keys.map((k) => inner + JSON.stringify(k) + ': ' + prettyJson(v[k], inner)).join(',\n') + '\n' + indent + '}';
  }
  return JSON.stringify(v);
}

// "/maps/0/map: unknown map 'x'" -> {path: "/maps/0/map", rest: "unknown map 'x'"}.
function splitPath(line) {
  const m = /^(\/[^:\s]*|)\s*:\s(.*)$/s.exec(line);
  if (m && m[1]) return {path: m[1], rest: m[2]};
  return {path: '', rest: line};
}

function lineOf(text, offset) {
  let n = 1;
  for (let i = 0; i < offset && i < text.length; i++) if (text.charCodeAt(i) === 10) n++;
  return n;
}

// Text offsets [start, end) of what an error line names: the value at its
// JSON pointer (or the nearest enclosing one that exists), or the line of a
// "line L, column C" parse error. null when nothing can be located.
function locate(text, pointer, line) {
  const lc = /line (\d+), column (\d+)/.exec(line);
  if (lc) {
    const want = Number(lc[1]);
    let start = 0;
    for (let n = 1; n < want; n++) {
      const nl = text.indexOf('\n', start);
      if (nl < 0) return null;
      start = nl + 1;
    }
    let end = text.indexOf('\n', start);
    if (end < 0) end = text.length;
    return [start, end];
  }
  if (!pointer) return null;
  let spans;
  try { spans = jsonSpans(text); } catch (_) { return null; }
  let p = pointer;
  while (p) {
    if (spans.has(p)) return spans.get(p);
    p = p.slice(0, p.lastIndexOf('/'));
  }
  return null;
}

// Map from JSON pointer to [start, end) for every value of a JSON text
// (object members span from their key). Throws on malformed JSON.
function jsonSpans(text) {
  const spans = new Map();
  let i = 0;
  const ws = () => { while (i < text.length && /\s/.test(text[i])) i++; };
  const fail = () => { throw new Error('bad json at ' + i); };
  const esc = (k) => k.replace(/~/g, '~0').replace(/\//g, '~1');
  function str() {
    const s = i;
    if (text[i] !== '"') fail();
    i++;
    while (i < text.length && text[i] !== '"') i += text[i] === '\\' ? 2 : 1;
    if (i >= text.length) fail();
    i++;
    return JSON.parse(text.slice(s, i));
  }
  function value(path, from) {
    ws();
    const s = i;
    const c = text[i];
    if (c === '{') {
      i++; ws();
      if (text[i] === '}') i++;
      else for (;;) {
        ws();
        const ks = i;
        const key = str();
        ws();
        if (text[i] !== ':') fail();
        i++;
        value(path + '/' + esc(key), ks);
        ws();
        if (text[i] === ',') { i++; continue; }
        if (text[i] === '}') { i++; break; }
        fail();
      }
    } else if (c === '[') {
      i++; ws();
      if (text[i] === ']') i++;
      else for (let n = 0; ; n++) {
        value(path + '/' + n);
        ws();
        if (text[i] === ',') { i++; continue; }
        if (text[i] === ']') { i++; break; }
        fail();
      }
    } else if (c === '"') {
      str();
    } else {
      const m = /^(-?\d+(\.\d+)?([eE][+-]?\d+)?|true|false|null)/.exec(text.slice(i, i + 64));
      if (!m) fail();
      i += m[0].length;
    }
    if (!spans.has(path)) spans.set(path, [from === undefined ? s : from, i]);
  }
  value('');
  return spans;
}
