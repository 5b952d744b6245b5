// The new-sweep page's role policy choice (axis_choice.js): one checkbox
// per registered policy (GET /api/v1/role-policies), several allowed,
// written as the spec's grid.roles: the ticked names as a list, nothing
// (static, the default) when none is. A policy's own parameters show
// beside it with their defaults; they are axes like any other parameter
// (grid.give_up_after, ...). Opening a spec ticks what its grid.roles (or
// fixed.roles) says.

import {h} from '../../dom.js';
import {buildAxisChoice} from './axis_choice.js';

export function buildRoleChoice(editor, signal) {
  return buildAxisChoice(editor, signal, {
    key: 'roles', id: 'role-choice', listClass: 'role-choice', title: 'Role policies',
    loading: 'Loading role policies…',
    hint: 'Tick policies to make the role policy an axis of the grid (none: static roles; k is the initial split).',
    none: 'No roles axis: static roles.',
    unavailable: 'Role policies unavailable: ',
    endpoint: '/api/v1/role-policies',
    itemsOf: (answer) => answer.policies || [],
    nameOf: (p) => p.name,
    dataKey: 'policy',
    option: (p, box) => h('div', {class: 'role-option'},
      h('label', {class: 'check', title: p.params.map((q) => `${q.name} (default ${q.default}): ${q.help}`).join('\n') || 'roles fixed for the trial'},
        box, p.name),
      h('span', {class: 'muted params'}, p.params.length ? p.params.map((q) => `${q.name} ${q.default}`).join(' · ') : 'roles fixed for the trial')),
    toValue: (picked) => picked,
    fromSpec: (spec) => {
      const roles = (spec.grid || {}).roles ?? (spec.fixed || {}).roles;
      return Array.isArray(roles) ? roles : roles ? [roles] : [];
    },
  });
}
