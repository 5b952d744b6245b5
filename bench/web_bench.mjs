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
//       — budget 150 ms;
//   (d) the viewer's playback at 16x and 256x on that trial: frames/s and the
//       longest pause between two animation frames (budget 60 fps, no pause
//       over 50 ms).
// (a), (a') and (c) are measured twice: in a Chromium driven over bare CDP
// (bareChromium: the Target, Page and Runtime domains and the mouse only), as the page runs in a browser a user opened, which is the budget's
// figure; and through Playwright, whose DevTools instrumentation (its
// Network domain keeps and decodes a copy of every response body) slows the
// same page by 100-250 ms here. (b) and (d) are Playwright's.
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

// A Chromium of its own driven over bare CDP (the Target, Page and Runtime
// domains only): no Network domain, console capture, init-script
// world or other DevTools instrumentation attached, so the page runs as in
// a browser a user opened. Under Playwright the same page measures 100-250
// ms slower on this machine (its Network domain keeps and decodes a copy of
// every response body; its listeners run on every console call and frame).
// newTab(): a new tab with the token in its sessionStorage before the page's
// scripts run (as the token dialog leaves it), {sid, evaluate, close}.
async function bareChromium() {
  if (typeof WebSocket !== 'function') throw new Error('the bare-CDP figures need node --experimental-websocket (bench/web_bench.sh passes it)');
  const { spawn } = await import('node:child_process');
  const profile = fs.mkdtempSync(`${os.tmpdir()}/vigil-bench-chromium-`);
  const ch = spawn(cfg.chromium, ['--headless=new', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync', '--remote-debugging-port=0',
    '--window-size=1400,1000', `--user-data-dir=${profile}`, 'about:blank'], { stdio: ['ignore', 'ignore', 'pipe'] });
  const close = async () => {
    if (ch.exitCode === null && ch.signalCode === null) await new Promise((resolve) => { ch.once('exit', resolve); ch.kill(); });
    // Chromium's helper processes may still write the profile for a moment.
    for (let i = 0; ; ++i) {
      try { fs.rmSync(profile, { recursive: true, force: true }); break; } catch (e) {
        if (i >= 20) { log(`left ${profile}: ${e.message}`); break; }
        await new Promise((r) => setTimeout(r, 250));
      }
    }
  };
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
    const newTab = async (token) => {
      const { targetId } = await send('Target.createTarget', { url: 'about:blank' });
      const { sessionId: sid } = await send('Target.attachToTarget', { targetId, flatten: true });
      await send('Page.enable', {}, sid);   // else the script below is not run
      await send('Page.addScriptToEvaluateOnNewDocument', { source: `sessionStorage.setItem('vigil.token', ${JSON.stringify(token)})` }, sid);
      const evaluate = async (expression) => {
        const r = await send('Runtime.evaluate', { expression, awaitPromise: true, returnByValue: true }, sid);
        if (r.exceptionDetails) throw new Error(`page: ${r.exceptionDetails.exception?.description || r.exceptionDetails.text}`);
        return r.result.value;
      };
      return {
        evaluate,
        navigate: (url) => send('Page.navigate', { url }, sid),
        mouse: (type, x, y) => send('Input.dispatchMouseEvent', { type, x, y, button: type === 'mouseMoved' ? 'none' : 'left', clickCount: type === 'mouseMoved' ? 0 : 1 }, sid),
        until: (cond, ms = 30000) => evaluate(`new Promise((resolve, reject) => { const t0 = performance.now();
          const poll = () => (${cond}) ? resolve(true) : performance.now() - t0 > ${ms} ? reject(new Error(${JSON.stringify(cond)})) : setTimeout(poll, 10); poll(); })`),
        close: () => send('Target.closeTarget', { targetId }),
      };
    };
    return { newTab, close: async () => { ws.close(); await close(); } };
  } catch (e) {
    await close();
    throw e;
  }
}

// The bare-CDP figures, `n` runs each: (a) a deep link in a new tab, ms from
// its navigation's start; (a') the sweeps list's link clicked (the pointer
// moved onto it, pressed and released, as Playwright's click does), ms from
// the click; (c) the row of trial 0 of sweep `trialSweep` clicked, ms to its
// first frame drawn. One round before the `n` is not counted.
async function bareFigures(svc, paper, trialSweep, n) {
  const chromium = await bareChromium();
  const out = { a: [], a2: [], c: [] };
  try {
    for (let i = 0; i <= n; ++i) {   // round 0 is not counted: the new Chromium's first tabs start its processes
      const keep = (xs, x) => { if (i > 0) xs.push(x); };
      let tab = await chromium.newTab(svc.token);
      await tab.navigate(`${svc.base}/#/sweeps/${paper}`);
      keep(out.a, await tab.evaluate(ALL_DRAWN));
      await tab.close();

      tab = await chromium.newTab(svc.token);
      await tab.navigate(`${svc.base}/#/sweeps`);
      const link = `#sweeps-table tr[data-sweep-id="${paper}"] td.name a`;
      await tab.until(`document.querySelector('${link}')`);
      const [x, y] = await tab.evaluate(`(() => {
        window.__click = null;
        document.addEventListener('click', () => { if (window.__click === null) window.__click = performance.now(); }, true);
        const r = document.querySelector('${link}').getBoundingClientRect();
        return [r.x + r.width / 2, r.y + r.height / 2];
      })()`);
      const drawn = tab.evaluate(ALL_DRAWN);
      for (const type of ['mouseMoved', 'mousePressed', 'mouseReleased']) await tab.mouse(type, x, y);
      const end = await drawn;
      keep(out.a2, end - await tab.evaluate('window.__click'));
      await tab.close();

      tab = await chromium.newTab(svc.token);
      await tab.navigate(`${svc.base}/#/sweeps/${trialSweep}`);
      await tab.until(`document.querySelector('#trial-table tbody tr[data-index="0"]')`);
      keep(out.c, await tab.evaluate(`new Promise((resolve) => {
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
      await tab.close();
    }
  } finally {
    await chromium.close();
  }
  return out;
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
  await browser.close();   // one browser at a time: the bare-CDP one measures alone
  browser = null;
  const bare = await bareFigures(svc, paper, n20, runs);
  const load1 = os.loadavg();

  const fmt = (x) => x.toFixed(1).padStart(8);
  const row = (label, budget, xs) => console.log(`${label.padEnd(52)}${budget.padStart(7)}${fmt(median(xs))} ms${fmt(Math.max(...xs))} ms  ${xs.length}`);
  console.log(`\nweb_bench: paper sweep ${paper} (87,480 trials), Cumberland N = 20 sweep ${n20}, at ${svc.base}\n`);
  console.log('figure                                               budget    median       max   runs');
  row('(a) deep link -> every section drawn', '500 ms', bare.a);
  row('    the same through Playwright', '', a);
  row("(a') sweeps list click -> every section drawn", '300 ms', bare.a2);
  row('    the same through Playwright', '', a2);
  row('(b) trial table: Next -> new rows', '100 ms', b.next);
  row('(b) trial table: sort (header click) -> new rows', '100 ms', b.sort);
  row('(b) trial table: filter (Enter) -> new rows', '100 ms', b.filter);
  row('(c) click on row -> first replay frame drawn', '150 ms', bare.c);
  row('    the same through Playwright', '', c);
  for (const [sp, d] of [[16, d16], [256, d256]]) {
    if (!d) { console.log(`(d) playback at ${sp}x: this page has no such speed or loop; not measured`); continue; }
    console.log(`(d) playback at ${String(sp).padEnd(3)}x, N = 20`.padEnd(52) + `60 fps${fmt(d.fps)} fps, longest pause ${d.longest.toFixed(1)} ms (budget 50), ${d.over50} over 50 ms in ${d.span.toFixed(1)} s`);
  }
  const list = (xs) => xs.map((x) => x.toFixed(0)).join(' ');
  console.log(`\nruns, bare CDP: (a) ${list(bare.a)}; (a') ${list(bare.a2)}; (c) ${list(bare.c)} ms`);
  console.log(`runs, Playwright: (a) ${list(a)}; (a') ${list(a2)}; (c) ${list(c)} ms`);
  console.log(`load average before / after: ${load0.map((x) => x.toFixed(1)).join(' ')} / ${load1.map((x) => x.toFixed(1)).join(' ')} (${os.cpus().length} cores)`);
} finally {
  if (browser) await browser.close().catch(() => {});
  if (!args.url) {
    await svc.stop();
    fs.rmSync(svc.dir, { recursive: true, force: true });  // logs, and the database unless --db
  }
}
