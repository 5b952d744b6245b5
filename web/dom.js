// Small DOM helpers. Every server string reaches the page through
// textContent (h() children, setText) — never innerHTML — so a sweep named
// "<img onerror=…>" is shown as text, not run.

// h('td', {class: 'num', dataset: {col: 'ttf'}}, 'text', childNode, ...)
// Attributes: class, dataset, style (object), on* (listeners), a boolean
// false/null/undefined skips the attribute; everything else is setAttribute.
export function h(tag, attrs, ...children) {
  const el = document.createElement(tag);
  if (attrs) {
    for (const [k, v] of Object.entries(attrs)) {
      if (v === false || v === null || v === undefined) continue;
      if (k === 'class') el.className = v;
      else if (k === 'dataset') Object.assign(el.dataset, v);
      else if (k === 'style' && typeof v === 'object') Object.assign(el.style, v);
      else if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v);
      else if (k === 'value') el.value = v;
      else if (k === 'checked' || k === 'disabled' || k === 'selected' || k === 'hidden') el[k] = !!v;
      else el.setAttribute(k, v === true ? '' : String(v));
    }
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const c of children) {
    if (c === null || c === undefined || c === false) continue;
    if (Array.isArray(c)) append(el, c);
    else if (c instanceof Node) el.appendChild(c);
    else el.appendChild(document.createTextNode(String(c)));
  }
}

export function clear(el) {
  while (el.firstChild) el.removeChild(el.firstChild);
  return el;
}

// Replaces el's children.
export function fill(el, ...children) {
  clear(el);
  append(el, children);
  return el;
}

// Runs fn in a task after the next frame's rendering (its style, layout
// and paint): work that must not delay what that frame shows.
export function afterFrame(fn) {
  requestAnimationFrame(() => setTimeout(fn, 0));
}

export function setText(el, text) {
  if (el.textContent !== text) el.textContent = text;
}

// The red error box with the server's message (or nothing for err = null).
// A 401 is the token dialog's business: the box just says so.
export function showError(box, err, prefix) {
  if (!err) {
    box.hidden = true;
    clear(box);
    return;
  }
  box.hidden = false;
  const msg = err.status === 401 ? 'unauthenticated — sign in with the token'
                                 : (err.message || String(err));
  fill(box, prefix ? h('strong', null, prefix + ': ') : null, msg);
}

export function errorBox(id) {
  return h('div', {class: 'error-box', id, role: 'alert', hidden: true});
}

export function loading(text = 'Loading…') {
  return h('div', {class: 'loading'}, h('span', {class: 'spinner'}), text);
}

export function empty(text, ...rest) {
  return h('div', {class: 'empty'}, text, ...rest);
}

// A progress bar: returns {el, set(done, total, failed)}.
export function progressBar(label = 'trials done') {
  const bar = h('div', {class: 'bar-done'});
  const fail = h('div', {class: 'bar-failed'});
  const el = h('div', {class: 'progress-bar', role: 'progressbar', 'aria-label': label, 'aria-valuemin': 0}, bar, fail);
  return {
    el,
    set(done, total, failed = 0) {
      const t = total > 0 ? total : 1;
      bar.style.width = (100 * Math.min(done, t) / t) + '%';
      fail.style.width = (100 * Math.min(failed, t) / t) + '%';
      el.setAttribute('aria-valuemax', String(total));
      el.setAttribute('aria-valuenow', String(done));
    },
  };
}

// A state word as a coloured badge.
export function stateBadge(state) {
  return h('span', {class: 'badge state-' + String(state).replace(/[^a-z]/g, '')}, String(state));
}

// Moves the keyboard focus to el (made focusable by script when it is not)
// and scrolls it into view: where a skip link leads.
export function focusOn(el) {
  if (!el) return;
  if (!el.matches('a[href], button, input, select, textarea, [tabindex]')) el.setAttribute('tabindex', '-1');
  el.focus({preventScroll: true});
  el.scrollIntoView({block: 'start'});
}

// A skip link for #skip-links (the first Tabs of the page): Enter or a
// click focuses target() (an element, or null: nothing yet), leaving the
// hash, which is the router's, alone.
export function skipLink(id, text, target) {
  return h('a', {class: 'skip-link', id, href: '#', onclick: (e) => { e.preventDefault(); focusOn(target()); }}, text);
}

// A sortable column head's content: a button (reachable by Tab, Enter and
// Space press it) around the label; the th's click handler sorts, and
// markSorted sets aria-sort, which screen readers announce.
export function sortButton(label) {
  return h('button', {type: 'button', class: 'sort'}, label);
}

// th's sorted state: dir 'asc' | 'desc' | null (not the sorted column).
export function markSorted(th, dir) {
  if (dir) { th.dataset.sort = dir; th.setAttribute('aria-sort', dir === 'desc' ? 'descending' : 'ascending'); }
  else { delete th.dataset.sort; th.removeAttribute('aria-sort'); }
}

// Marks the state badges under el as stale (vigild cannot be reached, so
// they show the last state known) or, on = false, current again.
export function markStale(el, on) {
  for (const b of el.querySelectorAll('.badge')) {
    const word = b.dataset.state || b.textContent;
    b.dataset.state = word;
    b.classList.toggle('stale', on);
    setText(b, on ? `${word} (stale)` : word);
    if (on) b.title = 'vigild cannot be reached: the last state known'; else b.removeAttribute('title');
  }
}

// Goes to a hash route now, in this task, rather than at the hashchange
// event, which comes a task later (behind whatever the page is busy with:
// the row click that opens a replay has just started its stream).
let router = null;
export function setRouter(render) { router = render; }
export function navigate(hash) {
  if (location.hash === hash) return;
  location.hash = hash;
  if (router) router();
}
