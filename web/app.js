// The page's router and auth shell. Hash routes keep every view
// deep-linkable (#/sweeps/3/trials/42?step=600) without any server-side
// routing. Each page module exports mount(root, ctx) and returns
// {unmount(), update?(query), drawn?}: unmount aborts its fetches, streams
// and timers; update, when present, takes a new query on the same path
// (the viewer's ?step=) without a remount; drawn, a promise that settles
// once the page is drawn (see the warm-up below).

import {hasToken, setToken, clearToken, onUnauthenticated} from './api.js';
import {setRouter, focusOn, errorBox, showError} from './dom.js';

// Each page's modules load when its route is first shown (import()), so a
// deep link waits only for its own page's: index.html preloads the shell's
// and the sweep page's. Once a page is mounted, the modules of the page it
// most likely leads to (`next`: the sweeps list to a sweep, a sweep to a
// trial) load while it waits for its answers; WARM_AFTER_MS after the first
// page is drawn (its view.drawn settles, or DRAWN_MS after its mount),
// every other page's load at an idle moment. Opening a trial from its row
// right after the page appears, say, then does not wait for the viewer's
// modules, and a click right after a page appears finds the connections
// free for its own API answers.
const ROUTES = [
  {name: 'sweeps', re: /^\/sweeps$/, load: () => import('./pages/sweeps.js'), nav: '#/sweeps', next: 'sweep'},
  {name: 'new', re: /^\/new$/, load: () => import('./pages/new_sweep.js'), nav: '#/new'},
  {name: 'sweep', re: /^\/sweeps\/(\d+)$/, load: () => import('./pages/sweep.js'), nav: '#/sweeps', keys: ['id'], next: 'viewer'},
  {name: 'viewer', re: /^\/sweeps\/(\d+)\/trials\/(\d+)$/, load: () => import('./pages/viewer.js'), nav: '#/sweeps', keys: ['id', 'index']},
  {name: 'maps', re: /^\/maps$/, load: () => import('./pages/maps.js'), nav: '#/maps'},
  {name: 'compare', re: /^\/compare$/, load: () => import('./pages/compare.js'), nav: '#/sweeps'},
];
const DRAWN_MS = 3000;
const WARM_AFTER_MS = 600;

const routeNamed = (name) => ROUTES.find((r) => r.name === name);

// The route's page module, loaded once (a failed load is tried again on
// the next visit).
function pageOf(route) {
  if (!route.pending) {
    route.pending = route.load().then((page) => { route.page = page; return page; },
      (e) => { route.pending = null; throw e; });
  }
  return route.pending;
}

const whenIdle = (fn) => (window.requestIdleCallback ? requestIdleCallback(fn, {timeout: 1000}) : setTimeout(fn, 0));

let warmedAll = false;
function warmPages(route, view) {
  if (route.next) pageOf(routeNamed(route.next)).catch(() => {});
  const drawn = view && view.drawn ? view.drawn.catch(() => {}) : Promise.resolve();
  Promise.race([drawn, new Promise((r) => setTimeout(r, DRAWN_MS))]).then(() => {
    if (warmedAll) return;
    warmedAll = true;
    setTimeout(() => whenIdle(() => { for (const r of ROUTES) pageOf(r).catch(() => {}); }), WARM_AFTER_MS);
  });
}

const root = document.getElementById('app');
const dialog = document.getElementById('token-dialog');
const tokenInput = document.getElementById('token-input');
const authError = document.getElementById('auth-error');
let current = null;   // {path, view}
let mounts = 0;   // counts unmounts: a page whose module arrives after one is not mounted
let renderedHash = null;   // the hash last rendered (navigate() renders before its hashchange)

function parseHash() {
  const raw = location.hash.replace(/^#/, '') || '/sweeps';
  const q = raw.indexOf('?');
  const path = q < 0 ? raw : raw.slice(0, q);
  const query = new URLSearchParams(q < 0 ? '' : raw.slice(q + 1));
  return {path, query};
}

function unmount() {
  ++mounts;
  root.removeAttribute('aria-busy');
  if (current && current.view && current.view.unmount) {
    try { current.view.unmount(); } catch (e) { console.warn(e); }
  }
  current = null;
}

function render(force = false) {
  if (!force && location.hash === renderedHash) return;
  renderedHash = location.hash;
  const {path, query} = parseHash();
  let match = null, route = null;
  for (const r of ROUTES) {
    match = r.re.exec(path);
    if (match) { route = r; break; }
  }
  if (!route) {
    history.replaceState(null, '', '#/sweeps');
    render(true);
    return;
  }
  for (const a of document.querySelectorAll('nav a')) {
    if (a.getAttribute('href') === route.nav) a.setAttribute('aria-current', 'page');
    else a.removeAttribute('aria-current');
  }
  if (!force && current && current.path === path && current.view && current.view.update) {
    current.view.update(query);
    return;
  }
  unmount();
  if (!hasToken()) {
    root.replaceChildren();
    openTokenDialog('');
    return;
  }
  const params = {};
  (route.keys || []).forEach((k, i) => { params[k] = match[i + 1]; });
  root.replaceChildren();
  window.scrollTo(0, 0);
  if (route.page) {
    mountPage(route, path, {params, query, path});
    return;
  }
  const my = mounts;
  root.setAttribute('aria-busy', 'true');
  pageOf(route).then(() => {
    if (my !== mounts) return;   // unmount() cleared aria-busy
    root.removeAttribute('aria-busy');
    mountPage(route, path, {params, query, path});
  }, (e) => {
    if (my !== mounts) return;
    root.removeAttribute('aria-busy');
    const box = errorBox('page-error');
    root.replaceChildren(box);
    showError(box, new Error(`${e.message} (reload to try again)`), 'Loading this page');
  });
}

function mountPage(route, path, ctx) {
  const view = route.page.mount(root, ctx);
  current = {path, view};
  warmPages(route, view);
}

function openTokenDialog(message) {
  authError.textContent = message || '';
  authError.hidden = !message;
  if (!dialog.open) {
    tokenInput.value = '';
    dialog.showModal();
  }
  tokenInput.focus();
}

// The dialog stays until a token (possibly empty) is given.
dialog.addEventListener('cancel', (e) => {
  if (!hasToken()) e.preventDefault();
});

document.getElementById('token-form').addEventListener('submit', (e) => {
  e.preventDefault();
  setToken(tokenInput.value.trim());
  authError.textContent = '';
  authError.hidden = true;
  dialog.close();
  render(true);
});

document.getElementById('logout').addEventListener('click', () => {
  clearToken();
  unmount();
  root.replaceChildren();
  openTokenDialog('');
});

onUnauthenticated((message) => openTokenDialog(message || 'unauthenticated'));

document.getElementById('skip-main').addEventListener('click', (e) => { e.preventDefault(); focusOn(root); });

window.addEventListener('hashchange', () => render(false));
setRouter(() => render(false));
render(true);
