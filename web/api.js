// The page's only door to vigild: JSON calls, binary downloads and
// Server-Sent Events, each with the token from sessionStorage as an
// `Authorization: Bearer` header. SSE is read with fetch() and a stream
// reader (not EventSource) because EventSource cannot send headers and the
// token must never go into a URL. A 401 anywhere calls the handler app.js
// installs (it re-opens the token dialog) and rejects with an ApiError, so
// pages only have to show errors, never to know about auth.

const TOKEN_KEY = 'vigil.token';

export function getToken() {
  return sessionStorage.getItem(TOKEN_KEY);
}

export function hasToken() {
  return sessionStorage.getItem(TOKEN_KEY) !== null;
}

export function setToken(token) {
  sessionStorage.setItem(TOKEN_KEY, token);
}

export function clearToken() {
  sessionStorage.removeItem(TOKEN_KEY);
}

let unauthenticatedHandler = () => {};

// app.js: what to do on a 401 (message is the server's, "unauthenticated").
export function onUnauthenticated(fn) {
  unauthenticatedHandler = fn;
}

export class ApiError extends Error {
  constructor(status, code, message, field) {
    super(message);
    this.name = 'ApiError';
    this.status = status;   // HTTP status; 0 = the request never got an answer
    this.code = code;       // e.g. "INVALID_ARGUMENT"
    this.field = field || '';
  }
}

function headers(extra) {
  const h = new Headers(extra || {});
  const token = getToken();
  if (token) h.set('Authorization', 'Bearer ' + token);
  return h;
}

// Turns a non-2xx answer into an ApiError with the server's message.
async function errorOf(res) {
  let code = 'HTTP_' + res.status, message = res.statusText || ('HTTP ' + res.status), field = '';
  try {
    const body = await res.json();
    if (body && body.error) {
      code = body.error.code || code;
      message = body.error.message || message;
      field = body.error.field || '';
    }
  } catch (_) { /* not JSON: keep the status line */ }
  const err = new ApiError(res.status, code, message, field);
  if (res.status === 401) {
    clearToken();
    unauthenticatedHandler(message);
  }
  return err;
}

// The answers boot.js asked for ahead of the page (a deep link's, or a
// sweep's pointed at in the list): a GET of one of their paths takes its
// answer (once, while fresh) instead of asking again.
function takeBooted(path, opts) {
  const kept = window.vigilPrefetch;
  if (!kept || (opts.method && opts.method !== 'GET') || opts.body !== undefined || !kept.has(path)) return null;
  const {res, at} = kept.get(path);
  kept.delete(path);
  return performance.now() - at < window.vigilPrefetchFresh ? res : null;
}

// The sweep page's answers for sweep `id`, asked for now (the sweeps list,
// when its link is pointed at: the page then opens on answers in hand).
export function prefetchSweep(id) {
  if (window.vigilPrefetchSweep) window.vigilPrefetchSweep(id);
}

async function send(path, opts = {}) {
  let res;
  try {
    const early = takeBooted(path, opts);
    res = await (early || fetch(path, {
      method: opts.method || 'GET',
      headers: headers(opts.headers),
      body: opts.body,
      signal: opts.signal,
      cache: 'no-store',
    }));
  } catch (e) {
    if (e.name === 'AbortError') throw e;
    throw new ApiError(0, 'UNAVAILABLE', 'cannot reach vigild (' + e.message + ')');
  }
  if (!res.ok) throw await errorOf(res);
  return res;
}

// GET or POST returning parsed JSON.
export async function api(path, opts = {}) {
  const res = await send(path, opts);
  if (res.status === 204) return {};
  return res.json();
}

export function apiPost(path, body, opts = {}) {
  return api(path, {
    ...opts,
    method: 'POST',
    body: body === undefined ? '' : body,
    headers: {'Content-Type': 'application/json'},
  });
}

// A binary answer (a PNG, a CSV) as a Blob.
export async function apiBlob(path, opts = {}) {
  const res = await send(path, opts);
  return res.blob();
}

// An image route decoded for drawing (ImageBitmap where available).
export async function apiImage(path, opts = {}) {
  const blob = await apiBlob(path, opts);
  if (typeof createImageBitmap === 'function') return createImageBitmap(blob);
  const url = URL.createObjectURL(blob);
  try {
    const img = new Image();
    img.src = url;
    await img.decode();
    return img;
  } finally {
    URL.revokeObjectURL(url);
  }
}

// Downloads a route's body as a file: fetch (with the header) + Blob + a
// temporary <a download> click, since a plain link cannot carry the token.
export async function downloadFile(path, filename, opts = {}) {
  const blob = await apiBlob(path, opts);
  const url = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = url;
  a.download = filename;
  a.style.display = 'none';
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

// Reads one SSE response to its end, calling onEvent(name, data) per block.
// Blocks are "event: NAME" / "data: JSON" lines ended by a blank line.
// A chunk holding many events (a replay arrives in a few large ones) is
// handled in slices of about SLICE_MS, yielding in between, so the first
// frame is drawn and the page stays responsive while the rest is parsed.
const SLICE_MS = 12;
const PIECE_BYTES = 64 * 1024;
const yieldNow = () => new Promise((r) => setTimeout(r, 0));
// After a stream's first event: let the page paint it before parsing on.
const yieldPaint = () => new Promise((r) => requestAnimationFrame(() => setTimeout(r, 0)));

async function readEvents(res, onEvent, signal, skip) {
  const reader = res.body.getReader();
  const decoder = new TextDecoder();
  let buf = '', painted = false;
  const flush = (block) => {
    let name = 'message', data = '';
    let at = 0;
    while (at <= block.length) {
      let nl = block.indexOf('\n', at);
      if (nl < 0) nl = block.length;
      const line = block.slice(at, nl);
      at = nl + 1;
      if (!line || line[0] === ':') continue;
      const colon = line.indexOf(':');
      const field = colon < 0 ? line : line.slice(0, colon);
      let value = colon < 0 ? '' : line.slice(colon + 1);
      if (value[0] === ' ') value = value.slice(1);
      if (field === 'event') name = value;
      else if (field === 'data') data = data ? data + '\n' + value : value;
    }
    if (!data) return;
    if (skip && skip(name)) { onEvent(name, null); return; }   // counted, not parsed
    let parsed;
    try { parsed = JSON.parse(data); } catch (_) { parsed = data; }
    onEvent(name, parsed);
  };
  let t0 = performance.now();
  for (;;) {
    if (signal && signal.aborted) { reader.cancel().catch(() => {}); return; }
    const {value, done} = await reader.read();
    if (done) break;
    // A chunk can be megabytes (a prefetched replay buffers while the page
    // changes): decode and scan it in pieces, so the first frame waits for
    // one piece, not for the whole chunk's text.
    for (let off = 0; off < value.length; off += PIECE_BYTES) {
      buf += decoder.decode(value.subarray(off, off + PIECE_BYTES), {stream: true});
      // Normalise CRLF once per piece so block splitting sees "\n\n"; a
      // trailing CR waits for the next piece (it may be a CRLF's half).
      if (buf.indexOf('\r') >= 0) {
        const cr = buf.endsWith('\r');
        buf = (cr ? buf.slice(0, -1) : buf).replace(/\r\n?/g, '\n') + (cr ? '\r' : '');
      }
      // Scan with a moving start and cut the buffer once per piece.
      let start = 0, cut;
      while ((cut = buf.indexOf('\n\n', start)) >= 0) {
        flush(buf.slice(start, cut));
        start = cut + 2;
        if (!painted || performance.now() - t0 > SLICE_MS) {
          if (painted) await yieldNow();
          else { painted = true; await yieldPaint(); }
          if (signal && signal.aborted) { reader.cancel().catch(() => {}); return; }
          t0 = performance.now();
        }
      }
      if (start) buf = buf.slice(start);
    }
  }
  buf += decoder.decode();
  if (buf.trim()) flush(buf);
}

// A replay comes in two requests: its first REPLAY_HEAD frames alone, small
// enough to arrive, parse and draw at once, then (?from=) the rest, which
// for N = 20 is megabytes. The head's stream ends with a "more" event.
// One frame (4 kB with N = 20): the rest is asked for as soon as it is
// drawn and its first frames follow within milliseconds, while a longer
// head only makes the first frame wait for more bytes (through DevTools,
// as in the browser tests, every byte of a response is also copied and
// decoded on the page's thread: 60 frames cost tens of milliseconds).
export const REPLAY_HEAD = 1;
export const replayPath = (trialBase, from = 1) =>
  from === 1 ? `${trialBase}/replay?to=${REPLAY_HEAD}` : `${trialBase}/replay?from=${from}`;

// A stream asked for ahead of its page: the trial table starts a done
// trial's replay on the row's click, so vigild is already re-running it
// while the page changes; the viewer's openEvents takes it over. One not
// taken within 10 s is dropped.
const prefetched = new Map();   // path -> {res: Promise<Response>, ctl, timer}
export function prefetchEvents(path) {
  if (prefetched.has(path)) return;
  const ctl = new AbortController();
  const res = fetch(path, {headers: headers({Accept: 'text/event-stream'}), signal: ctl.signal, cache: 'no-store'});
  res.catch(() => {});
  const timer = setTimeout(() => { ctl.abort(); prefetched.delete(path); }, 10000);
  prefetched.set(path, {res, ctl, timer});
}
function takePrefetched(path) {
  const p = prefetched.get(path);
  if (!p) return null;
  prefetched.delete(path);
  clearTimeout(p.timer);
  return p;
}

// Opens an SSE route. Options:
//   onEvent(name, data)  each event
//   onOpen()             each time the stream (re)connects
//   onEnd()              the stream ended and will not reconnect
//   onError(ApiError)    an HTTP error (no reconnect) or, with reconnect,
//                        each drop (the stream then reconnects)
//   reconnect()          -> bool (or a Promise of one): called when a stream
//                        ends or drops; true = open it again after a
//                        back-off (progress streams), 'now' = at once (a
//                        live watch that fell behind)
//   signal               an AbortSignal that closes it for good
//   skip(name)           -> bool: true = deliver this event's data as null
//                        without parsing it (frames past the viewer's cap)
// Returns {close()}.
export function openEvents(path, o) {
  const ctl = new AbortController();
  if (o.signal) {
    if (o.signal.aborted) ctl.abort();
    else o.signal.addEventListener('abort', () => ctl.abort(), {once: true});
  }
  let delay = 1000;
  let pre = takePrefetched(path);
  // The prefetch's own controller, held apart from `pre` (which is cleared
  // once its response is taken): closing the stream aborts its fetch too.
  const preCtl = pre ? pre.ctl : null;
  if (preCtl) ctl.signal.addEventListener('abort', () => preCtl.abort(), {once: true});
  (async () => {
    for (;;) {
      let dropped = null;
      try {
        const res = pre ? await pre.res : await fetch(path, {
          headers: headers({Accept: 'text/event-stream'}),
          signal: ctl.signal,
          cache: 'no-store',
        });
        pre = null;
        if (!res.ok) {
          const err = await errorOf(res);
          if (o.onError) o.onError(err);
          return;
        }
        if (o.onOpen) o.onOpen();
        delay = 1000;
        await readEvents(res, o.onEvent, ctl.signal, o.skip);
      } catch (e) {
        if (ctl.signal.aborted) return;
        dropped = new ApiError(0, 'UNAVAILABLE', 'stream dropped (' + (e.message || e) + ')');
      }
      if (ctl.signal.aborted) return;
      const again = o.reconnect ? await o.reconnect() : false;
      if (ctl.signal.aborted) return;
      if (!again) {
        if (dropped && o.onError) o.onError(dropped);
        else if (o.onEnd) o.onEnd();
        return;
      }
      if (dropped && o.onError) o.onError(dropped);
      if (again === 'now' && !dropped) continue;
      await new Promise((r) => setTimeout(r, delay));
      delay = Math.min(delay * 2, 10000);
      if (ctl.signal.aborted) return;
    }
  })();
  return {close: () => ctl.abort()};
}

// Maps do not change while vigild runs: their details and images are
// fetched once per page load and shared by the viewer and the maps page.
const mapCache = new Map();
function cached(key, load) {
  let p = mapCache.get(key);
  if (!p) {
    p = load();
    mapCache.set(key, p);
    p.catch(() => mapCache.delete(key));   // a failure is retried next time
  }
  return p;
}

// {map, occupancy}: GET /maps/{name} and its occupancy.png, decoded.
export function getMap(name) {
  const base = `/api/v1/maps/${encodeURIComponent(name)}`;
  return cached('map:' + name, async () => {
    const [res, occupancy] = await Promise.all([api(base), apiImage(base + '/occupancy.png')]);
    return {map: res.map, occupancy};
  });
}

// What the trial table last showed of a trial ({state, map, source,
// idleness, worker}): the viewer opened from a row can start its replay,
// draw its map (with the source) and fix its idleness scale without
// waiting for GET trial. A done trial stays done, so the
// hint cannot mislead.
const trialStates = new Map();
export function noteTrialState(sweepId, index, state, map, source, idleness, worker) {
  trialStates.set(`${sweepId}/${index}`, {state, map, source, idleness, worker});
}
export function trialStateHint(sweepId, index) {
  return trialStates.get(`${sweepId}/${index}`);
}

// A source's signal.png over the map, decoded.
export function getSignal(name, source) {
  return cached(`signal:${name}|${source}`, () =>
    apiImage(`/api/v1/maps/${encodeURIComponent(name)}/signal.png?source=${encodeURIComponent(source)}`));
}
