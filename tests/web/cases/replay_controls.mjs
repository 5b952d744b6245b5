// Case 9: the viewer's playback controls on a done demo trial: the speeds
// up to 256x, the keys (Space, , . and the arrows, + and −, Home and End),
// "play in N s" over a step range (its speed is the range over N, and it
// stops at the range's end) and the loop over that range.
import assert from 'node:assert/strict';
import { openPage, screenshot, pageErrorsText, textOf } from '../browser.mjs';
import { waitFor } from '../harness.mjs';

const viewer = (page, expr) => page.evaluate(`window.vigilViewer && window.vigilViewer.${expr}`);

export default (ctx) => {
  ctx.test('9. replay: speeds to 256x, frame steps and play/pause by keyboard, play a step range in N s, loop it', { timeout: 200000 }, async () => {
    const { svc, browser } = ctx;
    const id = await ctx.demoSweep();
    const page = await openPage(browser, { token: svc.token });
    try {
      await page.goto(`${svc.base}/#/sweeps/${id}/trials/0`);
      // != null: undefined too, while the viewer's modules still load.
      await waitFor(async () => (await viewer(page, 'verified')) != null, { timeout: 60000, what: 'the replay to end (verified set)' });
      const speeds = await page.$$eval('#speed-select option:not([hidden])', (os) => os.map((o) => o.value));
      assert.deepEqual(speeds, ['0.25', '0.5', '1', '2', '4', '8', '16', '32', '64', '128', '256']);
      assert.match(await textOf(page, '#viewer-keys'), /Space play\/pause/);

      // Keys act on the page (focus on the body, not a control).
      await page.evaluate(() => window.vigilViewer.setStep(0));
      await page.locator('#map-canvas').click();
      const s0 = await viewer(page, 'step');
      await page.keyboard.press('.');
      const s1 = await viewer(page, 'step');
      assert.ok(s1 > s0, `. moves one frame forward (${s0} -> ${s1})`);
      await page.keyboard.press('ArrowRight');
      const s2 = await viewer(page, 'step');
      assert.ok(s2 > s1, `→ moves one frame forward (${s1} -> ${s2})`);
      await page.keyboard.press(',');
      assert.equal(await viewer(page, 'step'), s1, ', moves one frame back');
      await page.keyboard.press('ArrowLeft');
      assert.equal(await viewer(page, 'step'), s0, '← moves one frame back');
      await page.keyboard.press('End');
      const last = await viewer(page, 'step');
      assert.ok(last > s2, 'End goes to the last frame');
      await page.keyboard.press('Home');
      assert.equal(await viewer(page, 'step'), s0, 'Home goes to the first frame');
      // With the focus on a button (just clicked) the keys still step.
      await page.click('#step-forward');
      assert.equal(await viewer(page, 'step'), s1);
      await page.keyboard.press('.');
      assert.equal(await viewer(page, 'step'), s2, '. on a focused button');
      await page.keyboard.press('Home');

      // + and − walk the speeds; Space plays and pauses.
      await page.selectOption('#speed-select', '128');
      await page.locator('#map-canvas').click();
      await page.keyboard.press('+');
      assert.equal(await viewer(page, 'speed'), 256);
      assert.equal(await page.inputValue('#speed-select'), '256');
      await page.keyboard.press('+');
      assert.equal(await viewer(page, 'speed'), 256, 'the top speed stays');
      await page.keyboard.press('-');
      assert.equal(await viewer(page, 'speed'), 128);
      await page.keyboard.press(' ');
      assert.equal(await viewer(page, 'playing'), true, 'Space plays');
      await waitFor(async () => (await viewer(page, 'step')) > s0 + 50, { timeout: 10000, what: 'playback at 128x to move' });
      await page.keyboard.press(' ');
      assert.equal(await viewer(page, 'playing'), false, 'Space pauses');

      // Play steps 100..400 in 2 s: 150 steps/s, stopping at step 400.
      await page.fill('#range-from', '100');
      await page.fill('#range-to', '400');
      await page.fill('#play-in-seconds', '2');
      await page.click('#play-in');
      assert.equal(await viewer(page, 'speed'), 150);
      assert.equal(await page.inputValue('#speed-select'), 'custom');
      assert.equal((await textOf(page, '#speed-select option[value="custom"]')).trim(), '150×');
      await waitFor(async () => (await viewer(page, 'playing')) === false, { timeout: 20000, what: 'the range to end' });
      const end = await viewer(page, 'step');
      assert.ok(end <= 400 && end > 300, `stopped at the range's end (step ${end})`);

      // Loop: past 400 the position starts again at 100.
      await page.check('#loop-toggle');
      await page.locator('#map-canvas').click();
      await page.keyboard.press(' ');
      const seen = await page.evaluate(() => new Promise((resolve) => {
        const steps = [];
        const t0 = performance.now();
        const tick = () => {
          steps.push(window.vigilViewer.step);
          if (performance.now() - t0 < 20000 && !(steps.length > 2 && steps[steps.length - 1] < steps[steps.length - 2])) requestAnimationFrame(tick);
          else resolve(steps);
        };
        requestAnimationFrame(tick);
      }));
      const drop = seen.findIndex((s, i) => i > 0 && s < seen[i - 1]);
      assert.ok(drop > 0, `the loop starts the range again (steps seen: ${seen.slice(-10).join(' ')})`);
      assert.ok(seen[drop] >= 100 && seen[drop] < 150 && seen[drop - 1] > 350, `from near 400 back to near 100: ${seen[drop - 1]} -> ${seen[drop]}`);
      assert.ok(seen.every((s) => s >= 100 && s <= 400), 'the loop stays in the range');
      await screenshot(page, 'viewer-range-loop');
      await page.keyboard.press(' ');
      assert.equal(pageErrorsText(page), '');
    } finally {
      await page.closeAll();
    }
  });
};
