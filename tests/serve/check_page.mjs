// Opens a results page in Debian's headless Chromium through playwright-core, waits until
// every figure is drawn, takes a screenshot, and prints what it saw as JSON:
//   node check_page.mjs <page URL> <screenshot.png> <empty user data dir>
// {"figures": N, "drawn": N, "errors": [...console errors and page errors...], "title": "..."}
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const require = createRequire(path.join(here, '..', '..', 'web', 'package.json'));
const { chromium } = require('playwright-core');

const [url, shot, userDataDir] = process.argv.slice(2);
const context = await chromium.launchPersistentContext(userDataDir, {
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
         '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  viewport: { width: 1280, height: 1600 },
});
const errors = [];
try {
  const page = await context.newPage();
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('requestfailed', (r) => errors.push(`request failed: ${r.url()}`));
  page.on('response', (r) => { if (r.status() >= 400) errors.push(`HTTP ${r.status()}: ${r.url()}`); });
  await page.goto(url, { waitUntil: 'load', timeout: 60000 });
  const figures = await page.locator('[id^="figure-"]:not(#figure-data)').count();
  await page.waitForFunction(
    (n) => document.querySelectorAll('[data-drawn="true"]').length >= n, figures,
    { timeout: 60000 }).catch(() => {});
  const drawn = await page.locator('[data-drawn="true"]').count();
  // Every drawn figure has its lines as SVG paths.
  const traces = await page.locator('.js-plotly-plot .scatterlayer .trace').count();
  await page.screenshot({ path: shot, fullPage: false });
  console.log(JSON.stringify({ figures, drawn, traces, errors, title: await page.title() }));
} finally {
  await context.close();
}
