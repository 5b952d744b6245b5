// Case 15: what makes the sweep page load fast, checked for what it shows.
// A deep link asks vigild for each of its answers once (boot.js asks while
// the modules load; the page takes those answers, it does not ask again),
// and so does the page opened from the sweeps list (its link, pointed at,
// asks); the page drawn from them is the API's. The statistics tables keep
// only the rows near their view in the DOM: fed 360 rows, the Fisher table
// holds a window of them, tells screen readers the whole count, and shows
// each row, striped as it would be, wherever its box is scrolled, sorted
// or not. A deep link loads its own page's modules; the likely next page's
// (the viewer's) load once the page runs, and every other page's once it
// is drawn, so that a trial opened from its row asks for no module.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { openPage, pageErrorsText } from '../browser.mjs';
import { waitFor } from '../harness.mjs';

export default (ctx) => {
  ctx.test('15. a deep link asks for each answer once; the statistics tables show every row through a window', { timeout: 200000 }, async () => {
    const { svc, browser } = ctx;
    const id = await ctx.demoSweep();
    const asked = [];
    const open = async () => {
      const p = await openPage(browser, { token: svc.token });
      p.on('request', (r) => { const u = new URL(r.url()); if (u.pathname.startsWith('/api/')) asked.push(u.pathname + u.search); });
      return p;
    };
    let page = await open();
    try {
      const report = (await svc.get(`/api/v1/sweeps/${id}/results`)).report;
      // Through the sweeps list: pointed at, the link asks for the page's
      // answers; the page opened by the click takes them.
      await page.goto(`${svc.base}/#/sweeps`);
      const link = page.locator(`#sweeps-table tr[data-sweep-id="${id}"] td.name a`);
      await link.hover();
      await waitFor(() => asked.includes(`/api/v1/sweeps/${id}/results`), { timeout: 10000, what: 'the hovered link to ask for the report' });
      await link.click();
      await waitFor(async () => Number(await page.getAttribute('#pareto-pm-true', 'data-points')) === report.points.filter((p) => p.pm).length,
        { timeout: 15000, what: 'the page opened from the list to draw the report\'s points' });
      await waitFor(() => asked.filter((p) => p.includes('filter=pm')).length === 2, { timeout: 15000, what: 'the PM counts asked for' });
      const twiceList = [...new Set(asked)].filter((p) => p.startsWith(`/api/v1/sweeps/${id}`) && asked.filter((q) => q === p).length > 1);
      assert.deepEqual(twiceList, [], `through the list, asked more than once: ${twiceList.join(', ')}`);
      assert.equal(pageErrorsText(page), '');

      await page.closeAll();   // the deep link: a new tab, its own boot.js
      asked.length = 0;
      page = await open();
      await page.goto(`${svc.base}/#/sweeps/${id}`);
      await page.locator('#trial-table tbody tr[data-index]').first().waitFor({ timeout: 20000 });
      await waitFor(async () => Number(await page.getAttribute('#pareto-pm-true', 'data-points')) === report.points.filter((p) => p.pm).length,
        { timeout: 15000, what: 'the PM = true plot to draw the report\'s points' });
      await waitFor(async () => (await page.locator('#mann-whitney-table tbody tr:not(.gap)').count()) === Math.min(32, report.mann_whitney.length),
        { timeout: 15000, what: 'the Mann-Whitney rows' });
      // The raw medians and the PM counts come last: then nothing is left to ask.
      await waitFor(() => asked.filter((p) => p.includes('group_by=')).length > 0 && asked.filter((p) => p.includes('filter=pm')).length === 2,
        { timeout: 15000, what: 'the raw medians and PM counts asked for' });
      const twice = [...new Set(asked)].filter((p) => asked.filter((q) => q === p).length > 1 && !p.startsWith('/api/v1/maps/'));
      assert.deepEqual(twice, [], `asked more than once: ${twice.join(', ')} (all: ${asked.join(', ')})`);
      for (const p of ['', '/results', '/trials?offset=0&page_size=50&order_by=index']) {
        assert.ok(asked.includes(`/api/v1/sweeps/${id}${p}`), `the deep link asks for /api/v1/sweeps/${id}${p}: ${asked.join(', ')}`);
      }
      const boot = await page.evaluate(() => (window.vigilPrefetch ? window.vigilPrefetch.size : -1));
      assert.equal(boot, 0, 'the page took every answer boot.js asked for');

      // The Fisher table fed 360 rows of its own (the module, in a box of the page).
      const got = await page.evaluate(async () => {
        const { fisherTable } = await import('/pages/stats_tables.js');
        const t = fisherTable();
        const box = document.createElement('section');
        box.id = 'window-test';
        box.className = 'panel';
        box.append(t.el);
        document.querySelector('#app').prepend(box);
        const rows = Array.from({ length: 360 }, (_, i) => ({ pm: i % 2 === 0, algorithm: 'pso', comm_range: String(i), group1: 'All Patrol',
          group2: 'All Search', found1: i, n1: 400, found2: 0, n2: 400, odds_ratio: 1, p: (360 - i) / 1000 }));
        t.update(rows);
        const wrap = box.querySelector('.scroll-y'), table = box.querySelector('table');
        const frame = () => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
        // The rows inside the box's view: their row numbers, ranges and stripes.
        const seen = () => {
          const b = wrap.getBoundingClientRect(), head = table.tHead.getBoundingClientRect().bottom;
          return [...table.tBodies[0].rows].filter((r) => !r.classList.contains('gap')).filter((r) => {
            const a = r.getBoundingClientRect();
            return a.top >= head - 1 && a.bottom <= b.bottom + 1;
          }).map((r) => ({ at: Number(r.getAttribute('aria-rowindex')), range: r.querySelector('td[data-col="comm_range"]').textContent,
            striped: !/^(transparent|rgba\(0, 0, 0, 0\))$/.test(getComputedStyle(r).backgroundColor) }));
        };
        const out = { rowcount: table.getAttribute('aria-rowcount'), inDom: table.tBodies[0].rows.length, views: [] };
        for (const top of [0, 3000, 1e6, 4321]) {
          wrap.scrollTop = top;
          await frame(); await frame();
          out.views.push(seen());
        }
        table.querySelector('th[data-col="p"]').click();   // ascending p: the last rows first
        wrap.scrollTop = 0;
        await frame(); await frame();
        out.sorted = seen();
        box.remove();
        return out;
      });
      assert.equal(got.rowcount, '361', 'aria-rowcount: 360 rows and the head');
      assert.ok(got.inDom < 60, `only a window of the 360 rows in the DOM (${got.inDom} rows)`);
      for (const [k, view] of got.views.entries()) {
        assert.ok(view.length >= 10, `view ${k}: at least ten rows seen (${view.length})`);
        for (const [j, r] of view.entries()) {
          assert.equal(r.range, String(r.at - 2), `view ${k}: row ${r.at} shows its own row`);
          assert.equal(r.striped, (r.at - 2) % 2 === 1, `view ${k}: row ${r.at} striped as without the window`);
          if (j) assert.equal(r.at, view[j - 1].at + 1, `view ${k}: rows follow one another`);
        }
      }
      assert.equal(got.views[2].at(-1).at, 361, 'scrolled to the end: the last row is seen');
      assert.equal(got.sorted[0].range, '359', 'sorted by p: the smallest first');
      assert.equal(pageErrorsText(page), '');
    } finally {
      await page.closeAll();
    }
  });

  ctx.test('15b. a deep link loads the viewer\u2019s modules once its page runs, every other page\u2019s once it is drawn; a trial then opens without one', { timeout: 120000 }, async () => {
    const { svc, browser } = ctx;
    const id = await ctx.demoSweep();
    const page = await openPage(browser, { token: svc.token });
    const modules = [];
    page.on('request', (r) => { const u = new URL(r.url()); if (u.pathname.endsWith('.js')) modules.push(u.pathname); });
    try {
      await page.goto(`${svc.base}/#/sweeps/${id}`);
      await page.locator('#trial-table tbody tr[data-index="0"]').waitFor({ timeout: 20000 });
      // Every script of web/ (they are all the page's) asked for.
      const all = fs.readdirSync(ctx.cfg.webRoot, { recursive: true }).filter((f) => f.endsWith('.js')).map((f) => '/' + f.split(path.sep).join('/'));
      assert.ok(all.includes('/pages/viewer/stream.js'), `web/'s scripts: ${all.join(', ')}`);
      await waitFor(() => all.every((m) => modules.includes(m)),
        { timeout: 15000, what: `every script asked for (missing: ${all.filter((m) => !modules.includes(m)).join(', ')})` });
      // On the page's clock: the viewer's module asked for once the sweep
      // page's is in (it runs), the other pages' once the report is in.
      const at = await page.evaluate(() => Object.fromEntries(performance.getEntriesByType('resource').map((e) => [new URL(e.name).pathname, e])
        .map(([p, e]) => [p, { start: e.startTime, end: e.responseEnd }])));
      const report = at[`/api/v1/sweeps/${id}/results`];
      assert.ok(report, `the page asked for its report: ${Object.keys(at).join(', ')}`);
      assert.ok(at['/pages/viewer.js'].start >= at['/pages/sweep.js'].end,
        `the viewer's module (asked at ${at['/pages/viewer.js'].start.toFixed(0)} ms) after the sweep page's (in at ${at['/pages/sweep.js'].end.toFixed(0)} ms)`);
      for (const m of ['/pages/maps.js', '/pages/compare.js', '/pages/new_sweep.js', '/pages/sweeps.js']) {
        assert.ok(at[m].start >= report.end, `${m} (asked at ${at[m].start.toFixed(0)} ms) after the report (in at ${report.end.toFixed(0)} ms)`);
      }
      const before = modules.length;
      await page.locator('#trial-table tbody tr[data-index="0"]').click();
      await waitFor(() => page.evaluate(() => !!(window.vigilViewer && window.vigilViewer.frames > 0)), { timeout: 30000, what: 'the trial opened from its row to draw a frame' });
      assert.deepEqual(modules.slice(before), [], 'opening the trial asked for no module');
      assert.equal(pageErrorsText(page), '');
    } finally {
      await page.closeAll();
    }
  });
};
