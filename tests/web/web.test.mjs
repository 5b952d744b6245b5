// vigil's end-to-end browser tests (node --test; CTest's web_browser_tests).
// One real vigild and one real two-thread vigil-worker on loopback, with a
// token, serve web/ to Debian's headless Chromium for the whole file; the
// cases in cases/ drive the page only through the DOM hooks and the
// `window.vigilViewer` object of docs/WEB_CONTRACT.md and check every result
// against the REST API. The demo sweep (252 trials) is run once and shared.
import { before, after, test } from 'node:test';
import fs from 'node:fs';
import { checkDeps, config, startService } from './harness.mjs';

const cfg = config();
checkDeps(cfg);  // fails the file with what to run, never skips
const { launchBrowser, takePageErrors } = await import('./browser.mjs');

// No test may hang: ctest's TIMEOUT is 960 s, this fires first with a reason.
const budget = setTimeout(() => {
  console.error('web.test.mjs: the whole suite took more than 930 s; stopping every process it started');
  process.exit(1);
}, 930000);
budget.unref();

const ctx = { cfg };
console.log(`# screenshots: ${cfg.screenshots}`);

before(async () => {
  try {
    ctx.svc = await startService({ workers: [{ threads: 2 }], cfg });
    console.log(`# vigild at ${ctx.svc.base} (grpc ${ctx.svc.grpcAddress}), logs in ${ctx.svc.dir}`);
    ctx.browser = await launchBrowser(cfg);
  } catch (e) {
    ctx.failed = true;
    throw e;
  }
}, { timeout: 60000 });

after(async () => {
  if (ctx.browser) await ctx.browser.close().catch(() => {});
  if (!ctx.svc) return;
  await ctx.svc.stop();
  // The logs and database stay for a failed run (their folder is printed).
  if (ctx.failed) console.log(`# a case failed; the service's logs:\n${ctx.svc.logs().replace(/^/gm, '# ')}`);
  else fs.rmSync(ctx.svc.dir, { recursive: true, force: true });
});

// node:test's test(), noting a failure for after(). A case also fails on
// any uncaught exception or console error of a page it opened (browser.mjs,
// takePageErrors), whatever it asserted itself.
ctx.test = (name, opts, fn) => test(name, opts, async (t) => {
  try {
    await fn(t);
  } catch (e) {
    ctx.failed = true;
    const errors = takePageErrors();
    if (errors.length) console.log(`# the page's errors in this case:\n${errors.join('\n').replace(/^/gm, '#   ')}`);
    throw e;
  }
  const errors = takePageErrors();
  if (errors.length) {
    ctx.failed = true;
    throw new Error(`the page had ${errors.length} uncaught error(s) or console error(s):\n  ${errors.join('\n  ')}`);
  }
});

// The demo sweep's id once it is done: the one the New sweep page submitted,
// or (when that test failed) one submitted through the API, so the later
// cases still test what they test.
let demo;
ctx.demoSweep = async () => {
  if (!demo) {
    demo = (async () => {
      let id = ctx.demoId;
      if (!id) id = (await ctx.svc.post('/api/v1/sweeps?preset=demo')).sweep.id;
      const s = await ctx.svc.waitSweep(id, ['done', 'failed', 'cancelled'], 150000);
      if (s.state !== 'done') throw new Error(`demo sweep ${id} ended ${s.state}: ${JSON.stringify(s)}`);
      return id;
    })();
  }
  return demo;
};

// A second small finished sweep to compare the demo with (case 8 and the
// compare page's width and axe checks), submitted once.
let other;
ctx.compareSweep = async () => {
  if (!other) {
    other = (async () => {
      const id = (await ctx.svc.post('/api/v1/sweeps', {
        name: 'compare-b', base_seed: 77, repeats: 1,
        maps: [{ map: 'cumberland', n: [6], sources: ['open'] }], grid: { k: [1, 3, 5] }, fixed: { steps: 1000 },
      })).sweep.id;
      await ctx.svc.waitSweep(id, ['done'], 120000);
      return id;
    })();
  }
  return other;
};

// VIGIL_WEB_CASES=a,b runs only those case files (while working on them).
const only = process.env.VIGIL_WEB_CASES ? process.env.VIGIL_WEB_CASES.split(',') : null;
for (const name of ['auth', 'new_sweep', 'sweep_page', 'viewer', 'live', 'first_use', 'table_tools', 'replay_controls', 'page_fit', 'reconnect', 'roles']) {
  if (only && !only.includes(name)) continue;
  const mod = await import(`./cases/${name}.mjs`);
  mod.default(ctx);
}
