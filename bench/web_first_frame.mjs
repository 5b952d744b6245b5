// Where the replay's first frame (bench/web_bench.mjs's (c)) spends its
// time: per run, the click on the Cumberland N = 20 trial's row and, on the
// page's clock (ms after the click), the replay head's request (Resource
// Timing: fetch start, request sent, first byte, last byte), GET trial, the
// page's own User Timing marks (web/pages/viewer.js: vigil:viewer-mounted,
// vigil:map-ready, vigil:first-event, vigil:first-frame), the main thread's
// long tasks (> 50 ms) and the first frame seen drawn by requestAnimationFrame
// polling (what web_bench times). A profiling aid, not a budget: it prints
// one row per run and the medians.
// Usage: node bench/web_first_frame.mjs --db FILE [--runs N] [--trace FILE]
//          [--cpu-profile FILE] [--compare DIR]
//   FILE must hold web_bench's done "bench-cumberland-20" sweep (run
//   bash bench/web_bench.sh --db FILE once); --trace writes a Chromium
//   performance trace of the last run (open it in chrome://tracing or
//   Perfetto), --cpu-profile a V8 CPU profile of it (and prints its top
//   self times). --compare DIR runs a second vigild, DIR/server/vigild with
//   --web-root DIR/web (another build: e.g. a copy of the old one), on a
//   copy of FILE, and alternates the runs between the two in one browser,
//   so that both see the same machine: it prints each one's rows and the
//   ratio of the medians. Environment as bench/web_bench.sh sets it.
import fs from 'node:fs';
import os from 'node:os';
import { parseArgs } from 'node:util';
import { checkDeps, config, startService, median } from '../tests/web/harness.mjs';

const { values: args } = parseArgs({
  options: {
    db: { type: 'string' }, runs: { type: 'string', default: '7' }, trace: { type: 'string' },
    'cpu-profile': { type: 'string' }, compare: { type: 'string' },
  },
});
if (!args.db || !fs.existsSync(args.db)) {
  console.error('web_first_frame: --db FILE (a database web_bench.sh made) is required');
  process.exit(2);
}
const cfg = config();
checkDeps(cfg);
const { launchBrowser, openPage } = await import('../tests/web/browser.mjs');

const variants = [{ name: 'this', svc: await startService({ workers: [], db: args.db, cfg, tag: 'webprof' }) }];
let browser, dbCopy;
try {
  if (args.compare) {
    const dir = args.compare;
    dbCopy = `${os.tmpdir()}/vigil-webprof-compare-${process.pid}.db`;
    fs.copyFileSync(args.db, dbCopy);
    const other = { ...cfg, vigild: `${dir}/server/vigild`, webRoot: `${dir}/web` };
    variants.push({ name: dir, svc: await startService({ workers: [], db: dbCopy, cfg: other, tag: 'webprof-cmp' }) });
  }
  for (const v of variants) {
    const all = (await v.svc.get('/api/v1/sweeps?page_size=1000')).sweeps;
    v.sweep = all.find((s) => s.name === 'bench-cumberland-20' && s.state === 'done');
    if (!v.sweep) throw new Error(`${args.db} holds no done bench-cumberland-20 sweep (run bench/web_bench.sh --db ${args.db})`);
    v.rows = [];
  }
  browser = await launchBrowser(cfg);
  const runs = Number(args.runs);
  for (let i = 0; i < runs * variants.length; ++i) {
    const v = variants[i % variants.length], svc = v.svc, sweep = v.sweep, rows = v.rows;
    const page = await openPage(browser, { token: svc.token });
    await page.goto(`${svc.base}/#/sweeps/${sweep.id}`);
    const row = page.locator('#trial-table tbody tr[data-index="0"]');
    await row.waitFor({ timeout: 30000 });
    // Let the sweep page's idle work (the map prefetch) finish first, as a
    // user's click would come after it.
    await page.waitForFunction(() => performance.getEntriesByType('resource').some((e) => /occupancy\.png/.test(e.name)), null, { timeout: 30000 });
    await page.evaluate(() => new Promise((r) => requestIdleCallback(r, { timeout: 2000 })));
    const last = i >= (runs - 1) * variants.length && v === variants[0];
    const tracing = args.trace && last;
    if (tracing) await browser.startTracing(page, { path: args.trace, screenshots: false });
    const profiling = args['cpu-profile'] && last;
    let cdp;
    if (profiling) {
      cdp = await page.context().newCDPSession(page);
      await cdp.send('Profiler.enable');
      await cdp.send('Profiler.setSamplingInterval', { interval: 100 });
      await cdp.send('Profiler.start');
    }
    await page.evaluate(() => {
      window.__prof = { click: null, first: null, raf: [], long: [] };
      new PerformanceObserver((l) => { for (const e of l.getEntries()) window.__prof.long.push([e.startTime, e.duration]); })
        .observe({ type: 'longtask', buffered: false });
      document.addEventListener('click', () => { if (window.__prof.click === null) window.__prof.click = performance.now(); }, true);
      const tick = (t) => {
        const p = window.__prof, v = window.vigilViewer;
        if (p.click !== null) p.raf.push(t);
        if (p.click !== null && v && v.frames > 0 && v.drawnRobots().length > 0) { p.first = performance.now(); return; }
        requestAnimationFrame(tick);
      };
      requestAnimationFrame(tick);
    });
    await row.click();
    await page.waitForFunction(() => window.__prof.first !== null, null, { timeout: 30000 });
    const r = await page.evaluate(() => {
      const p = window.__prof, c = p.click;
      // The head may start before the click (at the button's press).
      const res = performance.getEntriesByType('resource').filter((e) => e.startTime >= c - 1000);
      const one = (re) => {
        const e = res.find((x) => re.test(new URL(x.name).pathname + new URL(x.name).search));
        return e ? { start: e.startTime - c, sent: e.requestStart - c, first: e.responseStart - c, end: e.responseEnd - c } : null;
      };
      const mark = (n) => { const m = performance.getEntriesByName(n, 'mark').find((x) => x.startTime >= c - 5); return m ? m.startTime - c : null; };
      return {
        total: p.first - c,
        head: one(/\/replay\?to=/), trial: one(/\/trials\/\d+$/),
        mounted: mark('vigil:viewer-mounted'), mapReady: mark('vigil:map-ready'),
        firstEvent: mark('vigil:first-event'), firstFrame: mark('vigil:first-frame'),
        long: p.long.filter((x) => x[0] + x[1] >= c).map((x) => [x[0] - c, x[1]]),
        rafs: p.raf.map((t) => t - c),
      };
    });
    if (tracing) await browser.stopTracing();
    if (profiling) {
      const { profile } = await cdp.send('Profiler.stop');
      fs.writeFileSync(args['cpu-profile'], JSON.stringify(profile));
      // Self time per function, the top 25.
      const dt = new Map();
      profile.samples.forEach((id, k) => dt.set(id, (dt.get(id) || 0) + (profile.timeDeltas[k + 1] || 0)));
      const self = new Map();
      for (const n of profile.nodes) {
        const cf = n.callFrame, key = `${cf.functionName || '(anon)'} ${cf.url.replace(/^.*\/\/[^/]+/, '')}:${cf.lineNumber + 1}`;
        self.set(key, (self.get(key) || 0) + (dt.get(n.id) || 0) / 1000);
      }
      console.log('self time (ms), last run, profile start to first frame and a little after:');
      for (const [k, v] of [...self].sort((a, b) => b[1] - a[1]).slice(0, 25)) console.log(`  ${v.toFixed(1).padStart(7)}  ${k}`);
    }
    rows.push(r);
    await page.closeAll();
  }
  const f = (x) => (x === null || x === undefined ? '     —' : x.toFixed(0).padStart(6));
  for (const { name, rows } of variants) {
    console.log(`\n${name}:`);
    console.log('run  total | head: start  sent first   end | trial first | mounted mapReady 1st-event 1st-frame | long tasks (at+ms)');
    rows.forEach((r, i) => {
      console.log(`${String(i + 1).padStart(3)} ${f(r.total)} | ${f(r.head?.start)}${f(r.head?.sent)}${f(r.head?.first)}${f(r.head?.end)} | ${f(r.trial?.first)} |` +
        ` ${f(r.mounted)}  ${f(r.mapReady)}    ${f(r.firstEvent)}    ${f(r.firstFrame)} | ${r.long.map((x) => `${x[0].toFixed(0)}+${x[1].toFixed(0)}`).join(' ')}`);
    });
    const med = (g) => median(rows.map(g).filter((x) => x !== null && x !== undefined));
    console.log(`med ${f(med((r) => r.total))} | ${f(med((r) => r.head?.start))}${f(med((r) => r.head?.sent))}${f(med((r) => r.head?.first))}${f(med((r) => r.head?.end))} | ${f(med((r) => r.trial?.first))} |` +
      ` ${f(med((r) => r.mounted))}  ${f(med((r) => r.mapReady))}    ${f(med((r) => r.firstEvent))}    ${f(med((r) => r.firstFrame))} |`);
    console.log(`rAF times after the click, last run: ${rows[rows.length - 1].rafs.map((t) => t.toFixed(0)).join(' ')}`);
  }
  if (variants.length > 1) {
    const m = variants.map((v) => median(v.rows.map((r) => r.total)));
    console.log(`\nclick -> first frame, median: this ${m[0].toFixed(0)} ms, ${variants[1].name} ${m[1].toFixed(0)} ms, ratio ${(m[0] / m[1]).toFixed(2)}`);
  }
  console.log(`load average: ${os.loadavg().map((x) => x.toFixed(1)).join(' ')} (2 cores)`);
} finally {
  if (browser) await browser.close().catch(() => {});
  for (const { svc } of variants) {
    await svc.stop();
    fs.rmSync(svc.dir, { recursive: true, force: true });
  }
  if (dbCopy) for (const x of ['', '-wal', '-shm', '.lock']) fs.rmSync(dbCopy + x, { force: true });
}
