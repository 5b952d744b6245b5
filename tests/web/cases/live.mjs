// Case 6: following a running trial live. One trial of 10,000,000 steps
// (Cumberland, N = 30: with N = 12 it ran in 8 s on a loaded machine, while
// the page kept falling behind and watching again, and was over before the
// page had a frame) is running when the viewer opens; the viewer is live
// and its frame count grows. The sweep is then cancelled, so nothing runs on.
import assert from 'node:assert/strict';
import { openPage, screenshot, pageErrorsText , textOf } from '../browser.mjs';
import { waitFor } from '../harness.mjs';

const longSpec = {
  name: 'long', base_seed: 3, repeats: 1,
  maps: [{ map: 'cumberland', n: [30], sources: ['open'] }],
  grid: { k: [15] },
  fixed: { steps: 10000000 },
};

export default (ctx) => {
  ctx.test('6. the viewer follows a running trial live, its frames growing; then the sweep is cancelled', { timeout: 120000 }, async () => {
    const { svc, browser } = ctx;
    const id = (await svc.post('/api/v1/sweeps', longSpec)).sweep.id;
    const page = await openPage(browser, { token: svc.token });
    try {
      const trial = await waitFor(async () => {
        const t = (await svc.get(`/api/v1/sweeps/${id}/trials/0`)).trial;
        if (t.state === 'done') throw new Error('the long trial finished before the viewer opened');
        return t.state !== 'queued' ? t : null;
      }, { timeout: 60000, interval: 100, what: `trial 0 of sweep ${id} to start` });
      assert.ok(trial.worker, `a running trial names its worker: ${JSON.stringify(trial)}`);

      await page.goto(`${svc.base}/#/sweeps/${id}/trials/0`);
      await page.waitForFunction(() => window.vigilViewer?.mode === 'live', null, { timeout: 15000 })
        .catch(async () => { throw new Error(`vigilViewer.mode is not "live": ${await page.evaluate(() => JSON.stringify({ mode: window.vigilViewer?.mode, frames: window.vigilViewer?.frames }))}`); });
      await waitFor(async () => /live/i.test(await textOf(page, '#viewer-status')),
        { timeout: 10000, what: async () => `#viewer-status to say live (it says ${JSON.stringify(await textOf(page, '#viewer-status'))})` });
      const f0 = await waitFor(() => page.evaluate(() => window.vigilViewer.frames), { timeout: 30000, what: 'a first live frame (vigilViewer.frames > 0)' });
      const s0 = await page.evaluate(() => window.vigilViewer.step);
      await waitFor(async () => (await page.evaluate(() => window.vigilViewer.frames)) >= f0 + 20,
        { timeout: 30000, what: async () => `vigilViewer.frames to grow past ${f0 + 20} (it is ${await page.evaluate(() => window.vigilViewer.frames)})` });
      const later = await page.evaluate(() => ({ frames: window.vigilViewer.frames, step: window.vigilViewer.step, robots: window.vigilViewer.drawnRobots().length }));
      assert.ok(later.step > s0, `vigilViewer.step did not advance: ${s0} then ${later.step}`);
      assert.equal(later.robots, 30, 'drawnRobots() of a live N = 30 trial');
      assert.equal((await svc.get(`/api/v1/sweeps/${id}/trials/0`)).trial.state !== 'done', true, 'the trial is still running');
      await screenshot(page, 'viewer-live', { timeout: 10000 });
      assert.equal(pageErrorsText(page), '');
    } finally {
      await page.closeAll();
      const c = await svc.call(`/api/v1/sweeps/${id}:cancel`, { method: 'POST' });
      assert.equal(c.status, 200, `cancel: ${c.text}`);
    }
    const s = await svc.waitSweep(id, ['cancelled'], 10000);
    assert.equal(s.state, 'cancelled');
    // The sweeps page says so too (and shows every sweep of the suite).
    const list = await openPage(browser, { token: svc.token });
    try {
      await list.goto(`${svc.base}/#/sweeps`);
      await waitFor(async () => (await textOf(list, `#sweeps-table tbody tr[data-sweep-id="${id}"] td.state`))?.trim() === 'cancelled',
        { timeout: 15000, what: async () => `td.state of sweep ${id} to say cancelled (it says ${await textOf(list, `#sweeps-table tbody tr[data-sweep-id="${id}"] td.state`)})` });
      assert.equal(await list.locator(`#sweeps-table tbody tr[data-sweep-id="${id}"] button.cancel`).count(), 0, 'a cancelled sweep has no cancel button');
      await screenshot(list, 'sweeps-all');
      assert.equal(pageErrorsText(list), '');
    } finally {
      await list.closeAll();
    }
  });
};
