// Cases 3 and 4: the finished demo sweep's page. Each PM's Pareto plot draws
// every algorithm x distribution point of the API's report and marks its
// knee; the trial table sorts, filters and pages exactly as GET /trials does.
import assert from 'node:assert/strict';
import { openPage, screenshot, pageErrorsText, texts , textOf, attrOf } from '../browser.mjs';
import { waitFor, parseCount } from '../harness.mjs';

const rowSel = '#trial-table tbody tr[data-index]';
const indices = (page) => page.$$eval(rowSel, (trs) => trs.map((tr) => Number(tr.dataset.index)));

// A td text as a number, or null ("", "—", "null": an outcome not there).
const num = (t) => (/^-?\d+(\.\d+)?$/.test(t.replace(/,/g, '')) ? Number(t.replace(/,/g, '')) : null);

function trialsQuery(q) {
  return '?' + new URLSearchParams(Object.entries(q).filter(([, v]) => v !== undefined)).toString();
}

// Waits until the table shows exactly the API's page for `q` (the rows'
// data-index in order), then returns that page.
async function expectTableIs(page, svc, id, q, what) {
  const ref = await svc.get(`/api/v1/sweeps/${id}/trials${trialsQuery(q)}`);
  const want = ref.trials.map((t) => t.index);
  await waitFor(async () => JSON.stringify(await indices(page)) === JSON.stringify(want),
    { timeout: 10000, what: async () => `${what}: rows ${JSON.stringify(await indices(page))} to be the API's ${JSON.stringify(want)} for ${trialsQuery(q)}` });
  return ref;
}

function assertSorted(values, dir, what) {
  const present = values.filter((v) => v !== null);
  const firstNull = values.indexOf(null);
  if (firstNull >= 0) assert.ok(values.slice(firstNull).every((v) => v === null), `${what}: null outcomes must sort last: ${values}`);
  for (let i = 1; i < present.length; ++i) {
    assert.ok(dir === 'asc' ? present[i - 1] <= present[i] : present[i - 1] >= present[i],
      `${what}: not ${dir}ending at row ${i}: ${present[i - 1]} then ${present[i]} (${values.join(' ')})`);
  }
}

export default (ctx) => {
  ctx.test('3. each PM\'s Pareto plot draws every algorithm x distribution point and the API\'s knee', { timeout: 200000 }, async () => {
    const { svc, browser } = ctx;
    const id = await ctx.demoSweep();
    const page = await openPage(browser, { token: svc.token });
    const results = [], configurations = [];
    page.on('response', (r) => {
      const u = new URL(r.url());
      if (u.pathname === `/api/v1/sweeps/${id}/results`) results.push(u.pathname + u.search);
      if (u.pathname === `/api/v1/sweeps/${id}/configurations`) configurations.push(u.pathname + u.search);
    });
    try {
      await page.goto(`${svc.base}/#/sweeps/${id}`);
      await waitFor(() => results.length > 0, { timeout: 15000, what: `the page to GET /api/v1/sweeps/${id}/results` });
      for (const pm of ['true', 'false']) {
        await page.locator(`#pareto-pm-${pm}[data-points]`).waitFor({ state: 'attached', timeout: 15000 }).catch(() => {
          throw new Error(`#pareto-pm-${pm} never got a data-points attribute`);
        });
      }
      // The same report the page asked for (same bootstrap and seed).
      const report = (await svc.get(results[0])).report;
      for (const pm of [true, false]) {
        const points = report.points.filter((p) => String(p.pm) === String(pm));
        assert.ok(points.length > 0 && points.length <= 15, `the demo has at most 3 algorithms x 5 distributions for pm=${pm}: ${points.length}`);
        const el = page.locator(`#pareto-pm-${pm}`);
        await waitFor(async () => Number(await attrOf(page, `#pareto-pm-${pm}`, 'data-points')) === points.length,
          { timeout: 10000, what: async () => `#pareto-pm-${pm} data-points=${points.length} (it is ${await attrOf(page, `#pareto-pm-${pm}`, 'data-points')})` });
        const knees = points.filter((p) => p.knee);
        assert.equal(knees.length, 1, `the API's report has ${knees.length} knee points for pm=${pm}`);
        assert.equal(await el.getAttribute('data-knee'), `${knees[0].algorithm}|${knees[0].distribution}`, `#pareto-pm-${pm} data-knee`);
        assert.ok(await el.locator('canvas').count() > 0, `#pareto-pm-${pm} holds no canvas (uPlot)`);
      }
      await screenshot(page, 'sweep-pareto');

      // The configuration unit: the page asks for it and draws that report.
      const seen = results.length;
      await page.selectOption('#results-unit', 'unit=configuration&aggregate=mean');
      await waitFor(() => results.slice(seen).some((r) => r.includes('unit=configuration')),
        { timeout: 15000, what: 'the page to GET /results?unit=configuration&aggregate=mean' });
      const asked = results.slice(seen).find((r) => r.includes('unit=configuration'));
      const byConfig = (await svc.get(asked)).report;
      assert.equal(byConfig.unit, 'configuration');
      assert.equal(byConfig.aggregate, 'mean');
      assert.ok(byConfig.units > 0 && byConfig.units < byConfig.trials, `units ${byConfig.units} of ${byConfig.trials} trials`);
      await waitFor(async () => (await textOf(page, '#results-note')).includes(`as ${byConfig.units} configurations (mean of repeats)`),
        { timeout: 10000, what: async () => `#results-note to name the configurations (it says ${await textOf(page, '#results-note')})` });
      for (const pm of [true, false]) {
        const points = byConfig.points.filter((p) => String(p.pm) === String(pm));
        const knee = points.find((p) => p.knee);
        await waitFor(async () => (await attrOf(page, `#pareto-pm-${pm}`, 'data-knee')) === `${knee.algorithm}|${knee.distribution}`,
          { timeout: 10000, what: async () => `#pareto-pm-${pm} data-knee to be the configuration report's (it is ${await attrOf(page, `#pareto-pm-${pm}`, 'data-knee')})` });
      }
      // Every configuration's dot, as the configuration unit sees it.
      await page.locator('#show-configurations').check();
      await waitFor(() => configurations.some((r) => r.includes('unit=configuration&aggregate=mean')),
        { timeout: 15000, what: 'the page to GET /configurations?unit=configuration&aggregate=mean' });
      await screenshot(page, 'sweep-pareto-configuration');
      assert.equal(pageErrorsText(page), '');
    } finally {
      await page.closeAll();
    }
  });

  ctx.test('4. the trial table sorts by a column both ways, filters, and pages as GET /trials does', { timeout: 200000 }, async () => {
    const { svc, browser } = ctx;
    const id = await ctx.demoSweep();
    const page = await openPage(browser, { token: svc.token });
    try {
      await page.goto(`${svc.base}/#/sweeps/${id}`);
      await page.locator(rowSel).first().waitFor({ timeout: 15000 });
      const first = parseCount(await textOf(page, '#trial-count'));
      assert.ok(first, `#trial-count says ${JSON.stringify(await textOf(page, '#trial-count'))}, not "1–50 of 252"`);
      assert.equal(first.total, 252);
      const size = first.to - first.from + 1;
      // The rows past the box's first view go in the frame after the first.
      await waitFor(async () => (await indices(page)).length === size,
        { timeout: 10000, what: async () => `${size} rows, as #trial-count says (${(await indices(page)).length} shown)` });
      await expectTableIs(page, svc, id, { page_size: size }, 'default order');

      const th = page.locator('#trial-table thead th[data-col="ttf"]');
      await th.click();
      await waitFor(async () => (await attrOf(page, '#trial-table thead th[data-col="ttf"]', 'data-sort')) === 'asc', { timeout: 10000, what: 'th[data-col=ttf] data-sort="asc"' });
      await expectTableIs(page, svc, id, { page_size: size, order_by: 'ttf' }, 'ttf ascending');
      assertSorted((await texts(page, `${rowSel} td[data-col="ttf"]`)).map(num), 'asc', 'ttf');

      await th.click();
      await waitFor(async () => (await attrOf(page, '#trial-table thead th[data-col="ttf"]', 'data-sort')) === 'desc', { timeout: 10000, what: 'th[data-col=ttf] data-sort="desc"' });
      await expectTableIs(page, svc, id, { page_size: size, order_by: 'ttf desc' }, 'ttf descending');
      assertSorted((await texts(page, `${rowSel} td[data-col="ttf"]`)).map(num), 'desc', 'ttf');

      const filter = page.locator('#trial-table thead input.filter[data-col="algorithm"]');
      await filter.fill('hcpso');
      await filter.press('Enter');
      const ref = await expectTableIs(page, svc, id, { page_size: size, order_by: 'ttf desc', filter: 'algorithm=hcpso' }, 'filtered');
      const algos = await texts(page, `${rowSel} td[data-col="algorithm"]`);
      assert.ok(algos.length > 0 && algos.every((a) => a === 'HC-PSO'), `algorithms shown: ${algos}`);
      assert.equal(ref.total_size, 84, 'the API: 252 / 3 algorithms');
      await waitFor(async () => parseCount(await textOf(page, '#trial-count'))?.total === ref.total_size,
        { timeout: 10000, what: async () => `#trial-count total ${ref.total_size} (it says ${await textOf(page, '#trial-count')})` });
      await screenshot(page, 'trial-table');

      await page.click('#trial-next');
      const next = await expectTableIs(page, svc, id, { page_size: size, offset: size, order_by: 'ttf desc', filter: 'algorithm=hcpso' }, 'next page');
      assert.ok(next.trials.length > 0);
      const count = await waitFor(async () => {
        const c = parseCount(await textOf(page, '#trial-count'));
        return c && c.from === size + 1 ? c : null;
      }, { timeout: 10000, what: async () => `#trial-count to start at ${size + 1} (it says ${await textOf(page, '#trial-count')})` });
      assert.equal(count.to, size + next.trials.length);
      assert.equal(count.total, 84);
      assert.ok((await texts(page, `${rowSel} td[data-col="algorithm"]`)).every((a) => a === 'HC-PSO'));
      assert.equal(pageErrorsText(page), '');
    } finally {
      await page.closeAll();
    }
  });
};
