// The class page (`swingspin view`) in a real browser: headless Chromium
// (Debian's /usr/bin/chromium) driven by playwright-core, against a view
// fed by mosquitto_pub (tests/mqtt/mqtt_view_browser.sh publishes before
// this runs: lab1 live with a known pose, lab2 offline).
//
//   node class_view_browser.mjs URL NODE_MODULES CHROMIUM
//
// Checks that the page loads with no error, shows a card per station with
// its state, lab1's ISB angles as published, and, once lab1's card is
// clicked, the 3D scene's elbow where the quaternion puts it (the rotation
// matrix of the quaternion, written out here). Every wait is for a state
// of the page; the deadline only bounds a failure.
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const [url, nodeModules, chromiumPath] = process.argv.slice(2);
let checks = 0;
function ok(what) { checks += 1; console.log(`ok   ${what}`); }
function check(cond, what) { if (!cond) throw new Error(what); }

// R(q) (0, -1, 0): minus the second column of the rotation matrix of the
// unit quaternion q = [w, x, y, z].
function elbowOf([w, x, y, z]) {
  return [-(2 * (x * y - w * z)), -(1 - 2 * (x * x + z * z)), -(2 * (y * z + w * x))];
}

async function main() {
  check(fs.existsSync(chromiumPath), `${chromiumPath} not found: apt-get install chromium`);
  const require = createRequire(path.join(nodeModules, '..', 'package.json'));
  const { chromium } = require('playwright-core');
  const userData = fs.mkdtempSync(path.join(os.tmpdir(), 'swingspin-class-chromium-'));
  const context = await chromium.launchPersistentContext(userData, {
    executablePath: chromiumPath, headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
    viewport: { width: 1400, height: 900 },
  });
  try {
    const page = context.pages()[0] ?? await context.newPage();
    page.setDefaultTimeout(30000);
    const problems = [];
    page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
    page.on('console', (m) => { if (m.type() === 'error') problems.push(`console: ${m.text()}`); });
    await page.goto(url);
    ok('the class page loads');
    await page.waitForSelector('.card[data-station="lab1"][data-state="live"]');
    ok('lab1 has a card, LIVE');
    await page.waitForSelector('.card[data-station="lab2"][data-state="offline"]');
    ok('lab2 has a card, OFFLINE (its status says so)');
    const cards = await page.$$eval('.card', (els) => els.map((e) => e.dataset.station));
    check(JSON.stringify(cards) === JSON.stringify(['lab1', 'lab2']), `cards in name order: ${cards}`);
    ok('one card per station, in name order');
    await page.waitForFunction(() =>
      document.querySelector('.card[data-station="lab1"] [data-a="elevation"]')?.textContent === '45°');
    const angles = await page.$$eval('.card[data-station="lab1"] .angles b', (els) => els.map((e) => e.textContent));
    check(JSON.stringify(angles) === JSON.stringify(['0°', '45°', '0°']), `lab1's angles: ${angles}`);
    ok(`lab1's ISB angles as published: ${angles.join(' ')}`);
    await page.click('.card[data-station="lab1"]');
    await page.waitForFunction(() => window.swingspinClass.selected() === 'lab1' && window.swingspinClass.sceneElbow() !== null);
    const q = [Math.cos(Math.PI / 8), 0, 0, Math.sin(Math.PI / 8)];
    const want = elbowOf(q);
    await page.waitForFunction((w) => {
      const e = window.swingspinClass.sceneElbow();
      return e && Math.hypot(e[0] - w[0], e[1] - w[1], e[2] - w[2]) < 1e-6;
    }, want);
    ok(`the large view's elbow is where lab1's quaternion puts it: ${want.map((v) => v.toFixed(4)).join(', ')}`);
    check(!(await page.isHidden('#detail')), 'the detail is shown');
    await page.keyboard.press('Escape');
    await page.waitForSelector('#detail', { state: 'hidden' });
    ok('Escape goes back to the class');
    check(problems.length === 0, `the page reported: ${problems.join('; ')}`);
    ok('no error on the page');
  } finally {
    await context.close();
    fs.rmSync(userData, { recursive: true, force: true });
  }
  console.log(`class_view_browser: ${checks} passed, 0 failed`);
}

main().catch((e) => {
  console.log(`FAIL ${e.message}`);
  console.log(`class_view_browser: ${checks} passed, 1 failed`);
  process.exit(1);
});
