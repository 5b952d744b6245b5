// Case 15: role policies on the page. A small sweep with roles static and
// give-up (a searcher that has not improved for 20 steps patrols again)
// runs on the shared worker; its trial table shows the Roles and Switches
// columns as the API has them; the viewer of a trial with role switches
// draws a lane per robot whose runs change colour at each switch, the
// switch marks equal the frames' role changes and the stored
// role_switches, and the details give the per-robot search time; axe finds
// no serious or critical violation there at 390 and 1440 px. The new-sweep
// form offers the role policies of GET /api/v1/role-policies.
import assert from 'node:assert/strict';
import AxeBuilder from '@axe-core/playwright';
import { openPage, screenshot, textOf } from '../browser.mjs';

const ROLE_COLOR = { patroller: [0x00, 0x72, 0xb2], searcher: [0xe6, 0x9f, 0x00] };  // palette.js ROLE_COLORS

export const rolesSpec = {
  name: 'roles', base_seed: 11, repeats: 2,
  maps: [{ map: 'cumberland', n: [4], sources: ['open'] }],
  grid: { k: [4], algorithm: ['pso'], comm_range: [1.5], pm: [true], roles: ['static', 'give-up'] },
  fixed: { steps: 1200, give_up_after: 20 },
};

async function axeProblems(page, what) {
  const r = await new AxeBuilder({ page }).analyze();
  return r.violations.filter((v) => v.impact === 'serious' || v.impact === 'critical')
    .map((v) => `${what}: ${v.impact} ${v.id} (${v.help}) at ${v.nodes.slice(0, 3).map((n) => n.target.join(' ')).join(', ')}`);
}

const rgb = (css) => (css.match(/\d+/g) || []).slice(0, 3).map(Number);

export default (ctx) => {
  ctx.test('15. role policies: the trial table\'s Roles and Switches, the viewer\'s role lanes, the form\'s choice', { timeout: 300000 }, async () => {
    const { svc, browser } = ctx;
    const policies = (await svc.get('/api/v1/role-policies')).policies;
    assert.deepEqual(policies.map((p) => p.name).slice(0, 2), ['static', 'give-up']);
    const id = (await svc.post('/api/v1/sweeps', rolesSpec)).sweep.id;
    const done = await svc.waitSweep(id, ['done', 'failed', 'cancelled'], 200000);
    assert.equal(done.state, 'done', JSON.stringify(done));
    const switched = await svc.get(`/api/v1/sweeps/${id}/trials?page_size=1&order_by=${encodeURIComponent('role_switches desc')}`);
    const row = switched.trials[0];
    assert.equal(row.roles, 'give-up', JSON.stringify(row));
    assert.ok(row.role_switches > 0, `no trial of ${JSON.stringify(rolesSpec)} switched roles: ${JSON.stringify(row)}`);
    const trial = (await svc.get(`/api/v1/sweeps/${id}/trials/${row.index}`)).trial;
    assert.equal(trial.result.role_switches, row.role_switches);
    assert.equal(trial.result.robot_search_steps.length, 4);

    for (const [size, viewport] of [['1440', { width: 1440, height: 900 }], ['390', { width: 390, height: 844 }]]) {
      const page = await openPage(browser, { token: svc.token, viewport });
      try {
        // The trial table: the policy and the switches of each row.
        await page.goto(`${svc.base}/#/sweeps/${id}`);
        const cell = page.locator(`#trial-table tbody tr[data-index="${row.index}"] td[data-col="role_switches"]`);
        await cell.waitFor({ timeout: 20000 });
        assert.equal((await cell.textContent()).trim(), String(row.role_switches));
        assert.equal((await page.locator(`#trial-table tbody tr[data-index="${row.index}"] td[data-col="roles"]`).textContent()).trim(), 'give-up');
        if (size === '1440') {
          await page.locator('#trial-table').scrollIntoViewIfNeeded();
          await screenshot(page, `roles-table-${size}`);
        }

        // The viewer: a lane per robot, runs coloured by role.
        await page.goto(`${svc.base}/#/sweeps/${id}/trials/${row.index}?step=600`);
        await page.waitForFunction(() => window.vigilViewer?.verified === true, null, { timeout: 120000 })
          .catch(async () => { throw new Error(`the replay was not verified: ${await textOf(page, '#viewer-status')}`); });
        await page.waitForFunction(() => document.querySelectorAll('#role-lanes .lane').length === 4 &&
          document.querySelector('#role-lanes .lane-steps')?.textContent !== '', null, { timeout: 20000 });
        const lanes = await page.evaluate(() => [...document.querySelectorAll('#role-lanes .lane')].map((lane) => ({
          robot: Number(lane.dataset.robot),
          runs: [...lane.querySelectorAll('.role-run')].map((r) => ({ role: r.dataset.role, from: Number(r.dataset.from), color: getComputedStyle(r).backgroundColor })),
          switches: lane.querySelectorAll('.role-switch').length,
          steps: lane.querySelector('.lane-steps').textContent,
        })));
        const fromFrames = await page.evaluate(() => ({ runs: window.vigilViewer.roleRuns(), switches: window.vigilViewer.roleSwitches() }));
        assert.equal(fromFrames.switches.length, row.role_switches, 'the frames\' role changes = the stored role_switches');
        assert.equal(lanes.reduce((s, l) => s + l.switches, 0), row.role_switches, 'switch marks in the lanes');
        for (const lane of lanes) {
          assert.deepEqual(lane.runs.map((r) => r.role), fromFrames.runs[lane.robot].map((r) => r.role), `robot ${lane.robot}'s runs`);
          for (const r of lane.runs) assert.deepEqual(rgb(r.color), ROLE_COLOR[r.role], `robot ${lane.robot}'s ${r.role} run from step ${r.from} is ${r.color}`);
          assert.equal(lane.steps.replace(/,/g, ''), String(trial.result.robot_search_steps[lane.robot]), `robot ${lane.robot}'s search steps`);
        }
        const changed = lanes.find((l) => new Set(l.runs.map((r) => r.color)).size > 1);
        assert.ok(changed, `no lane changes colour: ${JSON.stringify(lanes)}`);
        assert.match(await textOf(page, '#role-summary'), new RegExp(`${row.role_switches} role switch`));
        assert.match(await page.textContent('.side'), /search time\s*mean/);
        const problems = await axeProblems(page, `the viewer of a give-up trial at ${size} px`);
        assert.deepEqual(problems, []);
        const wide = await page.evaluate(() => document.scrollingElement.scrollWidth - window.innerWidth);
        assert.ok(wide <= 0, `the viewer is ${wide} px wider than the ${size} px screen`);
        await page.evaluate(() => window.scrollTo(0, 0));
        await screenshot(page, `roles-viewer-${size}`);
      } finally {
        await page.closeAll();
      }
    }

    // The new-sweep form: a checkbox per policy, writing grid.roles.
    const form = await openPage(browser, { token: svc.token });
    try {
      await form.goto(`${svc.base}/#/new`);
      const box = form.locator('#role-choice input[data-policy="give-up"]');
      await box.waitFor({ timeout: 20000 });
      assert.equal(await form.locator('#role-choice input[type=checkbox]').count(), policies.length);
      await box.check();
      const spec = JSON.parse(await form.inputValue('#spec-editor'));
      assert.deepEqual(spec.grid.roles, ['give-up']);
    } finally {
      await form.closeAll();
    }
  });
};
