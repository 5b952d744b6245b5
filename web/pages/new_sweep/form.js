// The new-sweep page's form: the preset picker, the JSON editor (Tab
// indents), the telemetry box, the Expand and Submit buttons, the error
// panel and the table of trials per (map, N) that Expand fills. A plain
// object of its elements (buildForm) and functions that paint it; what
// the buttons do is the page's (new_sweep.js).

import {h, fill, errorBox} from '../../dom.js';

const EXPAND_NOTE = 'Expand counts the trials per map and team size; nothing is stored.';

// Builds the page into root; returns its elements.
export function buildForm(root) {
  const f = {
    select: h('select', {id: 'preset-select', 'aria-label': 'Start from a preset'},
      h('option', {value: ''}, '— start from a preset —'),
      h('option', {value: 'demo'}, 'demo'),
      h('option', {value: 'paper'}, 'paper')),
    editor: h('textarea', {
      id: 'spec-editor', spellcheck: 'false', autocomplete: 'off', wrap: 'off',
      placeholder: 'Paste a sweep spec (JSON) here, or start from a preset above.\n\n' +
        '{\n  "name": "my sweep",\n  "base_seed": 1,\n  "repeats": 3,\n  "maps": [{"map": "cumberland", "n": [6]}],\n' +
        '  "grid": {"k": "all", "algorithm": ["pso"]}\n}',
      'aria-label': 'Sweep spec (JSON)',
    }),
    telemetry: h('input', {type: 'checkbox', id: 'record-telemetry'}),
    expandBtn: h('button', {id: 'expand-button', type: 'button'}, 'Expand'),
    submitBtn: h('button', {id: 'submit-button', type: 'button', class: 'primary'}, 'Submit sweep'),
    busy: h('span', {class: 'muted'}),
    presetErr: errorBox('preset-error'),
    submitErr: errorBox('submit-error'),
    expandBody: h('tbody'),
    expandTotal: h('td', {id: 'expand-total', class: 'num'}),
    expandNote: h('p', {class: 'muted', id: 'expand-note'}, EXPAND_NOTE),
    errorList: h('ul', {id: 'spec-errors'}),
    errorHead: h('h2', null, 'Problems in the spec'),
  };
  f.expandTable = h('table', {id: 'expand-result', class: 'data compact', hidden: true},
    h('thead', null, h('tr', null, h('th', null, 'Map'), h('th', {class: 'num'}, 'N'), h('th', {class: 'num'}, 'Trials'))),
    f.expandBody,
    h('tfoot', null, h('tr', null, h('td', {colspan: 2}, 'Total'), f.expandTotal)));
  f.errorPanel = h('section', {class: 'panel', hidden: true, id: 'spec-error-panel'}, f.errorHead, f.submitErr, f.errorList);
  root.append(
    h('div', {class: 'page-head'}, h('h1', null, 'New sweep')),
    f.presetErr,
    h('div', {class: 'editor-layout'},
      h('section', {class: 'panel'},
        h('div', {class: 'toolbar'}, f.select,
          h('label', {class: 'check', title: 'Workers stream every trial\u2019s telemetry (more traffic); without it only watched trials stream'},
            f.telemetry, 'record telemetry of every trial'),
          h('span', {class: 'spacer'}), f.busy, f.expandBtn, f.submitBtn),
        f.editor),
      h('aside', null,
        f.errorPanel,
        h('section', {class: 'panel'}, h('h2', null, 'Trials'), f.expandNote, f.expandTable,
          h('p', {class: 'muted', id: 'spec-help'}, 'The spec format is described in docs/SWEEPS.md: ',
            h('code', null, 'name, base_seed, repeats, maps[], grid{}, fixed{}'), '.')))));
  wireEditor(f);
  return f;
}

function wireEditor(f) {
  const {editor, expandTable, expandNote} = f;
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
}

// POST sweeps:expand's answer as the table of trials.
export function paintExpansion(f, res) {
  fill(f.expandBody, (res.groups || []).map((g) =>
    h('tr', {dataset: {map: g.map, n: g.n}},
      h('td', {class: 'map'}, g.map), h('td', {class: 'n num'}, String(g.n)),
      h('td', {class: 'trials num'}, String(g.trials)))));
  f.expandTotal.textContent = String(res.total);
  f.expandTable.hidden = false;
  f.expandTable.classList.remove('stale');
  f.expandNote.textContent = `${res.total} trials in ${(res.groups || []).length} (map, N) groups.` +
    (res.variants ? ' Variants: ' + res.variants.map((v, i) => `${i}: ${v.label} (${v.trials})`).join('; ') + '.' : '');
}

// No table of trials (the spec did not expand).
export function hideExpansion(f) {
  f.expandTable.hidden = true;
  f.expandNote.textContent = EXPAND_NOTE;
}

// Both buttons off and a busy label while fn runs.
export async function whileBusy(f, label, fn) {
  f.expandBtn.disabled = f.submitBtn.disabled = true;
  f.busy.textContent = label;
  try { await fn(); } finally {
    f.expandBtn.disabled = f.submitBtn.disabled = false;
    f.busy.textContent = '';
  }
}
