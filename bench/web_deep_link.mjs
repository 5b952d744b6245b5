// Where the sweep page's deep link (bench/web_bench.mjs's (a)) spends its
// time: per run, on the page's clock (ms from the navigation's start), each
// REST request (Resource Timing: start, first byte, end), when each section
// is first seen drawn (rAF polling: the Pareto plots, the success charts,
// the statistics tables, the trial table) and the main thread's long tasks.
// A profiling aid, not a budget: it prints the medians and one run in full.
// Usage: node bench/web_deep_link.mjs --db FILE [--runs N] [--list]
//          [--trace FILE] [--cpu-profile FILE] [--compare WEB_ROOT]
//   FILE holds web_bench's done "paper" sweep; --list times the path
//   through the sweeps list (a') instead; --trace writes a Chromium
//   performance trace of the last run (FILE.compare.json: --compare's) and
//   prints the main thread's CPU time in it, --cpu-profile a V8 CPU
//   profile of that run. --compare WEB_ROOT serves another page (e.g. an
//   older checkout's web/) from a second vigild on a copy of FILE and
//   alternates the runs between the two in one browser, so that both see
//   the same machine.
//   Environment as bench/web_bench.sh sets it.
import fs from 'node:fs';
import os from 'node:os';
import { parseArgs } from 'node:util';
import { checkDeps, config, startService, median } from '../tests/web/harness.mjs';

const { values: args } = parseArgs({
  options: { db: { type: 'string' }, runs: { type: 'string', default: '5' }, list: { type: 'boolean' }, trace: { type: 'string' }, 'cpu-profile': { type: 'string' }, compare: { type: 'string' } },
});
if (!args.db || !fs.existsSync(args.db)) {
  console.error('web_deep_link: --db FILE (a database web_bench.sh made) is required');
  process.exit(2);
}
const cfg = config();
checkDeps(cfg);
const { launchBrowser, openPage } = await import('../tests/web/browser.mjs');

// In the page: resolves with the first time each section was seen drawn.
const SECTIONS = `new Promise((resolve, reject) => {
  const t0 = performance.now(), at = {};
  const q = (s) => document.querySelector(s);
  const rows = (s) => document.querySelectorAll(s + ' tbody tr').length;
  const checks = {
    pareto: () => q('#pareto-pm-true') && Number(q('#pareto-pm-true').dataset.points) > 0 && Number(q('#pareto-pm-false').dataset.points) > 0,
    success: () => document.querySelectorAll('#success-chart canvas').length >= 2,
    mw: () => rows('#mann-whitney-table') > 0,
    fisher: () => rows('#fisher-table') > 0,
    trials: () => q('#trial-table tbody tr[data-index]') !== null,
  };
  const tick = () => {
    for (const [k, f] of Object.entries(checks)) if (!(k in at) && f()) at[k] = performance.now();
    if (Object.keys(at).length === Object.keys(checks).length) resolve(at);
    else if (performance.now() - t0 > 180000) reject(new Error('not drawn in 180 s'));
    else requestAnimationFrame(tick);
  };
  tick();
})`;

// A trace's CPU time (thread time, not wall: robust to the machine's load)
// of the page's renderer main thread from its navigation on: the total of
// its top-level tasks and the largest kinds of work by self time.
function mainThreadCpu(ev) {
  const nav = ev.find((e) => e.name === 'navigationStart');
  const names = new Map(ev.filter((e) => e.name === 'thread_name').map((e) => [`${e.pid}:${e.tid}`, e.args.name]));
  const main = [...names].find(([k, n]) => n === 'CrRendererMain' && k.startsWith(`${nav.pid}:`))[0];
  const xs = ev.filter((e) => `${e.pid}:${e.tid}` === main && e.ph === 'X' && e.tdur !== undefined && e.ts >= nav.ts)
    .sort((a, b) => a.ts - b.ts || b.dur - a.dur);
  const self = new Map(), stack = [];
  let total = 0;
  for (const e of xs) {
    while (stack.length && stack[stack.length - 1].end <= e.ts) stack.pop();
    if (stack.length) stack[stack.length - 1].rec.self -= e.tdur; else total += e.tdur;
    const rec = { self: e.tdur };
    stack.push({ end: e.ts + e.dur, rec });
    if (!self.has(e.name)) self.set(e.name, []);
    self.get(e.name).push(rec);
  }
  const top = [...self].map(([n, rs]) => [n, rs.reduce((a, r) => a + r.self, 0) / 1000]).sort((a, b) => b[1] - a[1]).slice(0, 6)
    .map(([n, ms]) => `${n} ${ms.toFixed(0)}`).join(', ');
  return { total: total / 1000, top };
}

const variants = [{ name: cfg.webRoot, svc: await startService({ workers: [], db: args.db, cfg, tag: 'webdeep' }) }];
let browser, dbCopy;
try {
  if (args.compare) {
    dbCopy = `${os.tmpdir()}/vigil-webdeep-compare-${process.pid}.db`;
    fs.copyFileSync(args.db, dbCopy);
    variants.push({ name: args.compare, svc: await startService({ workers: [], db: dbCopy, cfg: { ...cfg, webRoot: args.compare }, tag: 'webdeep-cmp' }) });
  }
  for (const v of variants) {
    const all = (await v.svc.get('/api/v1/sweeps?page_size=1000')).sweeps;
    v.paper = all.find((s) => s.name === 'paper' && s.state === 'done');
    if (!v.paper) throw new Error(`${args.db} holds no done paper sweep`);
    v.out = [];
  }
  browser = await launchBrowser(cfg);
  const runs = Number(args.runs);
  for (let i = 0; i < (runs + 1) * variants.length; ++i) {   // each variant's first run warms its vigild
    const v = variants[i % variants.length], svc = v.svc, paper = v.paper;
    const page = await openPage(browser, { token: svc.token });
    const cdp = await page.context().newCDPSession(page);
    const lastRun = i >= runs * variants.length;
    const tracing = args.trace && lastRun;
    const traceFile = v === variants[0] ? args.trace : `${args.trace}.compare.json`;
    const profiling = args['cpu-profile'] && lastRun && v === variants[0];
    if (profiling) { await cdp.send('Profiler.enable'); await cdp.send('Profiler.setSamplingInterval', { interval: 100 }); await cdp.send('Profiler.start'); }
    if (tracing) await browser.startTracing(page, { path: traceFile, screenshots: false });
    await page.addInitScript(() => {
      window.__long = [];
      new PerformanceObserver((l) => { for (const e of l.getEntries()) window.__long.push([e.startTime, e.duration]); })
        .observe({ type: 'longtask', buffered: true });
    });
    let origin = 0;
    if (args.list) {
      await page.goto(`${svc.base}/#/sweeps`);
      const link = page.locator(`#sweeps-table tr[data-sweep-id="${paper.id}"] td.name a`);
      await link.waitFor({ timeout: 30000 });
      await page.evaluate(() => { window.__click = null; document.addEventListener('click', () => { if (window.__click === null) window.__click = performance.now(); }, true); });
      await link.click();
    } else {
      await page.goto(`${svc.base}/#/sweeps/${paper.id}`);
    }
    const at = await page.evaluate(SECTIONS);
    if (args.list) origin = await page.evaluate(() => window.__click);
    const res = await page.evaluate(() => performance.getEntriesByType('resource').map((e) => ({
      name: e.name.replace(location.origin, ''), start: e.startTime, ttfb: e.responseStart, end: e.responseEnd, size: e.encodedBodySize })));
    const marks = await page.evaluate(() => performance.getEntriesByType('mark').map((m) => [m.name, m.startTime])
      .concat(performance.getEntriesByType('paint').map((m) => [m.name, m.startTime])));
    const long = await page.evaluate(() => window.__long);
    if (tracing) {
      await browser.stopTracing();
      v.cpu = mainThreadCpu(JSON.parse(fs.readFileSync(traceFile, 'utf8')).traceEvents);
    }
    if (profiling) fs.writeFileSync(args['cpu-profile'], JSON.stringify((await cdp.send('Profiler.stop')).profile));
    await cdp.detach();
    await page.closeAll();
    if (i < variants.length) continue;
    const rel = (x) => x - origin;
    v.out.push({ at: Object.fromEntries(Object.entries(at).map(([k, v]) => [k, rel(v)])), res, marks, long, origin });
  }
  for (const v of variants) {
    const out = v.out;
    const keys = Object.keys(out[0].at);
    console.log(`\n${v.name}: sections drawn (median of ${runs}, ms from ${args.list ? 'the click' : 'navigation start'}):`);
    for (const k of keys) console.log(`  ${k.padEnd(8)} ${median(out.map((o) => o.at[k])).toFixed(0).padStart(6)}   runs ${out.map((o) => o.at[k].toFixed(0)).join(' ')}`);
    console.log(`  all      ${median(out.map((o) => Math.max(...Object.values(o.at)))).toFixed(0).padStart(6)}   runs ${out.map((o) => Math.max(...Object.values(o.at)).toFixed(0)).join(' ')}`);
    const last = out[out.length - 1];
    console.log(`last run: requests after the start (start / first byte / end, ms; bytes)`);
    for (const r of last.res) {
      if (r.end < last.origin) continue;
      console.log(`  ${(r.start - last.origin).toFixed(0).padStart(6)} ${(r.ttfb - last.origin).toFixed(0).padStart(6)} ${(r.end - last.origin).toFixed(0).padStart(6)} ${String(r.size).padStart(8)}  ${r.name.slice(0, 110)}`);
    }
    console.log(`marks: ${last.marks.map(([n, t]) => `${n} ${(t - last.origin).toFixed(0)}`).join(', ')}`);
    console.log(`long tasks (start+duration ms): ${last.long.map(([s, d]) => `${(s - last.origin).toFixed(0)}+${d.toFixed(0)}`).join(' ')}`);
    if (v.cpu) console.log(`traced run: the renderer's main thread used ${v.cpu.total.toFixed(0)} ms of CPU from the navigation on (${v.cpu.top})`);
  }
  console.log(`load average: ${os.loadavg().map((x) => x.toFixed(1)).join(' ')}`);
} finally {
  if (browser) await browser.close().catch(() => {});
  for (const v of variants) {
    await v.svc.stop();
    fs.rmSync(v.svc.dir, { recursive: true, force: true });
  }
  if (dbCopy) for (const f of [dbCopy, `${dbCopy}-wal`, `${dbCopy}-shm`, `${dbCopy}.lock`]) fs.rmSync(f, { force: true });
}
