// The workbench's latencies, measured in the page with the Performance API (performance.now()
// around each update until it is drawn: Workbench.record) and printed as figures with the goals
// beside them; they are figures, not assertions (a shared machine is noisy). The slice and f
// figures are on the Visible Human colour slice stacked as a 2048 x 1216 x 30 source (the
// config ingests it when ../shared/data is there); the camera figures on the demo atlas's
// entries, at the 3-D view's size and at the goal's 1024 x 768.
const {test, expect} = require('@playwright/test');
const fs = require('fs');
const os = require('os');
const path = require('path');
const {polygon, tool, previewCount} = require('./drawing');

const GOALS = {slice: 100, preview: 150, 'frame-first': 100, 'frame-refined': 700, 'frame-refined-1024': 700};
const WHAT = {
  slice: 'slice step (Arrow key) to the new slice drawn, 2048 x 1216',
  preview: 'f change to the new overlay drawn, 3 planes of 2048 x 1216 x 30',
  'frame-first': 'camera drag to the first frame (the coarse pass: 1 pixel in 16)',
  'frame-refined': 'camera drag to the whole frame (the rest pass, after 200 ms at rest)',
  'frame-refined-1024': 'the same with the 3-D view at 1024 x 768',
};

const quantile = (xs, q) => {
  const s = [...xs].sort((a, b) => a - b);
  const i = (s.length - 1) * q, lo = Math.floor(i), hi = Math.ceil(i);
  return s[lo] + (s[hi] - s[lo]) * (i - lo);
};

test('latency: slice steps, f changes and camera frames', async ({page}) => {
  test.skip(!process.env.CRYOATLAS_VH, 'needs ../shared/data (vhf-slice/avf1432a.png) or CRYOATLAS_DATA: no Visible Human source to time');
  test.setTimeout(120000);
  const figures = {};
  const take = async (kind) => {
    const t = await page.evaluate((k) => window.workbench.timings[k] || [], kind);
    figures[kind] = t;
  };
  const reset = () => page.evaluate(() => { window.workbench.timings = {}; });

  await page.goto('/#source=vh&at=1280,760,15');
  const axial = page.locator('figure.slice[data-axis="z"]');
  await expect(axial).toHaveAttribute('data-slice', '15');
  await expect(page.locator('#cur-message')).toContainText('a new recipe');
  // Slice steps: 20, one at a time, each until drawn.
  await reset();
  await axial.hover();
  for (let i = 1; i <= 20; ++i) {
    await page.keyboard.press(i <= 10 ? 'ArrowUp' : 'ArrowDown');
    await page.waitForFunction((n) => (window.workbench.timings.slice || []).length >= n, i);
  }
  await expect(axial).toHaveAttribute('data-slice', '15');
  await take('slice');

  // f changes on an outline of fat: 16, each until its overlay is drawn.
  await polygon(page, 'z', [[1260, 740], [1300, 740], [1300, 780], [1260, 780]]);
  await expect(page.locator('#outlines li')).toHaveCount(1);
  await tool(page, 'navigate');
  await page.waitForFunction(() => (window.workbench.timings.preview || []).length >= 1);
  await reset();
  for (let i = 0; i < 16; ++i) {
    const n = await previewCount(page);
    await page.locator('#f-number').fill(String([2, 3, 2.5, 3.5][i % 4]));
    await page.locator('#f-number').press('Enter');
    await page.waitForFunction((k) => Number(document.body.dataset.preview || 0) > k, n);
  }
  await take('preview');

  // Camera drags on the demo atlas's entries: 12, each until the refined frame.
  await page.goto('about:blank');  // a new hash alone would not load the page again
  await page.goto('/#source=rgb');
  const view = page.locator('#view3d canvas');
  await expect(view).toHaveAttribute('data-frame', 'rested', {timeout: 30000});
  await reset();
  const b = await view.boundingBox();
  const orbit = async (times) => {  // drags of 30 px, each until the refined frame
    for (let i = 0; i < times; ++i) {
      await page.mouse.move(b.x + b.width / 2, b.y + b.height / 2);
      await page.mouse.down();
      await page.mouse.move(b.x + b.width / 2 + 30, b.y + b.height / 2, {steps: 1});
      await page.mouse.up();
      await expect(view).toHaveAttribute('data-frame', 'rested', {timeout: 30000});
    }
  };
  await orbit(12);
  await take('frame-first');
  await take('frame-refined');
  const size = await view.evaluate((c) => `${c.width} x ${c.height}`);
  // The goal's frame size: the view's canvas at 1024 x 768 (shown scaled in the page).
  await view.evaluate((c) => { c.width = 1024; c.height = 768; });
  await reset();
  await orbit(6);
  figures['frame-refined-1024'] = await page.evaluate(() => window.workbench.timings['frame-refined'] || []);

  const rows = Object.entries(GOALS).map(([k, goal]) => {
    const t = figures[k] || [];
    return {figure: k, what: WHAT[k], n: t.length, median: +quantile(t, 0.5).toFixed(1), p95: +quantile(t, 0.95).toFixed(1), goal};
  });
  const cpu = os.cpus()[0]?.model || 'unknown CPU';
  const report = {machine: `${cpu}, ${os.cpus().length} cores`, frame: size, rows};
  fs.writeFileSync(path.join(process.env.CRYOATLAS_BROWSER_DIR, 'latency.json'), JSON.stringify(report, null, 2));
  console.log(`\nworkbench latency (ms), ${report.machine}; 3-D frames at ${size}`);
  console.log('| figure | median | p95 | goal | n |\n|---|---|---|---|---|');
  for (const r of rows) console.log(`| ${r.what} | ${r.median} | ${r.p95} | <= ${r.goal} | ${r.n} |`);
  for (const r of rows) expect(r.n, r.figure).toBeGreaterThan(0);
});
