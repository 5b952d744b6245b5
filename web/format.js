// Number and time formatting, in one place so every page writes rates, ETAs,
// idleness, normalised values and p-values the same way.

const DASH = '—';

export function isNum(v) {
  return typeof v === 'number' && Number.isFinite(v);
}

// Trials per second: one decimal below 10, none above.
export function fmtRate(v) {
  if (!isNum(v)) return DASH;
  return v >= 10 ? v.toFixed(0) : v.toFixed(1);
}

// Seconds as "42 s", "2 min 10 s", "3 h 5 min"; negative = unknown.
export function fmtDuration(sec) {
  if (!isNum(sec) || sec < 0) return DASH;
  sec = Math.round(sec);
  if (sec < 60) return sec + ' s';
  if (sec < 3600) {
    const m = Math.floor(sec / 60), s = sec % 60;
    return s ? `${m} min ${s} s` : `${m} min`;
  }
  const h = Math.floor(sec / 3600), m = Math.floor((sec % 3600) / 60);
  return m ? `${h} h ${m} min` : `${h} h`;
}

// How long ago a unix-ms time was: "3 s ago", "5 min ago".
export function fmtAgo(unixMs, now = Date.now()) {
  if (!isNum(unixMs) || unixMs <= 0) return 'never';
  const sec = Math.max(0, Math.round((now - unixMs) / 1000));
  if (sec < 60) return sec + ' s ago';
  if (sec < 3600) return Math.floor(sec / 60) + ' min ago';
  if (sec < 86400) return Math.floor(sec / 3600) + ' h ago';
  return Math.floor(sec / 86400) + ' d ago';
}

// A unix-ms time as local "YYYY-MM-DD HH:MM".
export function fmtTime(unixMs) {
  if (!isNum(unixMs) || unixMs <= 0) return DASH;
  const d = new Date(unixMs);
  const p = (n) => String(n).padStart(2, '0');
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())} ${p(d.getHours())}:${p(d.getMinutes())}`;
}

export function fmtFixed(v, digits) {
  return isNum(v) ? v.toFixed(digits) : DASH;
}

// Idleness in steps: 2 decimals.
export const fmtIdle = (v) => fmtFixed(v, 2);
// Normalised values (0 best, 1 worst) and rates: 3 decimals.
export const fmtNorm = (v) => fmtFixed(v, 3);

export function fmtInt(v) {
  return isNum(v) ? String(Math.round(v)) : DASH;
}

// A count with thousands separators: "87,480".
export function fmtCount(v) {
  return isNum(v) ? Math.round(v).toLocaleString('en-US') : DASH;
}

// A share 0..1 as "87.5%".
export function fmtPct(v, digits = 1) {
  return isNum(v) ? (v * 100).toFixed(digits) + '%' : DASH;
}

// p-values: 3 significant digits, small ones in exponent form ("2.31e-7").
export function fmtP(p) {
  if (!isNum(p)) return DASH;
  if (p === 0) return '< 1e-300';   // underflow: smaller than a double holds
  if (p >= 0.001) return String(Number(p.toPrecision(3)));
  return p.toExponential(2);
}

// General numbers with up to `sig` significant digits, no trailing zeros.
export function fmtNum(v, sig = 4) {
  if (!isNum(v)) return DASH;
  if (Number.isInteger(v)) return String(v);
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e7)) return v.toExponential(2);
  return String(Number(v.toPrecision(sig)));
}

// Display names for the search algorithms the report names in lower case.
const ALGORITHM_NAMES = {pso: 'PSO', hcpso: 'HC-PSO', ecoli: 'ECOLI'};
export function algorithmName(a) {
  return ALGORITHM_NAMES[a] || String(a);
}
