// The new-sweep page's patrol strategy choice (axis_choice.js): one
// checkbox per registered strategy (GET /api/v1/patrol-strategies), several
// allowed, written as the spec's grid.patrol: the ticked names as a list,
// "all" when every one is ticked, nothing (SEBS, the default) when none is.

import {h} from '../../dom.js';
import {buildAxisChoice} from './axis_choice.js';

export function buildPatrolChoice(editor, signal) {
  return buildAxisChoice(editor, signal, {
    key: 'patrol', id: 'patrol-choice', listClass: 'toolbar', title: 'Patrol strategies',
    loading: 'Loading strategies…',
    hint: 'Tick strategies to make the patrol strategy an axis of the grid (none: SEBS alone).',
    none: 'No patrol axis: SEBS alone.',
    unavailable: 'Strategies unavailable: ',
    endpoint: '/api/v1/patrol-strategies',
    itemsOf: (answer) => answer.strategies || [],
    nameOf: (name) => name,
    dataKey: 'strategy',
    option: (name, box) => h('label', {class: 'check'}, box, name),
    toValue: (picked, names) => (picked.length === names.length && names.length > 1 ? 'all' : picked),
    fromSpec: (spec, names) => {
      const patrol = (spec.grid || {}).patrol;
      return patrol === 'all' ? names : Array.isArray(patrol) ? patrol : [];
    },
  });
}
