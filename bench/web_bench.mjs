// The web page's speed budgets, measured in Debian's Chromium against a real
// vigild and two one-thread workers (the browser tests' harness), or against
// a running vigild (--url, --token). A benchmark, never a test: it prints
// figures and budgets, and fails only when it cannot measure.
//   (a) a deep link to a finished paper-preset sweep's page (87,480
//       trials): from the navigation's start to every section drawn (both
//       Pareto plots, both success charts, the two statistics tables with
//       rows, the trial table's rows) — budget 500 ms;
//   (a') the same page through the sweeps list: from the click on its link
//       to every section drawn — budget 300 ms;
//   (b) in the page, a trial-table page change (Next), a sort (a header
//       click) and a filter (typed, Enter), each from the input to the new
//       rows in the table — budget 100 ms;
//   (c) a replay's first frame after the click on its row, Cumberland N = 20
//       — budget 150 ms; measured twice: through Playwright, whose Network
//       domain makes DevTools keep and decode every response body, and (c')
//       in a Chromium driven over bare CDP (Target/Page/Runtime only), as a
//       browser without DevTools attached runs the page;
//   (d) the viewer's playback at 16x and 256x on that trial: frames/s and the
//       longest pause between two animation frames (budget 60 fps, no pause
//       over 50 ms).
// (a) to (c) each run to the end of the rendering of the frame in which what
// they wait for is first in the page (AFTER_PAINT): what the user sees, the
// last layout and paint included. Each figure is the median of --runs runs
// (default 5); the machine's load average is printed with them.
import fs from 'node:fs';
import os from 'node:os';
import { parseArgs } from 'node:util';

export const USAGE = `Usage: bash bench/web_bench.sh [BUILD_DIR] [options]
       node bench/web_bench.mjs [options]
  --db FILE          reuse a database that holds a done paper sweep (and the
                     N = 20 trial); otherwise the paper preset is run first
                     (~2.5 min on 2 cores) into FILE, or a temporary one
  --url URL          measure a running vigild's REST address (e.g.
                     http://127.0.0.1:8080) instead of starting one; it needs
                     a done "paper" sweep (87,480 trials) and runs the small
                     N = 20 sweep itself when it has none
  --token TOKEN      the token of --url's vigild (or --token-file FILE)
  --token-file FILE  a file holding it
  --runs N           runs per figure (default 5; the median is reported)
  --play-seconds S   seconds of playback per speed (default 5)
  --help             this text
Needs tests/web/node_modules (cd tests/web && npm ci) and /usr/bin/chromium.`;

let args;
try {
  ({ values: args } = parseArgs({ options: {
    db: { type: 'string' },
    url: { type: 'string' },
    token: { type: 'string' },
    'token-file': { type: 'string' },
    runs: { type: 'string', default: '5' },
    'play-seconds': { type: 'string', default: '5' },
    help: { type: 'boolean', short: 'h' },
  } }));
} catch (e) {
  console.error(`web_bench: ${e.message}\n${USAGE}`);
  process.exit(2);
}
if (args.help) {
  console.log(USAGE);
  process.exit(0);
}
const runs = Number(args.runs);
const playSeconds = Number(args['play-seconds']);
if (!(runs >= 1) || !(playSeconds > 0)) {
  console.error(`web_bench: --runs and --play-seconds take positive numbers\n${USAGE}`);
  process.exit(2);
}
if (args.url && args.db) {
  console.error('web_bench: --db is for the vigild the bench starts; not with --url');
  process.exit(2);
}
const { checkDeps, config, startService, Service, waitFor, median } = await import('../tests/web/harness.mjs');

const cfg = config();
if (args.url) {
  // Only the browser is needed: the service is someone else's.
  if (!fs.existsSync(`${cfg.repo}/tests/web/node_modules/playwright-core/package.json`)) {
    console.error('web_bench: tests/web/node_modules is missing: (cd tests/web && npm ci)');
    process.exit(2);
  }
} else {
  checkDeps(cfg);
}
const { launchBrowser, openPage } = await import('../tests/web/browser.mjs');

const log = (...a) => console.error('web_bench:', ...a);
const n20Spec = {
  name: 'bench-cumberland-20', base_seed: 20, repeats: 1,
  maps: [{ map: 'cumberland', n: [20], sources: ['open'] }],
  grid: { k: [10], algorithm: ['pso'], comm_range: [4], pm: [true] },
  fixed: { steps: 2000 },
};

// A done sweep named `name` with `total` trials in the database, else submit
// `submit` (a route and body) and wait for it, printing progress.
async function doneSweep(svc, name, total, route, body, timeoutMin) {
  const all = (await svc.get('/api/v1/sweeps?page_size=1000')).sweeps;
  const have = all.find((s) => s.name === name && s.total === total && s.state === 'done');
  if (have) { log(`reusing sweep ${have.id} (${name}, ${total} trials)`); return have.id; }
  const id = (await svc.post(route, body)).sweep.id;
  log(`running sweep ${id} (${name}, ${total} trials)...`);
  const t0 = Date.now();
  let shown = 0;
  const s = await waitFor(async () => {
    const s = await svc.sweep(id);
    if (Date.now() - shown > 15000) { shown = Date.now(); log(`  ${s.done}/${s.total} after ${((Date.now() - t0) / 1000).toFixed(0)} s`); }
    if (s.state === 'failed' || s.state === 'cancelled') throw new Error(`sweep ${id} ended ${s.state}`);
    return s.state === 'done' ? s : null;
  }, { timeout: timeoutMin * 60000, interval: 1000, what: `sweep ${id} (${name}) to finish` });
  log(`  done in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  return s.id;
}

// In the page, called from an animation frame callback: calls back with
// performance.now() once that frame is rendered (a task posted during the
// frame's callbacks runs after its style, layout and paint), so that a
// figure counts the rendering of what it waits for, not only the DOM.
const AFTER_PAINT = `(cb) => { const c = new MessageChannel(); c.port1.onmessage = () => cb(performance.now()); c.port2.postMessage(0); }`;

// In the page: resolves with performance.now() when every section of the
// sweep page is drawn (polled each animation frame; the time is that
// frame's rendered).
const ALL_DRAWN = `new Promise((resolve, reject) => {
  const afterPaint = ${AFTER_PAINT};
  const t0 = performance.now();
  const drawn = () => {
    const q = (s) => document.querySelector(s);
    const rows = (s) => document.querySelectorAll(s + ' tbody tr').length;
    return q('#pareto-pm-true') && Number(q('#pareto-pm-true').dataset.points) > 0 &&
      Number(q('#pareto-pm-false').dataset.points) > 0 &&
      document.querySelectorAll('#success-chart canvas').length >= 2 &&
      rows('#mann-whitney-table') > 0 && rows('#fisher-table') > 0 &&
      q('#trial-table tbody tr[data-index]') !== null;
  };
  const tick = () => {
    if (drawn()) afterPaint(resolve);
    else if (performance.now() - t0 > 180000) reject(new Error('the sweep page was not drawn in 180 s'));
    else requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
})`;

// (a) A deep link in a new tab: ms from the navigation's start.
async function deepLink(browser, svc, id) {
  const page = await openPage(browser, { token: svc.token });
  try {
    await page.goto(`${svc.base}/#/sweeps/${id}`);
    return await page.evaluate(ALL_DRAWN);   // performance.now() counts from the navigation's start
  } finally {
    await page.closeAll();
  }
}

// (a') From the sweeps list: ms from the click on the sweep's link.
async function throughList(browser, svc, id) {
  const page = await openPage(browser, { token: svc.token });
  try {
    await page.goto(`${svc.base}/#/sweeps`);
    const link = page.locator(`#sweeps-table tr[data-sweep-id="${id}"] td.name a`);
    await link.waitFor({ timeout: 30000 });
    await page.evaluate(() => {
      window.__click = null;
      document.addEventListener('click', () => { if (window.__click === null) window.__click = performance.now(); }, true);
    });
    await link.click();
    const end = await page.evaluate(ALL_DRAWN);
    return end - await page.evaluate(() => window.__click);
  } finally {
    await page.closeAll();
  }
}

// (b) On the sweep page: a page change, a sort and a filter, each from the
// input to the table's new rows (its busy mark gone, the first row changed).
async function tableOps(browser, svc, id) {
  const page = await openPage(browser, { token: svc.token });
  try {
    await page.goto(`${svc.base}/#/sweeps/${id}`);
    await page.locator('#trial-table tbody tr[data-index]').first().waitFor({ timeout: 60000 });
    const timed = (act) => page.evaluate((act) => new Promise((resolve, reject) => {
      const afterPaint = (cb) => { const c = new MessageChannel(); c.port1.onmessage = () => cb(performance.now()); c.port2.postMessage(0); };  // AFTER_PAINT, inline: Playwright sends the function itself
      const table = document.querySelector('#trial-table');
      const first = () => table.querySelector('tbody tr')?.dataset.index;
      const count = () => document.querySelector('#trial-count').textContent;
      const before = first() + '|' + count();
      const t0 = performance.now();
      if (act === 'next') document.querySelector('#trial-next').click();
      else if (act === 'sort') table.querySelector('th[data-col="ttf"]').click();
      else {
        const input = table.querySelector('input.filter[data-col="algorithm"]');
        input.value = input.value ? '' : '~pso';
        input.dispatchEvent(new KeyboardEvent('keydown', { key: 'Enter', bubbles: true }));
      }
      const tick = () => {
        if (!table.classList.contains('busy') && first() + '|' + count() !== before) afterPaint((t) => resolve(t - t0));
        else if (performance.now() - t0 > 30000) reject(new Error(act + ': the table did not change'));
        else requestAnimationFrame(tick);
      };
      requestAnimationFrame(tick);
    }), act);
    const out = { next: [], sort: [], filter: [] };
    for (let i = 0; i < runs; ++i) {
      out.next.push(await timed('next'));
      out.sort.push(await timed('sort'));
      out.filter.push(await timed('filter'));
    }
    return out;
  } finally {
    await page.closeAll();
  }
}

// (c) Click on the trial's row to the first frame drawn (rAF polling of
// vigilViewer.frames and drawnRobots()). Leaves the page open for (d).
async function firstFrame(browser, svc, id) {
  const page = await openPage(browser, { token: svc.token });
  await page.goto(`${svc.base}/#/sweeps/${id}`);
  const row = page.locator('#trial-table tbody tr[data-index="0"]');
  await row.waitFor({ timeout: 30000 });
  await page.evaluate(() => {
    const afterPaint = (cb) => { const c = new MessageChannel(); c.port1.onmessage = () => cb(performance.now()); c.port2.postMessage(0); };  // AFTER_PAINT, inline: Playwright sends the function itself
    window.__bench = { click: null, first: null };
    document.addEventListener('click', () => { if (window.__bench.click === null) window.__bench.click = performance.now(); }, true);
    const tick = () => {
      const v = window.vigilViewer;
      if (window.__bench.click !== null && v && v.frames > 0 && v.drawnRobots().length > 0) { afterPaint((t) => { window.__bench.first = t; }); return; }
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  });
  await row.click();
  await page.waitForFunction(() => window.__bench.first !== null, null, { timeout: 30000 });
  const ms = await page.evaluate(() => window.__bench.first - window.__bench.click);
  return { ms, page };
}

// (c') The same click in a Chromium of its own driven over bare CDP: no
// Network domain, so no DevTools copy of the replay's body. Each run a new
// tab: token into sessionStorage, open the sweep, wait for its row, then
// one Runtime.evaluate clicks the row and resolves on the first frame.
async function firstFrameBareCdp(svc, id, n) {
  if (typeof WebSocket !== 'function') throw new Error("(c') needs node --experimental-websocket (bench/web_bench.sh passes it)");
  const { spawn } = await import('node:child_process');
  const profile = fs.mkdtempSync(`${os.tmpdir()}/vigil-bench-chromium-`);
  const ch = spawn(cfg.chromium, ['--headless=new', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync', '--remote-debugging-port=0',
    '--window-size=1400,1000', `--user-data-dir=${profile}`, 'about:blank'], { stdio: ['ignore', 'ignore', 'pipe'] });
  try {
    const wsUrl = await new Promise((resolve, reject) => {
      let text = '';
      const timer = setTimeout(() => reject(new Error(`chromium printed no DevTools address: ${text.slice(-500)}`)), 30000);
      ch.stderr.on('data', (d) => { text += d; const m = /DevTools listening on (ws:\S+)/.exec(text); if (m) { clearTimeout(timer); resolve(m[1]); } });
      ch.on('exit', (code) => reject(new Error(`chromium exited (${code}): ${text.slice(-500)}`)));
    });
    const ws = new WebSocket(wsUrl);
    await new Promise((resolve, reject) => { ws.addEventListener('open', resolve); ws.addEventListener('error', reject); });
    let seq = 0;
    const pending = new Map();
    ws.addEventListener('message', (m) => { const d = JSON.parse(m.data); if (d.id && pending.has(d.id)) { pending.get(d.id)(d); pending.delete(d.id); } });
    const send = (method, params = {}, sessionId) => new Promise((resolve, reject) => {
      const i = ++seq;
      pending.set(i, (d) => (d.error ? reject(new Error(`${method}: ${d.error.message}`)) : resolve(d.result)));
      ws.send(JSON.stringify({ id: i, method, params, sessionId }));
    });
    const evaluate = async (sid, expression) => {
      const r = await send('Runtime.evaluate', { expression, awaitPromise: true, returnByValue: true }, sid);
      if (r.exceptionDetails) throw new Error(`page: ${r.exceptionDetails.exception?.description || r.exceptionDetails.text}`);
      return r.result.value;
    };
    const until = (cond, ms = 30000) => `new Promise((resolve, reject) => { const t0 = performance.now();
      const poll = () => (${cond}) ? resolve(true) : performance.now() - t0 > ${ms} ? reject(new Error(${JSON.stringify(cond)})) : setTimeout(poll, 20); poll(); })`;
    const out = [];
    for (let i = 0; i < n; ++i) {
      const { targetId } = await send('Target.createTarget', { url: 'about:blank' });
      const { sessionId: sid } = await send('Target.attachToTarget', { targetId, flatten: true });
      await send('Page.navigate', { url: `${svc.base}/` }, sid);
      await evaluate(sid, until("document.readyState === 'complete'"));
      await evaluate(sid, `sessionStorage.setItem('vigil.token', ${JSON.stringify(svc.token)}); true`);
      await send('Page.navigate', { url: `${svc.base}/#/sweeps/${id}` }, sid);
      await evaluate(sid, until(`document.querySelector('#trial-table tbody tr[data-index="0"]')`));
      out.push(await evaluate(sid, `new Promise((resolve) => {
        const afterPaint = ${AFTER_PAINT};
        let click = null;
        document.addEventListener('click', () => { if (click === null) click = performance.now(); }, true);
        const tick = () => {
          const v = window.vigilViewer;
          if (click !== null && v && v.frames > 0 && v.drawnRobots().length > 0) { afterPaint((t) => resolve(t - click)); return; }
          requestAnimationFrame(tick);
        };
        requestAnimationFrame(tick);
        document.querySelector('#trial-table tbody tr[data-index="0"]').click();
      })`));
      await send('Target.closeTarget', { targetId });
    }
    ws.close();
    return out;
  } finally {
    if (ch.exitCode === null && ch.signalCode === null) await new Promise((resolve) => { ch.once('exit', resolve); ch.kill(); });
    // Chromium's helper processes may still write the profile for a moment.
    for (let i = 0; ; ++i) {
      try { fs.rmSync(profile, { recursive: true, force: true }); break; } catch (e) {
        if (i >= 20) { log(`left ${profile}: ${e.message}`); break; }
        await new Promise((r) => setTimeout(r, 250));
      }
    }
  }
}

// (d) Playback at `speed` from step 0 for `seconds`: the rAF timestamps
// and the step shown at each.
async function play(page, speed, seconds) {
  await page.waitForFunction(() => window.vigilViewer.verified !== null, null, { timeout: 60000 });
  await page.evaluate(() => window.vigilViewer.setStep(0));
  // A page without this speed or a loop (an older build, for comparison): not measured.
  if (!(await page.locator(`#speed-select option[value="${speed}"]`).count()) || !(await page.locator('#loop-toggle').count())) return null;
  await page.selectOption('#speed-select', String(speed));
  await page.check('#loop-toggle');   // at 256x the trial's end comes within seconds: play on from its start
  const s0 = await page.evaluate(() => window.vigilViewer.step);
  await page.click('#play-toggle');
  await waitFor(async () => (await page.evaluate(() => window.vigilViewer.step)) !== s0,
    { timeout: 5000, what: 'the viewer to play after #play-toggle' });
  const d = await page.evaluate((seconds) => new Promise((resolve) => {
    const ts = [], steps = [];
    const tick = (t) => {
      ts.push(t);
      steps.push(window.vigilViewer.step);
      if (t - ts[0] < seconds * 1000) requestAnimationFrame(tick);
      else resolve({ ts, steps });
    };
    requestAnimationFrame(tick);
  }), seconds);
  if (await page.evaluate(() => window.vigilViewer.playing)) await page.click('#play-toggle');
  const span = (d.ts[d.ts.length - 1] - d.ts[0]) / 1000;
  const gaps = d.ts.slice(1).map((t, i) => t - d.ts[i]);
  return { fps: (d.ts.length - 1) / span, longest: Math.max(...gaps), over50: gaps.filter((g) => g > 50).length, span };
}

let svc;
if (args.url) {
  const token = args.token ?? (args['token-file'] ? fs.readFileSync(args['token-file'], 'utf8').trim() : null);
  if (token === null) { console.error('web_bench: --url needs --token or --token-file'); process.exit(2); }
  svc = new Service(cfg, null, token, null);
  svc.base = args.url.replace(/\/+$/, '');
  log(`measuring the running vigild at ${svc.base}`);
} else {
  svc = await startService({ workers: [{ threads: 1 }, { threads: 1 }], db: args.db, cfg, tag: 'webbench' });
}
let browser;
try {
  if (args.db) log(`database ${args.db}${fs.existsSync(args.db) ? '' : ' (new)'}`);
  const paper = await doneSweep(svc, 'paper', 87480, '/api/v1/sweeps?preset=paper', undefined, 20);
  const n20 = await doneSweep(svc, n20Spec.name, 1, '/api/v1/sweeps', n20Spec, 5);
  browser = await launchBrowser(cfg);
  const load0 = os.loadavg();

  // One visit first: vigild's analysis of the sweep is computed once and kept.
  await deepLink(browser, svc, paper);
  const a = [], a2 = [];
  for (let i = 0; i < runs; ++i) a.push(await deepLink(browser, svc, paper));
  for (let i = 0; i < runs; ++i) a2.push(await throughList(browser, svc, paper));
  const b = await tableOps(browser, svc, paper);
  const c = [];
  let last;
  for (let i = 0; i < runs; ++i) {
    const r = await firstFrame(browser, svc, n20);
    c.push(r.ms);
    if (last) await last.closeAll();
    last = r.page;
  }
  const d16 = await play(last, 16, playSeconds);
  const d256 = await play(last, 256, playSeconds);
  await last.closeAll();
  const c2 = await firstFrameBareCdp(svc, n20, runs);
  const load1 = os.loadavg();

  const fmt = (x) => x.toFixed(1).padStart(8);
  const row = (label, budget, xs) => console.log(`${label.padEnd(52)}${budget.padStart(7)}${fmt(median(xs))} ms${fmt(Math.max(...xs))} ms  ${xs.length}`);
  console.log(`\nweb_bench: paper sweep ${paper} (87,480 trials), Cumberland N = 20 sweep ${n20}, at ${svc.base}\n`);
  console.log('figure                                               budget    median       max   runs');
  row('(a) deep link -> every section drawn', '500 ms', a);
  row("(a') sweeps list click -> every section drawn", '300 ms', a2);
  row('(b) trial table: Next -> new rows', '100 ms', b.next);
  row('(b) trial table: sort (header click) -> new rows', '100 ms', b.sort);
  row('(b) trial table: filter (Enter) -> new rows', '100 ms', b.filter);
  row('(c) click on row -> first replay frame drawn', '150 ms', c);
  row("(c') the same, in a Chromium over bare CDP", '150 ms', c2);
  for (const [sp, d] of [[16, d16], [256, d256]]) {
    if (!d) { console.log(`(d) playback at ${sp}x: this page has no such speed or loop; not measured`); continue; }
    console.log(`(d) playback at ${String(sp).padEnd(3)}x, N = 20`.padEnd(52) + `60 fps${fmt(d.fps)} fps, longest pause ${d.longest.toFixed(1)} ms (budget 50), ${d.over50} over 50 ms in ${d.span.toFixed(1)} s`);
  }
  const list = (xs) => xs.map((x) => x.toFixed(0)).join(' ');
  console.log(`\n(a) runs: ${list(a)} ms; (a') runs: ${list(a2)} ms; (c) runs: ${list(c)} ms; (c') runs: ${list(c2)} ms`);
  console.log(`load average before / after: ${load0.map((x) => x.toFixed(1)).join(' ')} / ${load1.map((x) => x.toFixed(1)).join(' ')} (${os.cpus().length} cores)`);
} finally {
  if (browser) await browser.close().catch(() => {});
  if (!args.url) {
    await svc.stop();
    fs.rmSync(svc.dir, { recursive: true, force: true });  // logs, and the database unless --db
  }
}
