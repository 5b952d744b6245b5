// New sweep page (#/new): a JSON editor for a sweep spec (docs/SWEEPS.md),
// filled from a preset or pasted. "Expand" asks vigild for the trial count
// per (map, N) without storing anything; "Submit" creates the sweep and
// opens it. vigild's validator is the only judge of a spec; its errors are
// shown beside the editor, each selectable in it.
// mount wires the page's parts, one concept per module under new_sweep/:
// the form (form.js), the error panel (spec_errors.js), the patrol strategy
// choice (patrol_choice.js), the role policy choice (role_choice.js) and
// the spec text helpers (spec_json.js); the
// presets, Expand and Submit are here.

import {api, apiPost} from '../api.js';
import {h, fill, showError, navigate} from '../dom.js';
import {buildForm, paintExpansion, hideExpansion, whileBusy} from './new_sweep/form.js';
import {clearErrors, showSpecError} from './new_sweep/spec_errors.js';
import {specOrder, prettyJson} from './new_sweep/spec_json.js';
import {buildPatrolChoice} from './new_sweep/patrol_choice.js';
import {buildRoleChoice} from './new_sweep/role_choice.js';

export {prettyJson};

export function mount(root) {
  const ctl = new AbortController();
  const f = buildForm(root);
  const patrol = buildPatrolChoice(f.editor, ctl.signal);
  const roles = buildRoleChoice(f.editor, ctl.signal);
  root.querySelector('aside').append(patrol.panel, roles.panel);
  f.onSpecFilled = () => { patrol.read(); roles.read(); };
  const presets = {byName: new Map(), pending: null};   // pending: picked before /presets answered
  f.select.addEventListener('change', () => { if (f.select.value) fillPreset(f, presets, f.select.value); });
  loadPresets(f, presets, ctl.signal);

  f.expandBtn.addEventListener('click', () => whileBusy(f, 'Expanding…', async () => {
    try {
      const res = await apiPost('/api/v1/sweeps:expand', f.editor.value, {signal: ctl.signal});
      clearErrors(f);
      paintExpansion(f, res);
    } catch (e) {
      if (e.name === 'AbortError') return;
      hideExpansion(f);
      showSpecError(f, e, 'Expand');
    }
  }));

  f.submitBtn.addEventListener('click', () => whileBusy(f, 'Submitting…', async () => {
    try {
      const q = f.telemetry.checked ? '?record_telemetry=true' : '';
      const res = await apiPost('/api/v1/sweeps' + q, f.editor.value, {signal: ctl.signal});
      navigate('#/sweeps/' + res.sweep.id);
    } catch (e) {
      if (e.name !== 'AbortError') showSpecError(f, e, 'Submit');
    }
  }));

  return {unmount() { ctl.abort(); }};
}

// GET /presets into the picker (keeping what is picked).
async function loadPresets(f, presets, signal) {
  try {
    const res = await api('/api/v1/presets', {signal});
    presets.byName = new Map((res.presets || []).map((p) => [p.name, p]));
    const keep = f.select.value;
    fill(f.select, h('option', {value: ''}, '— start from a preset —'),
      [...presets.byName.values()].map((p) => h('option', {value: p.name}, `${p.name} (${p.trials} trials)`)));
    f.select.value = keep;
    if (presets.pending) { const n = presets.pending; presets.pending = null; fillPreset(f, presets, n); }
  } catch (e) {
    if (e.name !== 'AbortError') showError(f.presetErr, e, 'Presets');
  }
}

function fillPreset(f, presets, name) {
  const p = presets.byName.get(name);
  if (!p) { presets.pending = name; return; }
  f.editor.value = prettyJson(specOrder(p.spec)) + '\n';
  f.editor.scrollTop = 0;
  if (f.onSpecFilled) f.onSpecFilled();
  clearErrors(f);
  f.expandTable.hidden = true;
}
