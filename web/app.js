// The page's router and auth shell. Hash routes keep every view
// deep-linkable (#/sweeps/3/trials/42?step=600) without any server-side
// routing. Each page module exports mount(root, ctx) and returns
// {unmount(), update?(query)}: unmount aborts its fetches, streams and
// timers; update, when present, takes a new query on the same path (the
// viewer's ?step=) without a remount.

import {hasToken, setToken, clearToken, onUnauthenticated} from './api.js';
import {setRouter, focusOn} from './dom.js';
import * as sweepsPage from './pages/sweeps.js';
import * as newSweepPage from './pages/new_sweep.js';
import * as sweepPage from './pages/sweep.js';
import * as viewerPage from './pages/viewer.js';
import * as mapsPage from './pages/maps.js';
import * as comparePage from './pages/compare.js';

const ROUTES = [
  {re: /^\/sweeps$/, page: sweepsPage, nav: '#/sweeps'},
  {re: /^\/new$/, page: newSweepPage, nav: '#/new'},
  {re: /^\/sweeps\/(\d+)$/, page: sweepPage, nav: '#/sweeps', keys: ['id']},
  {re: /^\/sweeps\/(\d+)\/trials\/(\d+)$/, page: viewerPage, nav: '#/sweeps', keys: ['id', 'index']},
  {re: /^\/maps$/, page: mapsPage, nav: '#/maps'},
  {re: /^\/compare$/, page: comparePage, nav: '#/sweeps'},
];

const root = document.getElementById('app');
const dialog = document.getElementById('token-dialog');
const tokenInput = document.getElementById('token-input');
const authError = document.getElementById('auth-error');
let current = null;   // {path, view}
let renderedHash = null;   // the hash last rendered (navigate() renders before its hashchange)

function parseHash() {
  const raw = location.hash.replace(/^#/, '') || '/sweeps';
  const q = raw.indexOf('?');
  const path = q < 0 ? raw : raw.slice(0, q);
  const query = new URLSearchParams(q < 0 ? '' : raw.slice(q + 1));
  return {path, query};
}

function unmount() {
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
  const view = route.page.mount(root, {params, query, path});
  current = {path, view};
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
