// The viewer's frame buffer: the frames that have arrived, in step order,
// and what the page derives from them as they come (the two chart series,
// the steps the signal came on and the source was found, the idleness
// colour scale's top, each robot's roles over time). A plain object and functions over it, with no DOM:
// the stream feeds it, playback and drawing read it, and what a new frame
// changed is returned so the caller updates the page.

// Frames kept in memory (about 4 KB each with N = 20): a live view drops
// the oldest beyond it, a replay keeps the first ones and says so.
export const MAX_FRAMES = 20000;
const TRIM = 2000;

export function newFrames() {
  return {
    list: [],                              // the frames, in step order
    fIdle: [], fRssi: [],                  // per frame (same index as list)
    xs: [], idleMean: [], teamRssi: [],    // chart series, a null where steps are missing
    received: 0,                           // frames the stream sent, kept or not
    capped: false,                         // a replay past MAX_FRAMES
    spacing: 0,                            // the usual step gap between frames
    foundStep: null, foundBefore: false, signalStep: null,
    gotLast: false,                        // the trial's last frame came
    idleMax: 1,                            // top of the idleness colour scale
    idleFixed: false,                      // idleMax set from the trial's result, not the frames
    idleFrom: 250,                         // the trial's idleness_from step
    // Per robot id, its roles as runs [{role, from, to}] (steps, inclusive),
    // and every change of role {robot, step, role} in step order; kept
    // whole when a live view drops old frames (a run is a few numbers).
    roleRuns: [], roleSwitches: [],
    rolesVersion: 0,                       // moves when roleRuns changes
  };
}

// Empties the buffer in place (the stream's callbacks hold it).
export function clearFrames(b) {
  b.list.length = 0; b.fIdle.length = 0; b.fRssi.length = 0;
  b.xs.length = 0; b.idleMean.length = 0; b.teamRssi.length = 0;
  b.received = 0; b.capped = false; b.spacing = 0;
  b.foundStep = null; b.foundBefore = false; b.signalStep = null;
  b.gotLast = false;
  if (!b.idleFixed) b.idleMax = 1;
  b.roleRuns.length = 0; b.roleSwitches.length = 0; b.rolesVersion++;
}

// Extends each robot's run of roles with frame f: the run goes on while
// the role stays, and a new one starts (a switch) when it changes.
function addRoles(b, f) {
  for (const r of f.robots || []) {
    const runs = b.roleRuns[r.id] || (b.roleRuns[r.id] = []);
    const last = runs[runs.length - 1];
    if (last && last.role === r.role) { last.to = f.step; continue; }
    if (last) b.roleSwitches.push({robot: r.id, step: f.step, role: r.role});
    runs.push({role: r.role, from: f.step, to: f.step});
  }
  b.rolesVersion++;
}

// Fixes the idleness colour scale of a done trial before its frames come:
// its top is twice the trial's stored mean idleness, rounded up to a nice
// number, so the colours mean the same at every step and do not shift
// while a replay loads. Returns whether the scale changed.
export function fixIdleScale(b, meanIdleness) {
  if (!(meanIdleness > 0)) return false;
  const top = niceCeil(2 * meanIdleness);
  const changed = top !== b.idleMax;
  b.idleMax = top;
  b.idleFixed = true;
  return changed;
}

export function lastStep(b) {
  return b.list.length ? b.list[b.list.length - 1].step : null;
}

// The index of the last frame whose step <= s (0 before the first); -1
// when there are none.
export function indexOfStep(b, s) {
  const frames = b.list;
  let lo = 0, hi = frames.length - 1;
  if (hi < 0) return -1;
  if (s <= frames[0].step) return 0;
  if (s >= frames[hi].step) return hi;
  const guess = s - frames[0].step;
  if (guess >= 0 && guess <= hi && frames[guess].step === s) return guess;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (frames[mid].step <= s) lo = mid; else hi = mid - 1;
  }
  return lo;
}

function niceCeil(v) {
  if (!(v > 0)) return 100;
  const p = Math.pow(10, Math.floor(Math.log10(v)));
  for (const m of [1, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10]) if (m * p >= v) return m * p;
  return 10 * p;
}

// Drops the oldest TRIM frames and their chart points; returns how many
// frames went (the caller moves its frame index back by as many).
function trimOldest(b) {
  b.list.splice(0, TRIM); b.fIdle.splice(0, TRIM); b.fRssi.splice(0, TRIM);
  const first = b.list[0].step;
  let k = 0;
  while (k < b.xs.length && b.xs[k] < first) k++;
  b.xs.splice(0, k); b.idleMean.splice(0, k); b.teamRssi.splice(0, k);
  return TRIM;
}

// Takes one frame of a live view (live) or a replay. Returns what changed:
// added (false for a repeat after a reconnect or a frame past a replay's
// cap), trimmed (frames dropped from the front), capped (the replay just
// reached MAX_FRAMES), idleRaised (idleMax grew).
export function addFrame(b, f, live) {
  const out = {added: false, trimmed: 0, capped: false, idleRaised: false};
  const prev = lastStep(b);
  if (prev !== null && f.step <= prev) return out;  // a repeat after a reconnect
  b.received++;
  if (b.list.length >= MAX_FRAMES) {
    if (live) out.trimmed = trimOldest(b);
    else {
      if (!b.capped) { b.capped = true; out.capped = true; }
      if (f.found && b.foundStep === null) b.foundStep = f.step;
      return out;
    }
  }
  b.list.push(f);
  const idle = f.node_idleness || [];
  let sum = 0, mx = 0;
  for (let i = 0; i < idle.length; i++) { sum += idle[i]; if (idle[i] > mx) mx = idle[i]; }
  if (!b.idleFixed && (f.step >= b.idleFrom || b.list.length === 1)) {
    const nice = niceCeil(mx);
    if (nice > b.idleMax) { b.idleMax = nice; out.idleRaised = true; }
  }
  let best = null;
  for (const r of f.robots || []) {
    if (r.best_rssi !== null && r.best_rssi !== undefined && (best === null || r.best_rssi > best)) best = r.best_rssi;
  }
  const mean = idle.length ? sum / idle.length : null;
  b.fIdle.push(mean);
  b.fRssi.push(best);
  // A jump far beyond the usual spacing (frames missed while a live
  // stream reconnected): break the lines there rather than join them.
  if (prev !== null) {
    const gap = f.step - prev;
    if (b.spacing && gap > Math.max(50, 20 * b.spacing)) { b.xs.push(prev + 1); b.idleMean.push(null); b.teamRssi.push(null); }
    else b.spacing = gap;
  }
  addRoles(b, f);
  b.xs.push(f.step);
  b.idleMean.push(mean);
  b.teamRssi.push(best);
  if (f.found && b.foundStep === null) {
    b.foundStep = f.step;
    b.foundBefore = b.list.length === 1 && live;   // joined a live trial after it was found
  }
  if (f.signal_on && b.signalStep === null) b.signalStep = f.step;
  if (f.last) b.gotLast = true;
  out.added = true;
  return out;
}
