// Launches Debian's /usr/bin/chromium through playwright-core (which
// downloads no browser), with the flags this closed network needs: without
// the background-networking ones Chromium tries to reach Google and those
// connections are refused. Pages record their console errors and uncaught
// exceptions, which fail the case that opened them (takePageErrors, from
// web.test.mjs's ctx.test), and take screenshots into the folder
// VIGIL_SCREENSHOT_DIR names.
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { config } from './harness.mjs';

export const CHROMIUM_ARGS = ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];

export async function launchBrowser(cfg = config()) {
  return chromium.launch({ executablePath: cfg.chromium, headless: true, args: CHROMIUM_ARGS, timeout: 30000 });
}

// A fresh context (its own sessionStorage) and page. With `token`, the token
// is in sessionStorage under `vigil.token` before the page's scripts run, as
// if it had been entered in the token dialog.
export async function openPage(browser, { token, viewport = { width: 1400, height: 1000 } } = {}) {
  const context = await browser.newContext({ viewport, deviceScaleFactor: 1 });
  if (token !== undefined) {
    await context.addInitScript((t) => sessionStorage.setItem('vigil.token', t), token);
  }
  const page = await context.newPage();
  page.setDefaultTimeout(15000);
  page.consoleErrors = [];
  page.pageErrors = [];
  page.expectedErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') page.consoleErrors.push(`${m.text()} @ ${m.location()?.url || ''}`); });
  page.on('pageerror', (e) => page.pageErrors.push(e.stack || e.message));
  // A case that causes a console error on purpose (a 401's resource line)
  // names it here, and asserts that it came; nothing else is let through.
  page.expectConsoleError = (re) => page.expectedErrors.push(re);
  page.closeAll = () => context.close();
  opened.push(page);
  return page;
}

// Every page opened since the last call (and forgotten now): its uncaught
// exceptions and its console errors of type "error" that the case did not
// expect by expectConsoleError. ctx.test fails a case on any of them.
const opened = [];
export function takePageErrors() {
  const out = [];
  for (const p of opened.splice(0)) {
    for (const e of p.pageErrors) out.push(`uncaught: ${e}`);
    for (const e of p.consoleErrors) if (!p.expectedErrors.some((re) => re.test(e))) out.push(`console error: ${e}`);
  }
  return out;
}

let shotCount = 0;
// Saves a full-page screenshot as NN-name.png; returns its path. Best
// effort: a page too busy to be captured in `timeout` ms is logged, not failed.
export async function screenshot(page, name, { cfg = config(), timeout = 30000 } = {}) {
  fs.mkdirSync(cfg.screenshots, { recursive: true });
  const file = path.join(cfg.screenshots, `${String(++shotCount).padStart(2, '0')}-${name}.png`);
  await page.screenshot({ path: file, fullPage: true, timeout }).catch((e) => console.log(`# screenshot ${name} failed: ${e.message}`));
  return file;
}

// Uncaught exceptions in the page are bugs whatever the test checks.
export function pageErrorsText(page) {
  return page.pageErrors.length ? `uncaught page errors:\n${page.pageErrors.join('\n')}` : '';
}

// The current location hash of the page.
export const hashOf = (page) => page.evaluate(() => location.hash);

// Text of every element matching `sel`, in document order.
export const texts = (page, sel) => page.$$eval(sel, (els) => els.map((e) => e.textContent.trim()));

// A number shown as text ("11,340", "252 trials"); NaN when there is none.
export function numberIn(text) {
  const m = String(text).replace(/[,\u202f\u00a0](?=\d{3}\b)/g, '').match(/-?\d+(\.\d+)?/);
  return m ? Number(m[0]) : NaN;
}

// textContent of the first `sel`, or null when there is none — never waits
// (for polling inside waitFor, where page.textContent would block).
export const textOf = (page, sel) => page.evaluate((s) => document.querySelector(s)?.textContent ?? null, sel);
export const attrOf = (page, sel, name) => page.evaluate(([s, n]) => document.querySelector(s)?.getAttribute(n) ?? null, [sel, name]);
