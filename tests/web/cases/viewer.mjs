// Case 5: the trial viewer replays a done trial. The test reads the same
// replay stream itself (SSE over fetch with the token); at a few steps the
// robots the page says it drew are that frame's robots at worldToCanvas of
// their positions, and the canvas really has each robot's colour there.
// A deep link with ?step= opens the viewer at that step.
import assert from 'node:assert/strict';
import { openPage, screenshot, pageErrorsText, hashOf, textOf } from '../browser.mjs';
import { waitFor } from '../harness.mjs';

// In the page: go to step t, let it paint, and read what was drawn, where
// worldToCanvas puts the test's own positions, and the canvas pixels there.
function readStep(page, t, robots) {
  return page.evaluate(async ({ t, robots }) => {
    const v = window.vigilViewer;
    v.setStep(t);
    await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
    const canvas = document.querySelector('#map-canvas');
    const g = canvas.getContext('2d');
    const probe = document.createElement('canvas');
    probe.width = probe.height = 1;
    const pg = probe.getContext('2d', { willReadFrequently: true });
    const rgba = (css) => {
      pg.clearRect(0, 0, 1, 1);
      pg.fillStyle = '#000';
      pg.fillStyle = css;
      pg.fillRect(0, 0, 1, 1);
      return Array.from(pg.getImageData(0, 0, 1, 1).data);
    };
    const drawn = v.drawnRobots().map((r) => {
      const x0 = Math.round(r.px), y0 = Math.round(r.py);
      return { ...r, rgba: rgba(r.color), patch: g ? Array.from(g.getImageData(x0 - 2, y0 - 2, 5, 5).data) : null };
    });
    return {
      step: v.step,
      drawn,
      expected: robots.map((r) => ({ id: r.id, at: v.worldToCanvas(r.x, r.y) })),
      frame: v.frameAt(t),
      timeline: document.querySelector('#timeline')?.value,
      label: document.querySelector('#step-label')?.textContent || '',
      size: [canvas.width, canvas.height],
      context2d: !!g,
    };
  }, { t, robots });
}

const close = (a, b, tol) => Math.abs(a - b) <= tol;
const sameColour = (p, c) => [0, 1, 2].every((i) => Math.abs(p[i] - c[i]) <= 10) && p[3] === 255;

// Robots are filled discs drawn last, so the pixel at each drawn centre is
// that robot's colour — or, where two robots overlap, the colour of one drawn
// within a disc of it. Returns the robots for which neither holds.
function paintMisses(drawn) {
  const misses = [];
  for (const r of drawn) {
    const at = r.patch.slice(12 * 4, 13 * 4);  // the centre of the 5x5 patch
    if (sameColour(at, r.rgba)) continue;
    const covered = drawn.some((o) => o.id !== r.id && Math.hypot(o.px - r.px, o.py - r.py) < 12 && sameColour(at, o.rgba));
    if (!covered) misses.push(`robot ${r.id} (${r.color} = ${r.rgba}) at (${r.px.toFixed(1)}, ${r.py.toFixed(1)}): the canvas has ${at}`);
  }
  return misses;
}

export default (ctx) => {
  ctx.test('5. replaying a trial draws each step\'s robots where the replay stream puts them; ?step= deep-links', { timeout: 200000 }, async () => {
    const { svc, browser } = ctx;
    const id = await ctx.demoSweep();
    // A trial on the table's first page where the source is found.
    const pick = await svc.get(`/api/v1/sweeps/${id}/trials?page_size=1&filter=${encodeURIComponent('found=true;index<50')}`);
    const index = pick.trials.length ? pick.trials[0].index : 0;
    const stream = svc.sse(`/api/v1/sweeps/${id}/trials/${index}/replay`, { timeout: 120000 });

    const page = await openPage(browser, { token: svc.token });
    try {
      await page.goto(`${svc.base}/#/sweeps/${id}`);
      const row = page.locator(`#trial-table tbody tr[data-index="${index}"]`);
      await row.waitFor({ timeout: 15000 });
      await row.click();
      await waitFor(async () => (await hashOf(page)).startsWith(`#/sweeps/${id}/trials/${index}`),
        { timeout: 10000, what: async () => `#/sweeps/${id}/trials/${index} after clicking its row (hash: ${await hashOf(page)})` });
      await page.locator('#map-canvas').waitFor();
      await page.waitForFunction(() => window.vigilViewer && window.vigilViewer.verified !== null, null, { timeout: 90000 })
        .catch(async () => { throw new Error(`vigilViewer.verified still null after 90 s: ${await page.evaluate(() => JSON.stringify(window.vigilViewer ?? 'no window.vigilViewer'))}; #viewer-status: ${await textOf(page, '#viewer-status')}`); });
      const events = await stream;
      const frames = events.filter((e) => e.event === 'frame').map((e) => e.data);
      const outcome = events.find((e) => e.event === 'outcome')?.data;
      assert.ok(frames.length > 0 && outcome, `the replay stream had ${frames.length} frames and ${outcome ? 'an' : 'no'} outcome`);
      assert.equal(outcome.match, true, `the API's replay does not match the stored result: ${JSON.stringify(outcome)}`);
      assert.equal(await page.evaluate(() => window.vigilViewer.verified), true, 'vigilViewer.verified');
      assert.equal(await page.evaluate(() => window.vigilViewer.mode), 'replay');
      assert.match(await page.textContent('#viewer-status'), /verified/);
      assert.ok(!(await page.locator('#viewer-error').isVisible()), `#viewer-error is showing: ${await page.textContent('#viewer-error')}`);
      assert.equal(await page.evaluate(() => window.vigilViewer.frames), frames.length, 'vigilViewer.frames = the stream\'s frames');

      const byStep = new Map(frames.map((f) => [f.step, f]));
      const first = frames[0].step, last = frames[frames.length - 1].step;
      const steps = [...new Set([first, byStep.has(600) ? 600 : frames[frames.length >> 1].step, last])];
      for (const t of steps) {
        const frame = byStep.get(t);
        let got = await readStep(page, t, frame.robots);
        if (got.step !== t) {
          // It is playing on by itself: pause it and look again.
          await page.click('#play-toggle');
          got = await readStep(page, t, frame.robots);
        }
        assert.equal(got.step, t, `vigilViewer.step after setStep(${t})`);
        assert.equal(String(got.timeline), String(t), `#timeline value at step ${t}`);
        assert.ok(got.label.includes(String(t)), `#step-label ${JSON.stringify(got.label)} at step ${t}`);
        assert.ok(got.context2d, '#map-canvas has no 2d context');
        assert.deepEqual(got.frame?.robots?.map((r) => [r.id, r.x, r.y]), frame.robots.map((r) => [r.id, r.x, r.y]), `frameAt(${t}) differs from the stream's frame`);
        assert.equal(got.drawn.length, frame.robots.length, `drawnRobots() at step ${t}: ${got.drawn.length} robots, the frame has ${frame.robots.length}`);
        for (const r of frame.robots) {
          const d = got.drawn.find((x) => x.id === r.id);
          assert.ok(d, `robot ${r.id} not drawn at step ${t}`);
          assert.ok(close(d.x, r.x, 1e-9) && close(d.y, r.y, 1e-9), `robot ${r.id} drawn at world (${d.x}, ${d.y}), the stream says (${r.x}, ${r.y}) at step ${t}`);
          const [ex, ey] = got.expected.find((e) => e.id === r.id).at;
          assert.ok(close(d.px, ex, 0.5) && close(d.py, ey, 0.5), `robot ${r.id} drawn at (${d.px}, ${d.py}), worldToCanvas says (${ex}, ${ey}) at step ${t}`);
          assert.ok(ex >= 0 && ey >= 0 && ex < got.size[0] && ey < got.size[1], `worldToCanvas(${r.x}, ${r.y}) = (${ex}, ${ey}) is off the ${got.size} canvas`);
        }
        assert.deepEqual(paintMisses(got.drawn), [], `robots not painted in their colour on #map-canvas at step ${t}`);
        if (t === steps[1]) await screenshot(page, 'viewer');
      }
      // Leaving a trial opened from the table (the row's click had started
      // its replay, which the viewer took over) unmounts the viewer without
      // an uncaught error: back to the sweep through the crumbs.
      await page.click(`.crumbs a[href="#/sweeps/${id}"]`);
      await waitFor(async () => (await hashOf(page)) === `#/sweeps/${id}` && await page.locator('#sweep-title').count() > 0,
        { timeout: 10000, what: async () => `the sweep page after leaving the viewer (hash: ${await hashOf(page)})` });
      assert.equal(await page.evaluate(() => window.vigilViewer === undefined), true, 'the viewer\'s hooks outlive it');
      assert.equal(pageErrorsText(page), '');
    } finally {
      await page.closeAll();
    }

    // Deep link straight to step 600.
    const deep = await openPage(browser, { token: svc.token });
    try {
      await deep.goto(`${svc.base}/#/sweeps/${id}/trials/${index}?step=600`);
      await deep.waitForFunction(() => window.vigilViewer?.step === 600, null, { timeout: 90000 })
        .catch(async () => { throw new Error(`vigilViewer.step is not 600 after opening ?step=600: ${await deep.evaluate(() => JSON.stringify({ step: window.vigilViewer?.step, frames: window.vigilViewer?.frames }))}`); });
      assert.equal(await deep.inputValue('#timeline'), '600');
      await screenshot(deep, 'viewer-deep-link');
      assert.equal(pageErrorsText(deep), '');
    } finally {
      await deep.closeAll();
    }
  });
};
