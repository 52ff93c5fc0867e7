// Browser test of crater view: Node + playwright-core drive the system's Chromium
// (/usr/bin/chromium, headless) against a small finished synthetic run.
//
//   node tests/test_view_browser.js CRATER FIXTURE_DIR GOLDEN.png OUT_DIR [TEST_VIEW_FIXTURE]
//
// It loads the page, drags to orbit, changes the colour mode, scrubs the timeline, clicks a
// particle and checks the info shown against /api/pick, then compares a screenshot with
// tests/view/golden.png through `crater imgdiff`. With TEST_VIEW_FIXTURE it then serves a
// live run that grows while the page is open: the page follows the newest step, and stays
// where the user scrubbed back to. Exit 77 (ctest SKIP) when Chromium or
// tests/view/node_modules (npm install there) is missing.
// Regenerate the golden: CRATER_UPDATE_GOLDEN=1 ctest -R test_view_browser (see tests/view/README.md).
'use strict';
const fs = require('fs');
const path = require('path');
const { spawn, spawnSync } = require('child_process');

const SKIP = 77;
const [crater, fixture, golden, outDir, fixtureTool] = process.argv.slice(2);
const chromium = process.env.CRATER_CHROMIUM || '/usr/bin/chromium';
if (!fs.existsSync(chromium)) {
  console.log(`SKIP: no Chromium at ${chromium} (apt-get install chromium)`);
  process.exit(SKIP);
}
let playwright;
try {
  playwright = require(path.join(__dirname, 'view', 'node_modules', 'playwright-core'));
} catch (e) {
  console.log('SKIP: playwright-core is not installed (cd tests/view && npm ci)');
  process.exit(SKIP);
}

let failures = 0, passes = 0;
function check(cond, what) {
  if (cond) passes++;
  else {
    failures++;
    console.log(`FAIL: ${what}`);
  }
}

function startServer(dir) {
  return new Promise((resolve, reject) => {
    const p = spawn(crater, ['view', dir, '--port', '0'], { stdio: ['ignore', 'pipe', 'inherit'] });
    let out = '';
    const timer = setTimeout(() => reject(new Error('crater view printed no URL within 30 s')), 30000);
    p.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/http:\/\/127\.0\.0\.1:(\d+)\//);
      if (m) {
        clearTimeout(timer);
        resolve({ proc: p, url: m[0] });
      }
    });
    p.on('exit', (code) => reject(new Error(`crater view exited with ${code}: ${out}`)));
  });
}

async function frameReady(page) {
  await page.waitForFunction(() => {
    const img = document.getElementById('frame');
    return img.dataset.ready === '1' && img.naturalWidth > 0 && img.complete;
  }, null, { timeout: 60000 });
}

async function main() {
  fs.mkdirSync(outDir, { recursive: true });
  const server = await startServer(fixture);
  let live = null;
  const userDir = fs.mkdtempSync(path.join(outDir, 'chromium-profile-'));
  // a fresh profile each time (playwright passes it as --user-data-dir)
  const browser = await playwright.chromium.launchPersistentContext(userDir, {
    executablePath: chromium,
    headless: true,
    viewport: { width: 1280, height: 760 },
    deviceScaleFactor: 1,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
           '--disable-background-networking', '--disable-component-update', '--disable-sync',
           '--font-render-hinting=none', '--force-color-profile=srgb'],
  });
  try {
    const page = browser.pages()[0] || await browser.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(server.url);
    await frameReady(page);

    // a finished run of 3 steps: the page shows the newest
    check((await page.textContent('#status')) === 'finished', 'status says finished');
    check((await page.getAttribute('#timeline', 'max')) === '2', 'timeline has 3 steps');
    check((await page.inputValue('#timeline')) === '2', 'the newest step is shown first');
    // the fixture's step k = 2: blow 1 + k/2 = 2 of 4, dropped from 2 m, crater depth 0.02 (k + 1) m
    const blowText = await page.textContent('#info-blow');
    check(blowText === '2 of 4 (drop 2 m)', `blow shown: "${blowText}"`);
    const depthText = await page.textContent('#info-depth');
    check(depthText === '0.06 m', `crater depth shown: "${depthText}"`);
    check((await page.locator('#plot-depth circle').count()) === 1, 'crater depth plot has one blow');
    check((await page.locator('#plot-stress polyline').count()) === 1, 'stress plot drawn');

    // steps changed faster than frames arrive: answers overlap (cached ones come back at
    // once), and the page must still settle on the step asked for. An image's onload handler
    // once lost this way left a request in flight for ever (a CI failure).
    for (let round = 0; round < 20; round++) {
      await page.evaluate(async (round) => {
        const keys = ['ArrowLeft', 'ArrowLeft', 'ArrowRight', 'ArrowRight'];
        for (let k = 0; k < 8; k++) {
          document.dispatchEvent(new KeyboardEvent('keydown', { key: keys[k % 4] }));
          await new Promise((r) => setTimeout(r, (round * 7 + k * 3) % 25));
        }
      }, round);
      await frameReady(page);
    }
    check((await page.inputValue('#timeline')) === '2', 'back on the newest step after quick stepping');
    check(await page.evaluate(() => window.craterView.debug().inFlight) === 0, 'no frame request left in flight');

    // drag to orbit
    const vp = await page.locator('#viewport').boundingBox();
    const az0 = await page.evaluate(() => window.craterView.state.az);
    const frameWidths = [];
    const onRequest = (r) => {
      const m = r.url().match(/\/api\/frame\?.*\bw=(\d+)/);
      if (m) frameWidths.push(+m[1]);
    };
    page.on('request', onRequest);
    await page.mouse.move(vp.x + vp.width / 2, vp.y + vp.height / 2);
    await page.mouse.down();
    for (let k = 1; k <= 10; k++) await page.mouse.move(vp.x + vp.width / 2 + 12 * k, vp.y + vp.height / 2 + 3 * k);
    await page.mouse.up();
    await frameReady(page);
    page.off('request', onRequest);
    const fullWidth = (await page.evaluate(() => window.craterView.frameSize())).w;
    check(frameWidths.includes(fullWidth / 2) && frameWidths[frameWidths.length - 1] === fullWidth,
          `half-size frames while dragging, full size after (${frameWidths.join(' ')})`);
    const st = await page.evaluate(() => ({ ...window.craterView.state }));
    check(Math.abs(st.az - (az0 - 48)) < 1e-6, `drag turned the camera (az ${st.az}, expected ${az0 - 48})`);
    check(Math.abs(st.el - (15 + 9)) < 1e-6, `drag raised the camera (el ${st.el})`);

    // wheel to zoom, cut off and on, only fragments and back
    const d0 = await page.evaluate(() => window.craterView.state.dist);
    await page.mouse.move(vp.x + vp.width / 2, vp.y + vp.height / 2);
    await page.mouse.wheel(0, 200);
    await frameReady(page);
    const d1 = await page.evaluate(() => window.craterView.state.dist);
    check(Math.abs(d1 - d0 * Math.exp(0.2)) < 1e-6, `wheel zooms out (dist ${d0} -> ${d1})`);
    await page.mouse.wheel(0, -200);
    await frameReady(page);
    await page.uncheck('#cut');
    await frameReady(page);
    check(await page.evaluate(() => window.craterView.currentKey().includes('cut=0')), 'cut off');
    await page.check('#cut');
    await page.selectOption('#show', 'mingen');
    await frameReady(page);
    check(await page.isVisible('#mingen'), 'generation filter shows its k');
    check(await page.evaluate(() => window.craterView.currentKey().includes('mingen=1')), 'only fragments');
    await page.selectOption('#show', 'all');
    await frameReady(page);

    // colour mode
    await page.selectOption('#color', 'stress');
    await frameReady(page);
    check(await page.evaluate(() => window.craterView.currentKey().includes('color=stress')), 'colour is stress');

    // scrub the timeline back to the first step
    await page.focus('#timeline');
    await page.keyboard.press('Home');
    await page.waitForFunction(() => document.getElementById('info-time').textContent.startsWith('0 s'));
    await frameReady(page);
    check((await page.inputValue('#timeline')) === '0', 'scrubbed to step 0');
    check((await page.textContent('#step-label')).startsWith('step 0 / 2'), 'step label follows');

    // click a particle below the hammer, and compare with the server's pick at that pixel
    const img = await page.locator('#frame').boundingBox();
    const cx = img.x + img.width * 0.5, cy = img.y + img.height * 0.62;
    await page.mouse.click(cx, cy);
    await page.waitForFunction(() => !document.getElementById('pick-info').textContent.startsWith('click'), null,
                               { timeout: 30000 });
    const shown = await page.textContent('#pick-info');
    const id = await page.getAttribute('#pick-info', 'data-id');
    for (const word of ['id', 'generation', 'parent', 'diameter', 'stress', 'criticality'])
      check(shown.includes(word), `pick shows ${word}`);
    const expected = await page.evaluate(async ([x, y]) => {
      const fs = window.craterView.frameSize();
      const rect = document.getElementById('frame').getBoundingClientRect();
      const scale = Math.min(rect.width / fs.w, rect.height / fs.h);
      const px = (x - rect.left - (rect.width - fs.w * scale) / 2) / scale;
      const py = (y - rect.top - (rect.height - fs.h * scale) / 2) / scale;
      const key = new URLSearchParams(window.craterView.currentKey());
      key.delete('cid');
      key.set('x', px.toFixed(1));
      key.set('y', py.toFixed(1));
      return (await fetch('/api/pick?' + key)).json();
    }, [cx, cy]);
    check(expected.hit === 'particle' && String(expected.id) === id, `picked id ${id} matches the server (${JSON.stringify(expected)})`);
    check(shown.includes(String(expected.generation)), 'pick shows the generation');

    check(errors.length === 0, `no page errors (${errors.join('; ')})`);

    // the picture as a person sees it
    const shot = path.join(outDir, 'view_browser.png');
    await page.screenshot({ path: shot });
    if (process.env.CRATER_UPDATE_GOLDEN === '1') {
      fs.copyFileSync(shot, golden);
      console.log(`updated ${golden}`);
    } else {
      const diff = spawnSync(crater, ['imgdiff', shot, golden, '--threshold', '16', '--tolerance', '0.02',
                                      '--diff', path.join(outDir, 'view_browser_diff.png')], { encoding: 'utf8' });
      process.stdout.write(diff.stdout || '');
      process.stdout.write(diff.stderr || '');
      check(diff.status === 0, `screenshot matches ${golden} (crater imgdiff exit ${diff.status}; see ${outDir})`);
    }

    // a live run: the timeline grows and the page follows the newest step, unless scrubbed back
    if (fixtureTool) {
      const liveDir = path.join(outDir, 'live');
      fs.rmSync(liveDir, { recursive: true, force: true });
      const grow = (args) => spawnSync(fixtureTool, [liveDir, '--count', '600', ...args], { stdio: 'inherit' });
      grow(['--steps', '2', '--unfinished']);
      live = await startServer(liveDir);
      const lp = await browser.newPage();
      lp.on('pageerror', (e) => errors.push(String(e)));
      await lp.goto(live.url);
      await frameReady(lp);
      check((await lp.textContent('#status')) === 'live', 'a live run says live');
      check((await lp.inputValue('#timeline')) === '1', 'live: the newest of 2 steps is shown');
      grow(['--first', '2', '--steps', '1', '--unfinished']);
      await lp.waitForFunction(() => document.getElementById('timeline').max === '2', null, { timeout: 15000 });
      await lp.waitForFunction(() => document.getElementById('timeline').value === '2', null, { timeout: 15000 });
      await frameReady(lp);
      check((await lp.textContent('#info-time')).startsWith('0.1 s'), 'live: follows the new step');
      await lp.focus('#timeline');
      await lp.keyboard.press('Home');
      await frameReady(lp);
      grow(['--first', '3', '--steps', '1']);
      await lp.waitForFunction(() => document.getElementById('status').textContent === 'finished', null,
                               { timeout: 15000 });
      check((await lp.getAttribute('#timeline', 'max')) === '3', 'live: the fourth step appears');
      check((await lp.inputValue('#timeline')) === '0', 'live: stays on the step scrubbed back to');
      check(errors.length === 0, `no page errors on the live run (${errors.join('; ')})`);
    }
  } catch (e) {
    const pages = browser.pages();
    if (pages.length) await pages[0].screenshot({ path: path.join(outDir, 'view_browser_failed.png') }).catch(() => {});
    throw e;
  } finally {
    await browser.close();
    server.proc.kill('SIGTERM');
    if (live) live.proc.kill('SIGTERM');
    fs.rmSync(userDir, { recursive: true, force: true });
  }
  console.log(`${passes} passed, ${failures} failed`);
  process.exit(failures ? 1 : 0);
}

main().catch((e) => {
  console.log(`FAIL: ${e.stack || e}`);
  process.exit(1);
});
