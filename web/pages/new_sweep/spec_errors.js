// The new-sweep page's error panel. vigild's validator is the only judge of
// a spec: its 400 message has one "path: message" per line, listed here,
// each located in the editor's text (spec_json.js) so a click selects the
// offending value, and the first one is selected at once. Any other error
// goes in the panel's red box.

import {h, fill, showError} from '../../dom.js';
import {splitPath, locate, lineOf} from './spec_json.js';

export function clearErrors(f) {
  fill(f.errorList);
  f.errorPanel.hidden = true;
  showError(f.submitErr, null);
}

// Shows a 400's lines; anything else goes in the red box (what: the action).
export function showSpecError(f, e, what) {
  clearErrors(f);
  f.errorPanel.hidden = false;
  f.errorHead.hidden = e.status !== 400;
  if (e.status !== 400) { showError(f.submitErr, e, what); return; }
  const text = f.editor.value;
  let firstSpan = null;
  for (const line of String(e.message).split('\n')) {
    if (!line.trim()) continue;
    const {path, rest} = splitPath(line);
    const span = locate(text, path, line);
    if (span && !firstSpan) firstSpan = span;
    const where = span ? h('span', {class: 'where'}, 'line ' + lineOf(text, span[0])) : null;
    f.errorList.append(h('li', {
      dataset: {path},
      title: span ? 'Click to select it in the editor' : '',
      onclick: () => { if (span) selectSpan(f, span); },
    }, path ? [h('code', null, path), ': ' + rest] : line, where));
  }
  if (firstSpan) selectSpan(f, firstSpan);
}

function selectSpan(f, [a, b]) {
  const {editor} = f;
  editor.focus();
  editor.setSelectionRange(a, b);
  const lh = parseFloat(getComputedStyle(editor).lineHeight) || 18;
  const line = lineOf(editor.value, a) - 1;
  editor.scrollTop = Math.max(0, line * lh - editor.clientHeight / 3);
}
