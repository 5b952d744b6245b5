// The spec editor's text helpers, no DOM: the spec pretty-printed in
// docs/SWEEPS.md's key order, and a small JSON scanner that maps a JSON
// pointer from one of vigild's "path: message" lines back to offsets in
// the editor's text, so the offending value can be selected (a plain
// textarea can only show a selection, not colours).

// The spec with its keys in docs/SWEEPS.md's order (vigild sends them
// sorted): name, description, base_seed, repeats, maps, grid, fixed, variants.
export function specOrder(spec) {
  const order = (o, keys) => {
    if (!o || typeof o !== 'object' || Array.isArray(o)) return o;
    const out = {};
    for (const k of keys) if (k in o) out[k] = o[k];
    for (const k of Object.keys(o)) if (!(k in out)) out[k] = o[k];
    return out;
  };
  const s = order(spec, ['name', 'description', 'base_seed', 'repeats', 'maps', 'grid', 'fixed', 'variants']);
  if (s && Array.isArray(s.maps)) s.maps = s.maps.map((m) => order(m, ['map', 'n', 'sources']));
  if (s && s.grid) s.grid = order(s.grid, ['k']);
  return s;
}

// JSON.stringify(v, null, 2), but a short array of plain values stays on
// one line ("n": [6, 12]) so a spec reads like docs/SWEEPS.md.
export function prettyJson(v, indent = '') {
  if (Array.isArray(v)) {
    if (!v.length) return '[]';
    if (v.every((x) => x === null || typeof x !== 'object')) {
      const one = '[' + v.map((x) => JSON.stringify(x)).join(', ') + ']';
      if (one.length + indent.length <= 90) return one;
    }
    const inner = indent + '  ';
    return '[\n' + v.map((x) => inner + prettyJson(x, inner)).join(',\n') + '\n' + indent + ']';
  }
  if (v && typeof v === 'object') {
    const keys = Object.keys(v);
    if (!keys.length) return '{}';
    const inner = indent + '  ';
    return '{\n' + keys.map((k) => inner + JSON.stringify(k) + ': ' + prettyJson(v[k], inner)).join(',\n') + '\n' + indent + '}';
  }
  return JSON.stringify(v);
}

// "/maps/0/map: unknown map 'x'" -> {path: "/maps/0/map", rest: "unknown map 'x'"}.
export function splitPath(line) {
  const m = /^(\/[^:\s]*|)\s*:\s(.*)$/s.exec(line);
  if (m && m[1]) return {path: m[1], rest: m[2]};
  return {path: '', rest: line};
}

export function lineOf(text, offset) {
  let n = 1;
  for (let i = 0; i < offset && i < text.length; i++) if (text.charCodeAt(i) === 10) n++;
  return n;
}

// Text offsets [start, end) of what an error line names: the value at its
// JSON pointer (or the nearest enclosing one that exists), or the line of a
// "line L, column C" parse error. null when nothing can be located.
export function locate(text, pointer, line) {
  const lc = /line (\d+), column (\d+)/.exec(line);
  if (lc) {
    const want = Number(lc[1]);
    let start = 0;
    for (let n = 1; n < want; n++) {
      const nl = text.indexOf('\n', start);
      if (nl < 0) return null;
      start = nl + 1;
    }
    let end = text.indexOf('\n', start);
    if (end < 0) end = text.length;
    return [start, end];
  }
  if (!pointer) return null;
  let spans;
  try { spans = jsonSpans(text); } catch (_) { return null; }
  let p = pointer;
  while (p) {
    if (spans.has(p)) return spans.get(p);
    p = p.slice(0, p.lastIndexOf('/'));
  }
  return null;
}

// Map from JSON pointer to [start, end) for every value of a JSON text
// (object members span from their key). Throws on malformed JSON.
function jsonSpans(text) {
  const spans = new Map();
  let i = 0;
  const ws = () => { while (i < text.length && /\s/.test(text[i])) i++; };
  const fail = () => { throw new Error('bad json at ' + i); };
  const esc = (k) => k.replace(/~/g, '~0').replace(/\//g, '~1');
  function str() {
    const s = i;
    if (text[i] !== '"') fail();
    i++;
    while (i < text.length && text[i] !== '"') i += text[i] === '\\' ? 2 : 1;
    if (i >= text.length) fail();
    i++;
    return JSON.parse(text.slice(s, i));
  }
  function value(path, from) {
    ws();
    const s = i;
    const c = text[i];
    if (c === '{') {
      i++; ws();
      if (text[i] === '}') i++;
      else for (;;) {
        ws();
        const ks = i;
        const key = str();
        ws();
        if (text[i] !== ':') fail();
        i++;
        value(path + '/' + esc(key), ks);
        ws();
        if (text[i] === ',') { i++; continue; }
        if (text[i] === '}') { i++; break; }
        fail();
      }
    } else if (c === '[') {
      i++; ws();
      if (text[i] === ']') i++;
      else for (let n = 0; ; n++) {
        value(path + '/' + n);
        ws();
        if (text[i] === ',') { i++; continue; }
        if (text[i] === ']') { i++; break; }
        fail();
      }
    } else if (c === '"') {
      str();
    } else {
      const m = /^(-?\d+(\.\d+)?([eE][+-]?\d+)?|true|false|null)/.exec(text.slice(i, i + 64));
      if (!m) fail();
      i += m[0].length;
    }
    if (!spans.has(path)) spans.set(path, [from === undefined ? s : from, i]);
  }
  value('');
  return spans;
}
