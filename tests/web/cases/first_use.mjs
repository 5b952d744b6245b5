// Cases 8 and 9: what a first-time user sees while a sweep runs, each on a
// service of its own, so that the worker runs exactly when the case says.
//   8. A new sweep's page, before any trial is done, says "no finished
//      trials yet" (no error); its figures then say what they are of
//      ("3 of 24 trials analysed · updating") until they cover the whole
//      sweep, and only then the final count. A first worker runs three
//      trials and exits (--max-trials), so a part-way report is certain to
//      be shown; a second one runs the rest.
//   9. A live viewer that falls behind (a small --watch-buffer-bytes and a
//      page slowed down) watches again at the live step and says so in
//      plain words, never vigild's raw message; it says "finished" only
//      once the trial has.
import assert from 'node:assert/strict';
import { openPage, screenshot, pageErrorsText, textOf, numberIn } from '../browser.mjs';
import { waitFor, startService } from '../harness.mjs';

const labelSpec = {
  name: 'first look', base_seed: 11, repeats: 2,
  maps: [{ map: 'office', n: [4], sources: ['corner'] }],
  grid: { k: [1, 2], algorithm: ['pso', 'hcpso', 'ecoli'], comm_range: [4, 'global'], pm: [true] },
  fixed: { steps: 1500 },
};

// One long trial (Cumberland, N = 12): watched, it runs at the pace vigild
// takes its frames, seconds of them.
const lagSpec = {
  name: 'long live', base_seed: 5, repeats: 1,
  maps: [{ map: 'cumberland', n: [12], sources: ['open'] }],
  grid: { k: [6], algorithm: ['pso'], comm_range: ['global'], pm: [true] },
  fixed: { steps: 300000 },
};
const LAG_CPU = 8;

// The figures' label, parsed: {n, of, updating, text}.
function parseNote(text) {
  const t = (text || '').trim();
  const m = t.replace(/,(?=\d{3}\b)/g, '').match(/^(\d+)(?: of (\d+))? trials analysed/);
  return {
    text: t,
    none: /^no finished trials/.test(t),
    n: m ? Number(m[1]) : null,
    of: m && m[2] ? Number(m[2]) : null,
    updating: /· updating/.test(t),
  };
}

export default (ctx) => {
  ctx.test('8. a new sweep says "no finished trials yet"; its figures say "N of TOTAL · updating" until final', { timeout: 120000 }, async () => {
    const svc = await startService({ workers: [], cfg: ctx.cfg, tag: 'labels' });
    let watching = false;
    const page = await openPage(ctx.browser, { token: svc.token });
    try {
      const sweep = (await svc.post('/api/v1/sweeps', labelSpec)).sweep;
      const total = sweep.total;
      assert.ok(total >= 12, `the spec makes ${total} trials`);
      const results = await svc.get(`/api/v1/sweeps/${sweep.id}/results`);
      assert.deepEqual(results, { trials: 0, report: null }, 'GET /results of a sweep with no finished trial');

      await page.goto(`${svc.base}/#/sweeps/${sweep.id}`);
      await waitFor(async () => parseNote(await textOf(page, '#results-note')).none,
        { timeout: 15000, what: async () => `#results-note to say "no finished trials yet" (it says ${JSON.stringify(await textOf(page, '#results-note'))})` });
      const empty = parseNote(await textOf(page, '#results-note'));
      assert.match(empty.text, new RegExp(`^no finished trials yet \\(0 of ${total}\\) · updating$`));
      assert.equal(await page.locator('#results-error').isVisible(), false,
        `#results-error shows: ${await textOf(page, '#results-error')}`);
      await screenshot(page, 'sweep-no-trials-yet');

      // Every label the page shows from here on is recorded; one without
      // "updating" must be the whole sweep's.
      const seen = [];
      watching = true;
      const watcher = (async () => {
        while (watching) {
          const note = parseNote(await textOf(page, '#results-note').catch(() => ''));
          if (!seen.length || seen[seen.length - 1].text !== note.text) seen.push(note);
          await new Promise((r) => setTimeout(r, 50));
        }
      })();

      // A worker does three trials, then exits: the sweep is part-way.
      const w = await svc.startWorker({ threads: 1, args: ['--max-trials', '3', '--batch', '1'] });
      await waitFor(() => w.exited, { timeout: 60000, what: 'the first worker to exit after its 3 trials' });
      const part = (await svc.sweep(sweep.id)).done;
      assert.equal(part, 3, `done after a worker of --max-trials 3: ${part} of ${total}`);
      const partial = await waitFor(async () => {
        const note = parseNote(await textOf(page, '#results-note'));
        return note.n !== null && note.n >= 3 ? note : null;
      }, { timeout: 20000, what: async () => `#results-note to count the done trials (it says ${JSON.stringify(await textOf(page, '#results-note'))})` });
      assert.equal(partial.of, total, `a part-way label names the sweep's total: ${partial.text}`);
      assert.ok(partial.updating, `a part-way label says "updating": ${partial.text}`);
      await screenshot(page, 'sweep-results-updating');

      await svc.startWorker({ threads: 2 });
      await svc.waitSweep(sweep.id, ['done'], 90000);
      const final = await waitFor(async () => {
        const note = parseNote(await textOf(page, '#results-note'));
        return note.n === total && !note.updating ? note : null;
      }, { timeout: 30000, what: async () => `#results-note to say "${total} trials analysed" (it says ${JSON.stringify(await textOf(page, '#results-note'))})` });
      watching = false;
      await watcher;
      assert.match(final.text, new RegExp(`^${total} trials analysed( · [\\d,]+ bootstrap resamples)?$`));
      assert.equal(await page.getAttribute('#results-note', 'data-final'), 'true');
      for (const note of seen) {
        if (note.updating) {
          assert.ok(note.none || note.of === total, `an updating label names the total: ${note.text}`);
        } else {
          assert.equal(note.n, total, `a label without "updating" is not the whole sweep's: ${note.text} (labels: ${seen.map((s) => s.text).join(' | ')})`);
        }
      }
      assert.ok(seen.some((s) => s.n !== null && s.n < total && s.updating), `no part-way label was seen: ${seen.map((s) => s.text).join(' | ')}`);
      await screenshot(page, 'sweep-results-final');
      assert.equal(pageErrorsText(page), '');
    } finally {
      watching = false;
      await page.closeAll();
      await svc.stop();
    }
  });

  ctx.test('9. a live viewer that falls behind jumps to the live step and says so; "finished" only when the trial is', { timeout: 150000 }, async () => {
    // 64 KiB of frames (vigild's least): a page slowed down falls that far
    // behind within a second or two of frames.
    const svc = await startService({ workers: [], cfg: ctx.cfg, tag: 'lag', serverArgs: ['--watch-buffer-bytes', '65536'] });
    const page = await openPage(ctx.browser, { token: svc.token });
    // The page looks whether the trial has ended before it watches again;
    // if it ends in between, the new watch is refused 409 (and Chromium
    // logs the resource): expected then, and only then (asserted below).
    const expected409 = /status of 409 \(Conflict\) @ .*\/trials\/0\/telemetry$/;
    page.expectConsoleError(expected409);
    try {
      const sweep = (await svc.post('/api/v1/sweeps', lagSpec)).sweep;
      const base = `/api/v1/sweeps/${sweep.id}/trials/0`;
      await page.goto(`${svc.base}/#${base.replace('/api/v1', '')}`);
      await page.waitForFunction(() => window.vigilViewer?.mode === 'live', null, { timeout: 15000 });
      // The page's scripts run LAG_CPU times slower: it reads the stream
      // slower than the worker makes frames.
      const cdp = await page.context().newCDPSession(page);
      await cdp.send('Emulation.setCPUThrottlingRate', { rate: LAG_CPU });
      await svc.startWorker({ threads: 1 });

      const status = () => textOf(page, '#viewer-status');
      const state = async () => (await svc.get(base)).trial.state;
      const viewer = () => page.evaluate(() => ({ jumps: window.vigilViewer.jumps, step: window.vigilViewer.step, frames: window.vigilViewer.frames }));
      // "finished" is never said of a trial that is still running, unless
      // its last step is on screen (the store may not have it yet).
      const checkFinished = async () => {
        if (!/finished/.test(await status())) return false;
        const [st, v] = [await state(), await viewer()];
        assert.ok(st === 'done' || v.step === lagSpec.fixed.steps,
          `#viewer-status says ${JSON.stringify(await status())} of a trial that is ${st}, at step ${v.step}`);
        return true;
      };

      await waitFor(async () => {
        assert.equal(await checkFinished(), false, 'the trial finished before the viewer fell behind');
        return (await viewer()).jumps >= 1;
      }, { timeout: 60000, interval: 100, what: async () => `vigilViewer.jumps >= 1 (viewer: ${JSON.stringify(await viewer())}, status ${JSON.stringify(await status())}, notice ${JSON.stringify(await textOf(page, '#viewer-notice'))})` });
      const notice = await textOf(page, '#viewer-notice');
      assert.match(notice, /^Fell behind; jumped to the live step [\d,]+/, '#viewer-notice');
      const jumpedTo = numberIn(notice.replace(/^[^\d]*/, ''));
      assert.ok(jumpedTo > 1, `the live step jumped to: ${notice}`);
      assert.equal(await page.locator('#viewer-error').isVisible(), false, `#viewer-error: ${await textOf(page, '#viewer-error')}`);
      assert.doesNotMatch(await page.evaluate(() => document.body.textContent), /watch-buffer-bytes|RESOURCE_EXHAUSTED/);
      // Still following: frames after the jump.
      await waitFor(async () => (await viewer()).step > jumpedTo, { timeout: 30000, what: async () => `frames after step ${jumpedTo} (viewer: ${JSON.stringify(await viewer())})` });
      await cdp.send('Emulation.setCPUThrottlingRate', { rate: 1 });
      await screenshot(page, 'viewer-fell-behind', { timeout: 10000 });

      await waitFor(checkFinished, { timeout: 90000, interval: 100, what: async () => `#viewer-status to say finished (it says ${JSON.stringify(await status())}; trial ${await state()})` });
      const end = await viewer();
      if (end.step !== lagSpec.fixed.steps) {
        assert.match(await textOf(page, '#viewer-notice'), new RegExp(`finished at step ${lagSpec.fixed.steps.toLocaleString('en-US')}; this live view stopped at step`));
      }
      assert.equal(await page.locator('#viewer-error').isVisible(), false, `#viewer-error: ${await textOf(page, '#viewer-error')}`);
      await screenshot(page, 'viewer-live-finished', { timeout: 10000 });
      if (page.consoleErrors.some((e) => expected409.test(e))) {
        assert.equal(await state(), 'done', 'a 409 for a watch of a trial that has not finished');
      }
      // The state shown is the trial's, not the one it had when the page
      // opened (the last frame may come before the result is stored: the
      // page reads the trial again until it has ended).
      await waitFor(async () => /statedone/.test(await textOf(page, '.kv')),
        { timeout: 30000, interval: 100, what: async () => `the viewer's details to say state done (they say ${JSON.stringify(await textOf(page, '.kv'))})` });
      assert.equal(pageErrorsText(page), '');
    } finally {
      await page.closeAll();
      await svc.stop();
    }
  });
};
