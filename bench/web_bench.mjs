// The web page's speed budgets, measured in Debian's Chromium against a real
// vigild and two one-thread workers (the browser tests' harness). A
// benchmark, never a test: it prints figures and budgets, and fails only
// when it cannot measure.
//   (a) a finished paper-preset sweep's page (87,480 trials): from the
//       /results response's arrival (Resource Timing responseEnd) to both
//       Pareto containers having data-points — budget 1 s;
//   (b) a trial-table page, GET /trials with sort and filter, timed from
//       node over 20 requests — budget 50 ms;
//   (c) a replay's first frame after the click on its row, Cumberland N = 20
//       — budget 300 ms; measured twice: through Playwright, whose Network
//       domain makes DevTools keep and decode every response body (the
//       replay is 8 MB, about 150 ms of the page's main thread), and (c')
//       in a Chromium driven over bare CDP (Target/Page/Runtime only), as a
//       browser without DevTools attached runs the page;
//   (d) the viewer's frames/s at 16x on that trial, from requestAnimationFrame
//       timestamps over about 5 s of play.
// Usage: node bench/web_bench.mjs [--db FILE] [--runs N] [--play-seconds S]
//   --db FILE reuses a database that already holds a done paper sweep (and
//   the N = 20 trial); otherwise the paper preset is run first (~2.5 min on
//   2 cores) into FILE, or into a temporary one without --db.
import fs from 'node:fs';
import os from 'node:os';
import { parseArgs } from 'node:util';
import { checkDeps, config, startService, waitFor, median } from '../tests/web/harness.mjs';

const { values: args } = parseArgs({
  options: {
    db: { type: 'string' },
    runs: { type: 'string', default: '5' },
    'play-seconds': { type: 'string', default: '5' },
  },
});
const runs = Number(args.runs);
const playSeconds = Number(args['play-seconds']);

const cfg = config();
checkDeps(cfg);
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

// (a) One load of the sweep page: ms from /results' responseEnd to both
// Pareto containers having data-points set after it (a MutationObserver in
// the page logs every set; the page creates them with data-points="0").
async function sweepPageDraw(browser, svc, id) {
  const page = await openPage(browser, { token: svc.token });
  try {
    await page.addInitScript(() => {
      window.__sets = [];
      new MutationObserver((records) => {
        const t = performance.now();
        for (const r of records) {
          if (r.type === 'attributes' && /^pareto-pm-/.test(r.target.id)) window.__sets.push([t, r.target.id, r.target.dataset.points]);
        }
      }).observe(document, { subtree: true, attributes: true, attributeFilter: ['data-points'] });
      // The /results entry and the first data-points set of each plot after it.
      window.__measure = () => {
        const e = performance.getEntriesByType('resource').find((x) => /\/api\/v1\/sweeps\/\d+\/results$/.test(new URL(x.name).pathname));
        if (!e) return null;
        const after = window.__sets.filter((s) => s[0] >= e.responseEnd);
        const a = after.find((s) => s[1] === 'pareto-pm-true'), b = after.find((s) => s[1] === 'pareto-pm-false');
        if (!a || !b) return null;
        return { ms: Math.max(a[0], b[0]) - e.responseEnd, fetchMs: e.responseEnd - e.startTime, bytes: e.encodedBodySize, points: [a[2], b[2]] };
      };
    });
    await page.goto(`${svc.base}/#/sweeps/${id}`);
    await page.waitForFunction(() => window.__measure() !== null, null, { timeout: 180000 });
    return await page.evaluate(() => window.__measure());
  } finally {
    await page.closeAll();
  }
}

// (b) 20 trial-table pages with sorts and filters, timed from node.
async function tablePages(svc, id) {
  const queries = [
    { order_by: 'ttf desc', filter: 'algorithm=hcpso' },
    { order_by: 'idleness', filter: 'distribution~Skew' },
    { order_by: 'seed desc', filter: 'comm_range=global;found=true' },
    { order_by: 'ttf', filter: 'map=office;n=20', offset: '1000' },
    { order_by: 'worker', filter: 'pm=false;k>=3' },
    { order_by: 'index desc', filter: 'ttf>=100;found=true', offset: '5000' },
    { order_by: 'distribution', filter: 'source=corner', offset: '20000' },
    { order_by: 'idleness desc' },
    { order_by: 'found', filter: 'algorithm=ecoli;comm_range=1.5' },
    { order_by: 'n desc', filter: 'map~cumber', offset: '30000' },
  ];
  const times = [];
  for (let i = 0; i < 20; ++i) {
    const q = new URLSearchParams({ page_size: '50', ...queries[i % queries.length] });
    const r = await svc.call(`/api/v1/sweeps/${id}/trials?${q}`);
    if (r.status !== 200) throw new Error(`GET /trials?${q}: HTTP ${r.status} ${r.text.slice(0, 200)}`);
    times.push({ ms: r.ms, q: q.toString() });
  }
  return times;
}

// (c) Click on the trial's row to the first frame drawn (rAF polling of
// vigilViewer.frames and drawnRobots()). Leaves the page open for (d).
async function firstFrame(browser, svc, id) {
  const page = await openPage(browser, { token: svc.token });
  await page.goto(`${svc.base}/#/sweeps/${id}`);
  const row = page.locator('#trial-table tbody tr[data-index="0"]');
  await row.waitFor({ timeout: 30000 });
  await page.evaluate(() => {
    window.__bench = { click: null, first: null };
    document.addEventListener('click', () => { if (window.__bench.click === null) window.__bench.click = performance.now(); }, true);
    const tick = () => {
      const v = window.vigilViewer;
      if (window.__bench.click !== null && v && v.frames > 0 && v.drawnRobots().length > 0) { window.__bench.first = performance.now(); return; }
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
        let click = null;
        document.addEventListener('click', () => { if (click === null) click = performance.now(); }, true);
        const tick = () => {
          const v = window.vigilViewer;
          if (click !== null && v && v.frames > 0 && v.drawnRobots().length > 0) { resolve(performance.now() - click); return; }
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

// (d) Frames/s while playing at 16x, from rAF timestamps over `seconds`.
async function playFps(page, seconds) {
  await page.waitForFunction(() => window.vigilViewer.verified !== null, null, { timeout: 60000 });
  await page.evaluate(() => window.vigilViewer.setStep(0));
  await page.selectOption('#speed-select', '16');
  const s0 = await page.evaluate(() => window.vigilViewer.step);
  await page.click('#play-toggle');
  await waitFor(async () => (await page.evaluate(() => window.vigilViewer.step)) !== s0,
    { timeout: 5000, what: 'the viewer to play after #play-toggle' });
  return page.evaluate((seconds) => new Promise((resolve) => {
    const ts = [], steps = [];
    const tick = (t) => {
      ts.push(t);
      steps.push(window.vigilViewer.step);
      if (t - ts[0] < seconds * 1000) requestAnimationFrame(tick);
      else resolve({ ts, steps });
    };
    requestAnimationFrame(tick);
  }), seconds);
}

const svc = await startService({ workers: [{ threads: 1 }, { threads: 1 }], db: args.db, cfg, tag: 'webbench' });
let browser;
try {
  if (args.db) log(`database ${args.db}${fs.existsSync(args.db) ? '' : ' (new)'}`);
  const paper = await doneSweep(svc, 'paper', 87480, '/api/v1/sweeps?preset=paper', undefined, 20);
  const n20 = await doneSweep(svc, n20Spec.name, 1, '/api/v1/sweeps', n20Spec, 5);
  browser = await launchBrowser(cfg);

  const a = [];
  for (let i = 0; i < runs; ++i) {
    a.push(await sweepPageDraw(browser, svc, paper));
  }
  const bq = await tablePages(svc, paper);
  const b = bq.map((x) => x.ms);
  const slowest = bq.reduce((m, x) => (x.ms > m.ms ? x : m));
  const c = [];
  let last;
  for (let i = 0; i < runs; ++i) {
    const r = await firstFrame(browser, svc, n20);
    c.push(r.ms);
    if (last) await last.closeAll();
    last = r.page;
  }
  const d = await playFps(last, playSeconds);
  await last.closeAll();
  const c2 = await firstFrameBareCdp(svc, n20, runs);

  const span = (d.ts[d.ts.length - 1] - d.ts[0]) / 1000;
  const fps = (d.ts.length - 1) / span;
  const gaps = d.ts.slice(1).map((t, i) => t - d.ts[i]);
  const stepsPerS = (d.steps[d.steps.length - 1] - d.steps[0]) / span;
  const fmt = (x) => x.toFixed(1).padStart(8);
  const am = a.map((r) => r.ms);
  console.log(`\nweb_bench: paper sweep ${paper} (87,480 trials; /results ${(a[0].bytes / 1024).toFixed(0)} KiB, request to response end ${median(a.map((r) => r.fetchMs)).toFixed(0)} ms median; points ${a[0].points.join('/')}), Cumberland N = 20 sweep ${n20}\n`);
  console.log('figure                                              budget    median       max   runs');
  console.log(`(a) /results arrived -> both Pareto plots drawn    1000 ms${fmt(median(am))} ms${fmt(Math.max(...am))} ms  ${am.length}`);
  console.log(`(b) trial-table page (GET /trials, sort+filter)      50 ms${fmt(median(b))} ms${fmt(Math.max(...b))} ms  ${b.length}`);
  console.log(`(c) click on row -> first replay frame drawn        300 ms${fmt(median(c))} ms${fmt(Math.max(...c))} ms  ${c.length}`);
  console.log(`(c') the same, in a Chromium over bare CDP          300 ms${fmt(median(c2))} ms${fmt(Math.max(...c2))} ms  ${c2.length}`);
  console.log(`(d) viewer at 16x, N = 20: frames/s                    —  ${fmt(fps)} fps (longest frame ${Math.max(...gaps).toFixed(1)} ms, ${stepsPerS.toFixed(1)} steps/s, ${span.toFixed(1)} s)`);
  const list = (xs) => xs.map((x) => x.toFixed(0)).join(' ');
  console.log(`\n(a) runs: ${list(am)} ms; (b) slowest: ${slowest.ms.toFixed(1)} ms for ${decodeURIComponent(slowest.q)}; (c) runs: ${list(c)} ms; (c') runs: ${list(c2)} ms`);
  console.log(`load average during the run: ${os.loadavg().map((x) => x.toFixed(1)).join(' ')} (2 cores)`);
} finally {
  if (browser) await browser.close().catch(() => {});
  await svc.stop();
  fs.rmSync(svc.dir, { recursive: true, force: true });  // logs, and the database unless --db
}
