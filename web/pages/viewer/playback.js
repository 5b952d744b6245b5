// The viewer's playback: the position in the frames (a frame index, the
// blend toward the next frame, the simulated step), play and pause, a step
// back or forward, seeking, the speed, following a live trial, and the
// animation-frame timer that advances it all and draws. State is one plain
// object (v.pos); the functions take the viewer record v.
//
// Playback runs on requestAnimationFrame and advances elapsed_ms × speed /
// 1000 steps (1× = one simulated second per second), blending robot
// positions between steps. The URL follows the step (replaceState, no
// history entry) at most a few times a second: browsers throttle rapid
// replaceState calls.

import {setText} from '../../dom.js';
import {indexOfStep} from './frames.js';
import {drawNow} from './drawing.js';

const HASH_MS = 250;

// wanted: the step to open at (a ?step= deep link), or null.
export function newPlayback(speed, wanted) {
  return {
    cur: 0, frac: 0, simStep: 0,   // frame index, blend toward the next, simulated step
    playing: false, speed,
    follow: true,                   // a live view shows the newest frame
    userMoved: false,               // the user moved the position (the deep link yields)
    wanted,
    lastTs: 0, lastHash: 0, hashTimer: 0, drawScheduled: false,
    onKey: null,                    // the keydown listener
  };
}

// Back to the first frame, following (the frames were cleared).
export function rewind(p) {
  p.cur = 0; p.frac = 0; p.simStep = 0; p.follow = true;
}

// Wires the timeline controls and the keyboard; stopPlayback undoes it.
export function startPlayback(v) {
  const {ui, pos} = v, frames = v.frames.list;
  ui.playBtn.addEventListener('click', () => setPlaying(v, !pos.playing));
  ui.backBtn.addEventListener('click', () => { if (frames[pos.cur - 1]) setStep(v, frames[pos.cur - 1].step); });
  ui.fwdBtn.addEventListener('click', () => { if (frames[pos.cur + 1]) setStep(v, frames[pos.cur + 1].step); });
  ui.timeline.addEventListener('input', () => setStep(v, Number(ui.timeline.value)));
  ui.speedSel.addEventListener('change', () => { pos.speed = Number(ui.speedSel.value); });
  ui.followBtn.addEventListener('click', () => {
    pos.follow = true;
    ui.followBtn.hidden = true;
    if (frames.length) setStep(v, frames[frames.length - 1].step);
    pos.follow = true;
    ui.followBtn.hidden = true;
  });
  pos.onKey = (e) => {
    if (e.target && /^(INPUT|SELECT|TEXTAREA|BUTTON)$/.test(e.target.tagName) && e.target !== ui.timeline) return;
    if (e.key === ' ') { e.preventDefault(); if (!ui.playBtn.disabled) setPlaying(v, !pos.playing); }
    else if (e.key === 'ArrowLeft' && e.target !== ui.timeline) { e.preventDefault(); ui.backBtn.click(); }
    else if (e.key === 'ArrowRight' && e.target !== ui.timeline) { e.preventDefault(); ui.fwdBtn.click(); }
  };
  document.addEventListener('keydown', pos.onKey);
}

export function stopPlayback(v) {
  if (v.pos.hashTimer) clearTimeout(v.pos.hashTimer);
  document.removeEventListener('keydown', v.pos.onKey);
}

// The first frame came: the controls work from now on.
export function enableControls(ui) {
  ui.playBtn.disabled = false;
  ui.timeline.disabled = false;
}

// A frame f was added: move to it when it is the deep link's step or a
// followed live view's newest.
export function followFrame(v, f) {
  const p = v.pos, frames = v.frames.list;
  if (p.wanted !== null && !p.userMoved && f.step >= p.wanted) {
    p.cur = indexOfStep(v.frames, p.wanted); p.frac = 0; p.simStep = frames[p.cur].step;
    p.wanted = null; p.follow = false;
  } else if (v.mode === 'live' && p.follow && p.wanted === null) {
    p.cur = frames.length - 1; p.frac = 0; p.simStep = f.step;
  }
}

// ------------------------------------------------------------ the timer
// A draw at the next animation frame (playing: a step of playback first).
export function requestDraw(v) {
  const p = v.pos;
  if (p.drawScheduled || v.destroyed) return;
  p.drawScheduled = true;
  requestAnimationFrame((ts) => onAnimationFrame(v, ts));
}

function onAnimationFrame(v, ts) {
  const p = v.pos;
  p.drawScheduled = false;
  if (v.destroyed) return;
  if (p.playing) advance(v, ts);
  drawNow(v);
  if (p.playing) requestDraw(v);
}

function advance(v, ts) {
  const p = v.pos, b = v.frames, frames = b.list, ui = v.ui;
  const dt = p.lastTs ? Math.min(250, ts - p.lastTs) : 0;
  p.lastTs = ts;
  if (!frames.length) return;
  const lastStep = frames[frames.length - 1].step;
  p.simStep = Math.min(p.simStep + (dt * p.speed) / 1000, lastStep);
  p.cur = indexOfStep(b, Math.floor(p.simStep));
  const a = frames[p.cur], n = frames[p.cur + 1];
  p.frac = n ? Math.min(0.999, Math.max(0, (p.simStep - a.step) / (n.step - a.step))) : 0;
  if (p.simStep >= lastStep) {
    p.frac = 0;
    if (v.mode === 'live' && !b.gotLast) { p.follow = true; setText(ui.followBtn, 'Follow live'); ui.followBtn.hidden = true; }
    else if (v.net.done || b.gotLast) setPlaying(v, false);
  }
  if (ts - p.lastHash > 1000) { p.lastHash = ts; writeHash(v); }
}

// ------------------------------------------------------------ controls
export function setPlaying(v, on) {
  const p = v.pos, b = v.frames, frames = b.list;
  if (on && frames.length && p.cur >= frames.length - 1 && (v.net.done || b.gotLast)) {
    p.cur = 0; p.simStep = frames[0].step;   // play again from the start
  }
  p.playing = on && frames.length > 0;
  setText(v.ui.playBtn, p.playing ? '❚❚ Pause' : '▶ Play');
  p.lastTs = 0;
  if (p.playing) {
    if (frames[p.cur]) p.simStep = frames[p.cur].step + p.frac;
    requestDraw(v);
  } else {
    p.frac = 0;
    drawNow(v);
    writeHash(v);
  }
}

// Moves to the frame at step s (the last one at or before it); before any
// frame has come, s is where the viewer opens.
export function setStep(v, s, fromUser = true) {
  const p = v.pos, b = v.frames, frames = b.list, ui = v.ui;
  if (!frames.length) { p.wanted = Number(s); return; }
  if (p.playing) { p.playing = false; setText(ui.playBtn, '▶ Play'); }
  if (fromUser) p.userMoved = true;
  p.cur = indexOfStep(b, Number(s));
  p.frac = 0;
  p.simStep = frames[p.cur].step;
  if (v.mode === 'live') {
    p.follow = p.cur === frames.length - 1 && !b.gotLast;
    ui.followBtn.hidden = p.follow || b.gotLast;
  }
  drawNow(v);
  writeHash(v);
}

function writeHash(v) {
  const p = v.pos;
  if (p.hashTimer) return;
  p.hashTimer = setTimeout(() => {
    p.hashTimer = 0;
    const f = v.frames.list[p.cur];
    if (!f || v.destroyed) return;
    const want = `#/sweeps/${v.sweepId}/trials/${v.index}?step=${f.step}`;
    if (location.hash !== want) history.replaceState(null, '', want);
  }, HASH_MS);
}
