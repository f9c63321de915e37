// The curator's scenarios of the workbench on the demo atlas (the phantom): outline samples with
// the polygon, the lasso and the brush, move f and see the overlay change, clean up with steps,
// run the whole volume, commit and find the entry, with the CLI's hash for the same recipe; two
// pages committing to one entry; bad input refused in the page. Screenshots are kept with the
// results and compared with the goldens beside this file (tests/browser/curator.spec.js-snapshots).
const {test, expect} = require('@playwright/test');
const {execFileSync} = require('child_process');
const fs = require('fs');
const path = require('path');
const {pagePoint, tool, polygon, drag, previewVoxels, previewCount} = require('./drawing');

const dir = process.env.CRYOATLAS_BROWSER_DIR;
const atlas = path.join(dir, 'd', 'atlas');
const screens = path.join(dir, 'screens');
fs.mkdirSync(screens, {recursive: true});

// The left kidney of the phantom is around voxel (148, 111, 47).
const KIDNEY = '/#source=rgb&at=148,111,47';
const square = (u, v, r) => [[u - r, v - r], [u + r, v - r], [u + r, v + r], [u - r, v + r]];

async function open(page, url = KIDNEY) {
  await page.goto(url);
  await expect(page.locator('figure.slice[data-axis="z"]')).toHaveAttribute('data-slice', '47');
  await expect(page.locator('#cur-message')).toContainText('a new recipe');
}

async function stepAxial(page, key, times) {
  await page.locator('figure.slice[data-axis="z"]').hover();
  for (let i = 0; i < times; ++i) await page.keyboard.press(key);
}

test('scenario 1: the curator outlines, moves f, cleans up, runs, commits; the hash is the CLI\'s', async ({page}) => {
  await open(page);
  const outlines = page.locator('#outlines li');
  // Three outlines, one per tool: a polygon on z 47, a lasso on z 40, a brush on the coronal view.
  let n = await previewCount(page);
  await polygon(page, 'z', square(148, 111, 2.5));
  await expect(outlines).toHaveCount(1);
  const first = await previewVoxels(page, n);
  expect(first.z).toBeGreaterThan(0);
  await tool(page, 'navigate');
  await stepAxial(page, 'ArrowDown', 7);
  await expect(page.locator('figure.slice[data-axis="z"]')).toHaveAttribute('data-slice', '40');
  await drag(page, 'lasso', 'z', [[144, 109], [149, 109], [149, 114], [144, 114], [144, 110]]);
  await expect(outlines).toHaveCount(2);
  await drag(page, 'brush', 'y', [[146, 53], [149, 54], [151, 55]]);
  await expect(outlines).toHaveCount(3);
  await expect(page.locator('#outlines li').nth(2)).toContainText('y 111');
  // The scatter plot shows kept triples and an ellipse; the pointer's distance is given.
  await expect(page.locator('#classes li').first()).toContainText(/\d+ kept, \d+ rejected/);
  const [px, py] = await pagePoint(page, 'z', 147, 111);
  await page.mouse.move(px, py);
  await expect(page.locator('#scatter .cursor')).toContainText(/class 1: d = \d+\.\d\d, (inside|outside)/);

  // f: a tighter fit classifies fewer voxels on the visible slices, live.
  n = await previewCount(page);
  await page.locator('#f-number').fill('4');
  await page.locator('#f-number').press('Enter');
  const wide = await previewVoxels(page, n);
  n = await previewCount(page);
  await page.locator('#f-number').fill('1.2');
  await page.locator('#f-number').press('Enter');
  const tight = await previewVoxels(page, n);
  expect(tight.z).toBeLessThan(wide.z);
  await expect(page.locator('#undo')).toHaveText('undo f 4 -> 1.2');
  await page.click('#undo');
  await expect(page.locator('#redo')).toHaveText('redo f 4 -> 1.2');
  await expect(page.locator('#f-number')).toHaveValue('4');
  n = await previewCount(page);
  await page.locator('#f-number').fill('2');
  await page.locator('#f-number').press('Enter');
  await previewVoxels(page, n);

  // Clean up: open, then keep the component under the crosshair.
  await page.selectOption('#step-op', 'open');
  await page.click('#step-add');
  await page.selectOption('#step-op', 'components');
  await page.click('#step-add');
  await stepAxial(page, 'ArrowUp', 7);
  await expect(page.locator('figure.slice[data-axis="z"]')).toHaveAttribute('data-slice', '47');
  n = await previewCount(page);
  await page.locator('#steps li[data-op="components"] .step-crosshair').click();
  await expect(page.locator('#steps li[data-op="components"] .step-summary')).toHaveText('1 seed(s)');
  const cleaned = await previewVoxels(page, n);
  expect(cleaned.z).toBeGreaterThan(0);
  expect(cleaned.z).toBeLessThan(wide.z);
  expect(await page.locator('figure.slice[data-axis="z"] canvas').screenshot()).toMatchSnapshot('curator-axial.png', {maxDiffPixelRatio: 0.02});
  expect(await page.locator('#scatter .planes').screenshot()).toMatchSnapshot('curator-scatter.png', {maxDiffPixelRatio: 0.02});

  // The whole volume as a job: a voxel count and a volume per step.
  await page.click('#run');
  await expect(page.locator('#cur-message')).toContainText('ran 3 steps on the whole volume');
  await expect(page.locator('#steps li .step-result')).toHaveCount(3);
  const runHash = await page.evaluate(() => document.body.dataset.run);

  // Commit, and find it in the entry browser.
  await page.fill('#commit-name', 'kidney_left_wb');
  await page.fill('#commit-part-of', 'urinary-system');
  await page.fill('#commit-tags', 'organ, workbench');
  await page.fill('#commit-message', 'three outlines, open, the component at the kidney');
  await page.click('#commit');
  await expect(page.locator('#cur-message')).toContainText('committed kidney_left_wb@1');
  await expect(page.locator('#versions li')).toHaveCount(1);
  await page.fill('#entry-search', 'kidney_left_w*');
  await page.press('#entry-search', 'Enter');
  await expect(page.locator('#entries li[data-name="liver"]')).toHaveCount(0);
  await expect(page.locator('input[data-entry="kidney_left_wb"]')).toBeVisible();
  await expect(page.locator('#view3d canvas')).toHaveAttribute('data-frame', 'rested', {timeout: 30000});
  await page.screenshot({path: path.join(screens, 'curator.png')});

  // The CLI's hash for the same recipe.
  const entry = await (await page.request.get('/api/entries/kidney_left_wb')).json();
  expect(entry.maskHash).toBe(runHash);
  const recipeFile = path.join(dir, 'kidney_left_wb.recipe.json');
  fs.writeFileSync(recipeFile, JSON.stringify(entry.recipe));
  const cli = JSON.parse(execFileSync(process.env.CRYOATLAS_BINARY, ['segment', atlas, '--recipe', recipeFile, '--json', '--quiet']));
  expect(cli.hash).toBe(entry.maskHash);
});

test('scenario 3: two pages commit to one entry; the second rebases; nothing is lost', async ({browser}) => {
  const a = await browser.newPage(), b = await browser.newPage();
  for (const p of [a, b]) {
    await open(p);
    await p.fill('#curate-entry', 'kidney_right');
    await p.click('#curate-open');
    await expect(p.locator('#cur-message')).toContainText('curating kidney_right from v1');
    await expect(p.locator('#commit-expect')).toHaveText('on top of v1');
  }
  // A: a wider f, committed first.
  await a.locator('#f-number').fill('2');
  await a.locator('#f-number').press('Enter');
  await a.click('#commit');
  await expect(a.locator('#cur-message')).toContainText('committed kidney_right@2');
  // B: one more step, committed on top of v1: the conflict.
  await b.selectOption('#step-op', 'fill-holes');
  await b.click('#step-add');
  await b.click('#commit');
  const dialog = b.locator('#conflict');
  await expect(dialog).toBeVisible();
  await expect(dialog.locator('#conflict-text')).toContainText('kidney_right is at v2');
  await expect(dialog.locator('#conflict-diff')).toContainText('kidney_right@1 → kidney_right@2');
  await expect(dialog.locator('#conflict-diff')).toContainText('/f');
  await b.screenshot({path: path.join(screens, 'conflict.png')});
  await b.click('#conflict-rebase');
  await expect(b.locator('#cur-message')).toContainText('rebased onto kidney_right@2: 1 change(s) replayed');
  await expect(b.locator('#commit-expect')).toHaveText('on top of v2');
  await b.click('#commit');
  await expect(b.locator('#cur-message')).toContainText('committed kidney_right@3');
  // Both changes are in v3, and every version is in the log.
  const v3 = await (await b.request.get('/api/entries/kidney_right?version=3')).json();
  expect(v3.recipe.steps[0].ellipsoids.classes[0].f).toBe(2);
  expect(v3.recipe.steps.map((s) => s.op)).toContain('fill-holes');
  const log = await (await b.request.get('/api/entries/kidney_right/log')).json();
  expect(log.versions.map((v) => v.version)).toEqual([3, 2, 1]);
  await expect(b.locator('#versions li')).toHaveCount(3);
  // The history shows v2 -> v3 as an overlay.
  await b.locator('#versions li[data-version="3"] .version-diff').click();
  await expect(b.locator('#diff-text')).toContainText('kidney_right@2 → kidney_right@3');
  await b.mouse.move(0, 0);  // no pointer over the slices
  expect(await b.locator('figure.slice[data-axis="z"] canvas').screenshot()).toMatchSnapshot('conflict-diff-axial.png', {maxDiffPixelRatio: 0.02});
});

test('scenario 4: bad input is a message in the page and commits nothing', async ({page}) => {
  await open(page);
  const before = (await (await page.request.get('/api/entries')).json()).entries.length;
  // An outline of two points.
  await polygon(page, 'z', [[146, 109], [150, 113]]);
  await expect(page.locator('#cur-message')).toHaveText('an outline needs at least 3 points; this one has 2');
  await expect(page.locator('#outlines li')).toHaveCount(0);
  // f = 0.
  await polygon(page, 'z', square(148, 111, 2.5));
  await expect(page.locator('#outlines li')).toHaveCount(1);
  await page.locator('#f-number').fill('0');
  await page.locator('#f-number').press('Enter');
  await expect(page.locator('#cur-message')).toContainText('f must be a number above 0');
  await expect(page.locator('#f-number')).toHaveValue('2.5');
  // A radius of -1: the API refuses the recipe, and the page says where.
  await page.selectOption('#step-op', 'open');
  await page.click('#step-add');
  await page.locator('#steps li[data-op="open"] input[name="radius"]').fill('-1');
  await page.locator('#steps li[data-op="open"] input[name="radius"]').press('Enter');
  await expect(page.locator('#cur-message')).toContainText('radius');
  await expect(page.locator('#cur-message')).toContainText('/steps/1');
  await expect(page.locator('#steps li[data-op="open"]')).toHaveClass(/invalid/);
  await page.fill('#commit-name', 'bad_entry');
  await page.click('#commit');
  await expect(page.locator('#cur-message')).toContainText('radius');
  await page.screenshot({path: path.join(screens, 'bad-input.png')});
  expect(await page.locator('figure.slice[data-axis="z"] canvas').screenshot()).toMatchSnapshot('bad-input-axial.png', {maxDiffPixelRatio: 0.02});
  expect((await page.request.get('/api/entries/bad_entry')).status()).toBe(404);
  expect((await (await page.request.get('/api/entries')).json()).entries.length).toBe(before);
});

test('corrections, key slices, undo of a deletion, and the atlas\'s replay', async ({page}) => {
  await open(page);
  let n = await previewCount(page);
  await polygon(page, 'z', square(148, 111, 2.5));
  await page.selectOption('#step-op', 'components');
  await page.click('#step-add');
  await page.locator('#steps li[data-op="components"] .step-crosshair').click();
  const base = await previewVoxels(page, n);
  // A polygon added by hand: an edit step, more voxels on its slice.
  await page.selectOption('#tool-target', 'add');
  n = await previewCount(page);
  // Vertices half-way between voxel centres: the square covers 8 x 8 voxels, wherever within a
  // third of a voxel the mouse lands.
  await polygon(page, 'z', square(120.5, 60.5, 4));
  await expect(page.locator('#steps li[data-op="edit"] .step-summary')).toHaveText('polygon on z 47');
  const added = await previewVoxels(page, n);
  expect(added.z).toBe(base.z + 64);
  // A 2-D brush that removes: another edit step, fewer voxels.
  await page.selectOption('#tool-target', 'remove');
  n = await previewCount(page);
  await drag(page, 'brush', 'z', [[118, 58], [122, 62]]);
  await expect(page.locator('#steps li[data-op="edit"]').nth(1).locator('.step-summary')).toContainText('brush');
  expect((await previewVoxels(page, n)).z).toBeLessThan(added.z);
  // Key slices on z 40 and z 54: one fill-between-slices step with both.
  await page.selectOption('#tool-target', 'keys');
  await tool(page, 'navigate');
  await stepAxial(page, 'ArrowDown', 7);
  await expect(page.locator('figure.slice[data-axis="z"]')).toHaveAttribute('data-slice', '40');
  await polygon(page, 'z', square(60, 40, 3));
  await tool(page, 'navigate');
  await stepAxial(page, 'ArrowUp', 14);
  await expect(page.locator('figure.slice[data-axis="z"]')).toHaveAttribute('data-slice', '54');
  await polygon(page, 'z', square(60, 40, 3));
  await expect(page.locator('#steps li[data-op="fill-between-slices"] .step-summary')).toHaveText('2 key outline(s)');
  const recipe = await page.evaluate(() => window.workbench.curator.recipe);
  expect(recipe.steps.map((s) => s.op)).toEqual(['classify', 'components', 'edit', 'edit', 'fill-between-slices']);
  // Undo and redo of a deletion, by its label.
  await page.selectOption('#tool-target', 'sample');
  await page.locator('#outlines li .outline-delete').first().click();
  await expect(page.locator('#outlines li')).toHaveCount(0);
  await expect(page.locator('#undo')).toHaveText('undo outline 1 deleted');
  await page.click('#undo');
  await expect(page.locator('#outlines li')).toHaveCount(1);
  await expect(page.locator('#redo')).toHaveText('redo outline 1 deleted');
  // The atlas replays bit for bit.
  await page.click('#replay');
  await expect(page.locator('#replay-status')).toHaveAttribute('data-state', 'identical', {timeout: 60000});
  await expect(page.locator('#replay-status')).toContainText(/(\d+) of \1 versions replay bit-identical/);
});
