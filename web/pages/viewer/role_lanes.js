// The viewer's role lanes: one lane per robot across the trial's steps,
// coloured by the robot's role (patroller, searcher) as the frames say it,
// with a mark at each change of role, a line at the playback position, and
// at the lane's end the robot's steps in search mode (from the trial's
// result once it is known). Under roles = static the lanes are one colour
// each; under an adaptive policy they show who switched, when and how
// often.
//
// The lanes are plain elements placed in per cent of the trial's steps, so
// the browser lays them out at any width; they are rebuilt with the charts
// (a few times a second while frames come, and only when the runs moved),
// and the position line moves per drawn frame. A click on a lane seeks to
// that step.

import {h, fill, setText} from '../../dom.js';
import {fmtInt} from '../../format.js';
import {ROLE_COLORS} from '../../palette.js';

const ROLE_NAMES = {patroller: 'patroller', searcher: 'searcher'};

export function newRoleLanes() {
  return {built: -1, total: 0};
}

// The box the lanes live in, with their legend (into the layout).
export function roleLanesBox(ui) {
  ui.roleLanes = h('div', {id: 'role-lanes', class: 'role-lanes', role: 'img',
    'aria-label': 'each robot\u2019s role over the trial: a lane per robot, coloured by role, a mark at each switch'});
  ui.roleCursor = h('div', {class: 'role-cursor', hidden: true});
  ui.roleSummary = h('span', {class: 'muted', id: 'role-summary'});
  return h('section', {class: 'panel role-panel'},
    h('h2', {class: 'h3'}, 'Roles over time ', ui.roleSummary),
    h('div', {class: 'role-stage'}, ui.roleLanes, ui.roleCursor),
    h('div', {class: 'legend role-legend', id: 'role-legend'},
      Object.entries(ROLE_COLORS).map(([role, color]) => h('span', {class: 'item'},
        h('span', {class: 'swatch', style: {background: color}}), ROLE_NAMES[role] || role)),
      h('span', {class: 'item'}, h('span', {class: 'switch-swatch'}), 'role switch'),
      h('span', {class: 'item muted'}, 'right: steps searching')));
}

// The last step the lanes span: the trial's steps when known, else the
// newest frame's.
function spanOf(v) {
  const p = v.trial && v.trial.params, list = v.frames.list;
  const last = list.length ? list[list.length - 1].step : 0;
  return Math.max(p && p.steps ? Number(p.steps) : 0, last, 1);
}

// Rebuilds the lanes when the runs or the span changed.
export function paintRoleLanes(v) {
  const ui = v.ui, b = v.frames, rl = v.roleLanes;
  if (!ui.roleLanes) return;
  const total = spanOf(v);
  const searched = v.trial && v.trial.result && v.trial.result.robot_search_steps;
  const key = b.rolesVersion * 7 + (searched ? 1 : 0);
  if (rl.built === key && rl.total === total) return;
  rl.built = key;
  rl.total = total;
  const pct = (s) => `${(100 * Math.min(Math.max(s, 0), total)) / total}%`;
  const lanes = [];
  b.roleRuns.forEach((runs, id) => {
    if (!runs) return;
    const bar = h('div', {class: 'lane-bar', dataset: {robot: id}});
    runs.forEach((run, i) => {
      const end = i + 1 < runs.length ? runs[i + 1].from : run.to + 1;
      bar.append(h('div', {class: 'role-run', dataset: {role: run.role, from: run.from, to: end - 1},
        title: `robot ${id}: ${run.role}, steps ${run.from}\u2013${end - 1}`,
        style: {left: pct(run.from), width: pct(end - run.from), background: ROLE_COLORS[run.role] || '#888'}}));
      if (i > 0) {
        bar.append(h('div', {class: 'role-switch', dataset: {step: run.from},
          title: `robot ${id}: ${runs[i - 1].role} \u2192 ${run.role} at step ${run.from}`, style: {left: pct(run.from)}}));
      }
    });
    bar.addEventListener('click', (e) => {
      const box = bar.getBoundingClientRect();
      if (box.width > 0 && v.seek) v.seek(Math.round(((e.clientX - box.left) / box.width) * total));
    });
    const steps = searched ? searched[id] : null;
    lanes.push(h('div', {class: 'lane', dataset: {robot: id}},
      h('span', {class: 'lane-label'}, 'R' + id), bar,
      h('span', {class: 'lane-steps', title: `robot ${id}: steps in search mode`}, steps != null ? fmtInt(steps) : '')));
  });
  fill(ui.roleLanes, lanes);
  ui.roleLanes.dataset.switches = String(b.roleSwitches.length);
  const r = v.trial && v.trial.result;
  const switches = r && r.role_switches != null && v.frames.gotLast ? r.role_switches : b.roleSwitches.length;
  setText(ui.roleSummary, `\u00b7 ${fmtInt(switches)} role switch${switches === 1 ? '' : 'es'}` +
    (v.trial && v.trial.params && v.trial.params.roles ? ` (${v.trial.params.roles})` : ''));
  moveRoleCursor(v);
}

// The position line at the frame shown, placed by CSS over the lanes'
// bars (the lanes' label and steps columns are --lane-start and
// --lane-end wide): no layout is read per frame.
export function moveRoleCursor(v) {
  const ui = v.ui, f = v.frames.list[v.pos.cur], total = v.roleLanes.total;
  if (!ui.roleCursor) return;
  if (!f || !total || !ui.roleLanes.firstChild) { ui.roleCursor.hidden = true; return; }
  const frac = Math.min(Math.max(f.step, 0), total) / total;
  ui.roleCursor.hidden = false;
  ui.roleCursor.style.left = `calc(var(--lane-start) + (100% - var(--lane-start) - var(--lane-end)) * ${frac.toFixed(5)})`;
}
