// Case 1: the token dialog. A wrong token is refused with the server's
// "unauthenticated" in #auth-error (and nothing is kept); the right one
// loads the sweeps page, which really lists the service's sweeps and workers.
import assert from 'node:assert/strict';
import { openPage, screenshot, pageErrorsText , textOf } from '../browser.mjs';
import { waitFor } from '../harness.mjs';

// The one console error a 401 may cause: Chromium's line for the resource.
const expected401 = /status of 401/;

export default (ctx) => {
  ctx.test('1. token: a wrong one shows "unauthenticated", the right one loads the sweeps page', { timeout: 60000 }, async () => {
    const { svc, browser } = ctx;
    // A finished sweep and a registered worker for the page to show.
    const tiny = (await svc.post('/api/v1/sweeps', {
      name: 'tiny', base_seed: 5, repeats: 1,
      maps: [{ map: 'cumberland', n: [6], sources: ['open'] }], grid: { k: [2] }, fixed: { steps: 1000 },
    })).sweep;
    await svc.waitSweep(tiny.id, ['done'], 60000);

    const page = await openPage(browser);
    page.expectConsoleError(expected401);
    const api = [];
    page.on('response', (r) => {
      if (r.url().includes('/api/')) api.push({ url: r.url(), status: r.status(), auth: r.request().headers().authorization || '' });
    });
    try {
      await page.goto(svc.base + '/#/sweeps');
      await page.locator('#token-dialog').waitFor({ state: 'visible' });
      await screenshot(page, 'token-dialog');

      const wrong = 'wrong-' + svc.token;
      await page.fill('#token-input', wrong);
      await page.click('#token-submit');
      await page.waitForFunction(() => /unauthenticated/.test(document.querySelector('#auth-error')?.textContent || ''),
        null, { timeout: 10000 }).catch(async () => {
        throw new Error(`#auth-error does not say "unauthenticated" after a wrong token; it says ` +
          `${JSON.stringify(await textOf(page, '#auth-error'))}; API calls: ${JSON.stringify(api)}`);
      });
      assert.ok(api.some((c) => c.status === 401 && c.auth === `Bearer ${wrong}`),
        `the page sent no request with the wrong token as a Bearer header: ${JSON.stringify(api)}`);
      assert.ok(await page.locator('#token-dialog').isVisible(), '#token-dialog must stay open after a 401');
      assert.equal(await page.evaluate(() => sessionStorage.getItem('vigil.token')), null,
        'a refused token must not be kept in sessionStorage');
      await screenshot(page, 'auth-error');
      const unexpected = page.consoleErrors.filter((e) => !expected401.test(e));
      assert.deepEqual(unexpected, [], 'console errors other than the 401 resource load');
      assert.ok(page.consoleErrors.some((e) => expected401.test(e)), 'the 401 expected in the console did not come');

      const before = api.length;
      await page.fill('#token-input', svc.token);
      await page.click('#token-submit');
      await page.locator('#token-dialog').waitFor({ state: 'hidden' });
      await page.locator('#sweeps-table').waitFor({ state: 'visible' });
      assert.equal(await page.evaluate(() => sessionStorage.getItem('vigil.token')), svc.token);
      // The page read the sweeps with the token and shows them as the API does.
      await waitFor(() => api.slice(before).some((c) => new URL(c.url).pathname === '/api/v1/sweeps' && c.status === 200),
        { timeout: 10000, what: 'GET /api/v1/sweeps with status 200 from the page' });
      const row = page.locator(`#sweeps-table tbody tr[data-sweep-id="${tiny.id}"]`);
      await row.waitFor();
      await waitFor(async () => (await textOf(page, `#sweeps-table tbody tr[data-sweep-id="${tiny.id}"] td.state`))?.trim() === 'done',
        { timeout: 10000, what: `td.state of sweep ${tiny.id} to say done` });
      const progress = row.locator('td.progress');
      assert.equal(await progress.getAttribute('data-done'), '1');
      assert.equal(await progress.getAttribute('data-total'), '1');
      assert.equal(await progress.getAttribute('data-failed'), '0');
      assert.ok(await row.locator(`a[href="#/sweeps/${tiny.id}"]`).count() > 0, `the row's name must link to #/sweeps/${tiny.id}`);
      // Its one worker.
      const workers = (await svc.get('/api/v1/workers')).workers;
      const w1 = workers.find((w) => w.name === 'w1');
      assert.ok(w1, `GET /api/v1/workers lists no w1: ${JSON.stringify(workers)}`);
      const wrow = page.locator(`#workers-table tbody tr[data-worker-id="${w1.id}"]`);
      await wrow.waitFor();
      assert.equal((await wrow.locator('td.name').textContent()).trim(), 'w1');
      assert.equal((await wrow.locator('td.threads').textContent()).trim(), '2');
      await screenshot(page, 'sweeps');

      const unexpectedAfter = page.consoleErrors.filter((e) => !expected401.test(e));
      assert.deepEqual(unexpectedAfter, [], 'console errors other than the 401 resource load');
      assert.equal(pageErrorsText(page), '');
    } finally {
      await page.closeAll();
    }
  });
};
