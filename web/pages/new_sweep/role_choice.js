// The new-sweep page's role policy choice: one checkbox per registered
// policy (GET /api/v1/role-policies), several allowed. Ticking them writes
// the spec's grid.roles in the editor: the ticked names as a list, nothing
// (static, the default) when none is. A policy's own parameters show
// beside it with their defaults; they are axes like any other parameter
// (grid.give_up_after, ...). Opening a spec ticks what its grid.roles
// says. The editor stays the spec's one source: a spec that is not JSON is
// left alone, with a note.

import {api} from '../../api.js';
import {h, fill} from '../../dom.js';
import {specOrder, prettyJson} from './spec_json.js';

export function buildRoleChoice(editor, signal) {
  const list = h('div', {id: 'role-choice', class: 'toolbar'}, h('span', {class: 'muted'}, 'Loading role policies…'));
  const note = h('p', {class: 'muted', id: 'role-choice-note'},
    'Tick policies to make the role policy an axis of the grid (none: static roles; k is the initial split).');
  const panel = h('section', {class: 'panel'}, h('h2', null, 'Role policies'), list, note);
  const boxes = () => [...list.querySelectorAll('input[type=checkbox]')];

  function write() {
    let spec;
    try { spec = JSON.parse(editor.value); } catch (_) {
      note.textContent = 'The spec is not valid JSON yet: fix it, then tick again.';
      return;
    }
    if (!spec || typeof spec !== 'object') return;
    const picked = boxes().filter((b) => b.checked).map((b) => b.value);
    spec.grid = spec.grid && typeof spec.grid === 'object' ? spec.grid : {};
    if (!picked.length) delete spec.grid.roles;
    else spec.grid.roles = picked;
    editor.value = prettyJson(specOrder(spec)) + '\n';
    editor.dispatchEvent(new Event('input'));
    note.textContent = picked.length ? `grid.roles: ${JSON.stringify(picked)}` : 'No roles axis: static roles.';
  }

  // Ticks what the editor's spec says (after a preset or a paste).
  function read() {
    let roles;
    try {
      const spec = JSON.parse(editor.value);
      roles = (spec.grid || {}).roles ?? (spec.fixed || {}).roles;
    } catch (_) { return; }
    const set = new Set(Array.isArray(roles) ? roles : roles ? [roles] : []);
    for (const b of boxes()) b.checked = set.has(b.value);
  }

  (async () => {
    try {
      const policies = (await api('/api/v1/role-policies', {signal})).policies || [];
      fill(list, policies.map((p) => h('label', {class: 'check',
        title: p.params.map((q) => `${q.name} (default ${q.default}): ${q.help}`).join('\n') || 'no parameters'},
      h('input', {type: 'checkbox', value: p.name, dataset: {policy: p.name}, onchange: write}), p.name,
      p.params.length ? h('span', {class: 'muted'}, ' ' + p.params.map((q) => `${q.name}=${q.default}`).join(' ')) : null)));
      read();
    } catch (e) {
      if (e.name !== 'AbortError') fill(list, h('span', {class: 'muted'}, 'Role policies unavailable: ' + e.message));
    }
  })();
  editor.addEventListener('change', read);
  return {panel, read};
}
