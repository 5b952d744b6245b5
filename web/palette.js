// The page's fixed colours and marker shapes, in one place so that a colour
// means the same thing in every chart of every sweep. The rule: colour
// stands for what a series is (an algorithm; later also a patrol strategy),
// a marker shape for a distribution of roles. Each is a named map, never
// the order things appear in: ECOLI is the same green whether a sweep has
// one algorithm or three. The colours are Okabe and Ito's set, which stays
// distinguishable under the common colour-vision deficiencies.
//
// Another kind of series takes its names with defineColors('strategy',
// {name: colour}); a name with no colour of its own gets a spare colour
// picked by a hash of the name, so it too is the same wherever it shows.

export const OKABE_ITO = {
  black: '#000000', orange: '#E69F00', skyBlue: '#56B4E9', bluishGreen: '#009E73',
  yellow: '#F0E442', blue: '#0072B2', vermillion: '#D55E00', reddishPurple: '#CC79A7',
};

// kind -> Map(name -> colour).
const COLORS = {
  // The search algorithms (a trial's `algorithm`).
  algorithm: new Map([
    ['pso', OKABE_ITO.blue],
    ['hcpso', OKABE_ITO.vermillion],
    ['ecoli', OKABE_ITO.bluishGreen],
  ]),
  // Series that pool or stand outside the algorithms (kept off their hues).
  series: new Map([
    ['pooled', '#3e4c59'],      // every algorithm together
    ['idleness', '#3e4c59'],    // the viewer's mean node idleness
    ['rssi', '#7a5c00'],        // the viewer's best RSSI
  ]),
  // Patrol strategies: filled in by defineColors when they are series.
  strategy: new Map(),
};

// The spare colours for names without their own, in a fixed order.
const SPARE = [OKABE_ITO.orange, OKABE_ITO.reddishPurple, OKABE_ITO.skyBlue, '#7a5c00', OKABE_ITO.black];

// Adds (or replaces) named colours of a kind: defineColors('strategy', {cyclic: '#...'}).
export function defineColors(kind, entries) {
  if (!COLORS[kind]) COLORS[kind] = new Map();
  for (const [name, color] of Object.entries(entries)) COLORS[kind].set(name, color);
}

// The colour of `name` among `kind` (default: algorithm).
export function colorOf(name, kind = 'algorithm') {
  const known = COLORS[kind] && COLORS[kind].get(name);
  if (known) return known;
  let hash = 0;
  for (const ch of String(name)) hash = (hash * 31 + ch.codePointAt(0)) >>> 0;
  return SPARE[hash % SPARE.length];
}

// Every named colour of a kind, in the order they were defined.
export function namedColors(kind = 'algorithm') {
  return [...(COLORS[kind] || new Map())];
}

// The viewer's robots, by role and mode ("role-mode"; "return" for any
// robot returning to patrol).
export const ROBOT_COLORS = {
  'patroller-patrol': OKABE_ITO.blue,
  'searcher-patrol': OKABE_ITO.bluishGreen,
  'searcher-search': OKABE_ITO.orange,
  'patroller-search': OKABE_ITO.vermillion,
  'return': OKABE_ITO.reddishPurple,
};

// The roles in the viewer's role lanes: the colours the robots of that
// role have while doing their own task (patrolling, searching).
export const ROLE_COLORS = {
  patroller: OKABE_ITO.blue,
  searcher: OKABE_ITO.orange,
};

// The distributions of roles (docs/WEB_CONTRACT.md), in the paper's order,
// each with its marker shape and (for lines) its dash pattern.
export const DISTRIBUTIONS = ['All Patrol', 'Patrol Skew', '50/50', 'Search Skew', 'All Search'];
const MARKS = {
  'All Patrol': {shape: 'circle', dash: []},
  'Patrol Skew': {shape: 'square', dash: [8, 3]},
  '50/50': {shape: 'triangle', dash: [2, 3]},
  'Search Skew': {shape: 'diamond', dash: [8, 3, 2, 3]},
  'All Search': {shape: 'triangle-down', dash: [14, 4]},
};

export function shapeOf(distribution) {
  return (MARKS[distribution] || MARKS['All Patrol']).shape;
}

export function dashOf(distribution) {
  return (MARKS[distribution] || MARKS['All Patrol']).dash;
}
