// A new-sweep panel that makes one registry an axis of the grid: one
// checkbox per registered name (from GET `endpoint`), several allowed.
// Ticking them writes the spec's grid[key] in the editor (toValue of the
// ticked names; nothing, the default, when none is); opening a spec ticks
// what fromSpec reads of it (after a preset or a paste). The editor stays
// the spec's one source: a spec that is not JSON is left alone, with a
// note. patrol_choice.js and role_choice.js are its two uses.

import {api} from '../../api.js';
import {h, fill} from '../../dom.js';
import {specOrder, prettyJson} from './spec_json.js';

// o: {key, id, listClass, title, loading, hint, none, unavailable,
//     endpoint, itemsOf(answer), nameOf(item), dataKey (the checkbox's
//     data-* name), option(item, box) -> the item's element around box,
//     toValue(picked, names), fromSpec(spec, names) -> names to tick}
export function buildAxisChoice(editor, signal, o) {
  const list = h('div', {id: o.id, class: o.listClass}, h('span', {class: 'muted'}, o.loading));
  const note = h('p', {class: 'muted', id: `${o.id}-note`}, o.hint);
  const panel = h('section', {class: 'panel'}, h('h2', null, o.title), list, note);
  let names = [];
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
    if (!picked.length) delete spec.grid[o.key];
    else spec.grid[o.key] = o.toValue(picked, names);
    editor.value = prettyJson(specOrder(spec)) + '\n';
    editor.dispatchEvent(new Event('input'));
    note.textContent = picked.length ? `grid.${o.key}: ${JSON.stringify(spec.grid[o.key])}` : o.none;
  }

  function read() {
    let spec;
    try { spec = JSON.parse(editor.value); } catch (_) { return; }
    const set = new Set(o.fromSpec(spec || {}, names));
    for (const b of boxes()) b.checked = set.has(b.value);
  }

  (async () => {
    try {
      const items = o.itemsOf(await api(o.endpoint, {signal}));
      names = items.map(o.nameOf);
      fill(list, items.map((item) => {
        const name = o.nameOf(item);
        return o.option(item, h('input', {type: 'checkbox', value: name, dataset: {[o.dataKey]: name}, onchange: write}));
      }));
      read();
    } catch (e) {
      if (e.name !== 'AbortError') fill(list, h('span', {class: 'muted'}, o.unavailable + e.message));
    }
  })();
  editor.addEventListener('change', read);
  return {panel, read};
}
