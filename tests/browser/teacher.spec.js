// The workbench as a teacher uses it (scenario 2 of the workbench's issue): choose the urinary
// system in the part-of tree, add a cut plane and drag it, orbit and pan, copy the link and open it
// in a new page: the same image. Also: colours and opacities kept in the link, a bad name glob
// reported, a named view and a saved one, the endoscope moved by the keyboard, and the downloads
// (seg.nrrd, glTF, Save PNG).
const fs = require('fs');
const path = require('path');
const {test, expect} = require('@playwright/test');

test.use({viewport: {width: 1280, height: 800}});

const view = (page) => page.locator('#view3d canvas');
const rested = (page) => expect(view(page)).toHaveAttribute('data-frame', 'rested', {timeout: 20000});
const box = (page, name) => page.locator(`input[type=checkbox][data-entry="${name}"]`);

/** A drag on the 3-D view by (dx, dy) pixels from its centre, in 4 steps. */
async function dragView(page, dx, dy, button = 'left') {
  const b = await view(page).boundingBox();
  await page.mouse.move(b.x + b.width / 2, b.y + b.height / 2);
  await page.mouse.down({button});
  await page.mouse.move(b.x + b.width / 2 + dx, b.y + b.height / 2 + dy, {steps: 4});
  await page.mouse.up({button});
}

const canvasPng = (page) => view(page).evaluate((c) => c.toDataURL('image/png'));

/**
 * The difference of two canvas images (PNG data URLs) of the same size, computed in the page:
 * the mean absolute difference over all channels (0..255) and the fraction of pixels with some
 * channel more than 16 apart.
 */
async function difference(page, a, b) {
  return page.evaluate(async ([a, b]) => {
    const pixels = async (url) => {
      const img = new Image();
      img.src = url;
      await img.decode();
      const c = document.createElement('canvas');
      c.width = img.width;
      c.height = img.height;
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      return g.getImageData(0, 0, c.width, c.height).data;
    };
    const [p, q] = [await pixels(a), await pixels(b)];
    if (p.length !== q.length) return {mean: 255, far: 1};
    let sum = 0, far = 0;
    for (let i = 0; i < p.length; i += 4) {
      let worst = 0;
      for (let k = 0; k < 3; k++) { const d = Math.abs(p[i + k] - q[i + k]); sum += d; worst = Math.max(worst, d); }
      if (worst > 16) far++;
    }
    return {mean: sum / (p.length / 4 * 3), far: far / (p.length / 4)};
  }, [a, b]);
}

// The same link renders the same scene, so the images should be equal; the tolerance allows for
// JPEG decoding differences only: a mean difference of at most 1 level in 255 and at most 0.5 %
// of the pixels more than 16 levels apart.
const TOLERANCE = {mean: 1, far: 0.005};

test('scenario 2: the urinary system, a cut plane, an orbit; the link opens the same image', async ({page}) => {
  await page.goto('/#source=rgb');
  await rested(page);
  // Choose the urinary system: nothing shown, then the group's box shows its whole subtree.
  await page.locator('#entries-none').click();
  await expect(view(page)).toHaveAttribute('data-frame', 'empty');
  await box(page, 'urinary-system').check();
  for (const e of ['kidney_left', 'kidney_left_medulla', 'kidney_right']) await expect(box(page, e)).toBeChecked();
  await expect(box(page, 'liver')).not.toBeChecked();
  // Whatever the atlas holds under the group now (other specs commit into it too).
  const under = (await (await page.request.get('/api/entries?under=urinary-system')).json()).entries
    .filter((e) => e.kind === 'mask').map((e) => e.entry).sort();
  expect(under).toEqual(expect.arrayContaining(['kidney_left', 'kidney_left_medulla', 'kidney_right']));
  expect((await page.evaluate(() => workbench.visibleEntries())).sort()).toEqual(under);
  // The part-of tree collapses and opens again.
  const twisty = page.locator('li[data-name="urinary-system"] > .entry-line > .twisty');
  await twisty.click();
  await expect(box(page, 'kidney_right')).toBeHidden();
  await twisty.click();
  await expect(box(page, 'kidney_right')).toBeVisible();
  // A cut plane across y through the crosshair, removing the side toward the eye (anterior).
  await page.locator('button[data-cut="y"]').click();
  await expect(page).toHaveURL(/cut=y%3C0\.42/);
  await rested(page);
  // Alt-drag moves the cut: dragging up pushes it away from the eye, into the kidneys (y from
  // 9 to 28 mm), whose cut faces then show their raw colours.
  await page.keyboard.down('Alt');
  // A tenth of the view's height: the millimetres per pixel scale with the view's size.
  await dragView(page, 0, -Math.round((await view(page).boundingBox()).height / 10));
  await page.keyboard.up('Alt');
  const cut = await page.evaluate(() => workbench.cuts[0]);
  expect(cut.axis).toBe('y');
  expect(cut.mm).toBeGreaterThan(10);
  expect(cut.mm).toBeLessThan(25);
  await expect(page.locator('#cuts li .cut-label')).toContainText(`removes y < ${cut.mm.toFixed(1)} mm`);
  // Orbit, then pan with Shift-drag.
  await dragView(page, 60, 20);
  await expect(page).toHaveURL(/camera=30,30,1.6/);
  await page.keyboard.down('Shift');
  await dragView(page, -40, 0);
  await page.keyboard.up('Shift');
  await expect(page).toHaveURL(/pan=-?\d/);
  // Zoom in: three wheel steps toward the target.
  const b = await view(page).boundingBox();
  await page.mouse.move(b.x + b.width / 2, b.y + b.height / 2);
  for (let i = 0; i < 3; i++) await page.mouse.wheel(0, -100);
  await expect(page).toHaveURL(/camera=30,30,1.203(&|$)/);
  await rested(page);
  await expect(page.locator('#status')).toHaveText('');
  const url = page.url();
  const image = await canvasPng(page);
  const screens = path.join(process.env.CRYOATLAS_BROWSER_DIR, 'screens');
  fs.mkdirSync(screens, {recursive: true});
  await page.evaluate(() => window.scrollTo(0, document.body.scrollHeight));  // the 3-D view in sight
  expect(await view(page).screenshot()).toMatchSnapshot('teacher-3d.png', {maxDiffPixelRatio: 0.02});
  await page.screenshot({path: path.join(screens, 'teacher.png')});

  // The link in a new page: the same entries, cut and camera, and the same image.
  const again = await page.context().newPage();
  await again.goto(url);
  await rested(again);
  await expect(box(again, 'urinary-system')).toBeChecked();
  await expect(box(again, 'liver')).not.toBeChecked();
  expect(await again.evaluate(() => workbench.cuts)).toEqual([cut]);
  const d = await difference(again, image, await canvasPng(again));
  expect(d.mean).toBeLessThanOrEqual(TOLERANCE.mean);
  expect(d.far).toBeLessThanOrEqual(TOLERANCE.far);
  // And a different view is not within the tolerance: the comparison sees a change.
  await again.locator('button[data-view="posterior"]').click();
  await rested(again);
  const other = await difference(again, image, await canvasPng(again));
  expect(other.mean).toBeGreaterThan(TOLERANCE.mean);
});

test('colour and opacity per entry in the link, texture again, a bad glob reported', async ({page}) => {
  await page.goto('/#source=rgb&under=urinary-system');
  await rested(page);
  await expect(page.locator('#entry-under')).toHaveValue('urinary-system');
  await expect(box(page, 'liver')).toHaveCount(0);
  const colour = page.locator('input.entry-colour[data-style-of="kidney_right"]');
  await colour.fill('#ff0000');
  await page.locator('input.entry-opacity[data-style-of="kidney_right"]').fill('0.5');
  await expect(page).toHaveURL(/style=kidney_right:ff0000:0\.5/);
  await rested(page);
  const entry = async (p) => (await p.evaluate(() => workbench.view3d.scene(8, 8).entries)).find((e) => e.name === 'kidney_right');
  expect(await entry(page)).toEqual({name: 'kidney_right', colour: [1, 0, 0], opacity: 0.5});
  // The link keeps the style.
  const again = await page.context().newPage();
  await again.goto(page.url());
  await rested(again);
  await expect(again.locator('input.entry-colour[data-style-of="kidney_right"]')).toHaveValue('#ff0000');
  await expect(again.locator('input.entry-opacity[data-style-of="kidney_right"]')).toHaveValue('0.5');
  expect(await entry(again)).toEqual({name: 'kidney_right', colour: [1, 0, 0], opacity: 0.5});
  // Back to texture: the real tissue colour, the opacity kept.
  await page.locator('button.entry-texture[data-style-of="kidney_right"]').click();
  await expect(page).toHaveURL(/style=kidney_right:texture:0\.5/);
  expect(await entry(page)).toEqual({name: 'kidney_right', opacity: 0.5});
  // A name glob with an unclosed set is refused with a message, not an empty list.
  await page.locator('#entry-under').fill('');
  await page.locator('#entry-search').fill('kid[ney');
  await page.locator('#entry-search').press('Enter');
  await expect(page.locator('#status')).toContainText('not closed');
  await expect(page.locator('#entry-search')).toHaveClass(/invalid/);
  await page.locator('#entry-search').fill('kidney_*');
  await page.locator('#entry-search').press('Enter');
  const kidneys = (await (await page.request.get('/api/entries?name=kidney_*')).json()).entries.length;
  expect(kidneys).toBeGreaterThanOrEqual(3);
  await expect(page.locator('#status')).toContainText(`${kidneys} entries match`);
  await expect(page.locator('#entry-search')).not.toHaveClass(/invalid/);
  // An under that is not in the atlas: the server's 404 shows.
  await page.locator('#entry-under').fill('nowhere');
  await page.locator('#entry-under').press('Enter');
  await expect(page.locator('#status')).toContainText("no such entry or group");
});

test('named views and a view saved by name in the link', async ({page}) => {
  await page.goto('/#source=rgb&under=urinary-system');
  await rested(page);
  await page.locator('button[data-view="left"]').click();
  await expect(page).toHaveURL(/camera=90,0,1.6/);
  await rested(page);
  await expect(page.locator('#view3d .camera')).toHaveText('azimuth 90°, elevation 0°');
  const left = await canvasPng(page);
  await page.locator('#view-name').fill('from-left');
  await page.locator('#save-view').click();
  await expect(page).toHaveURL(/view=from-left:o:90,0,1.6,0,0,0/);
  await page.locator('button[data-view="superior"]').click();
  await expect(page).toHaveURL(/camera=0,90,1.6/);
  await rested(page);
  expect((await difference(page, left, await canvasPng(page))).mean).toBeGreaterThan(TOLERANCE.mean);
  // The saved view from a new page's link brings the left view back.
  const again = await page.context().newPage();
  await again.goto(page.url());
  await again.locator('button[data-saved-view="from-left"]').click();
  await expect(again).toHaveURL(/camera=90,0,1.6/);
  await rested(again);
  const d = await difference(again, left, await canvasPng(again));
  expect(d.mean).toBeLessThanOrEqual(TOLERANCE.mean);
  // A bad name is refused with a message.
  await again.locator('#view-name').fill('no spaces');
  await again.locator('#save-view').click();
  await expect(again.locator('#status')).toContainText("'no spaces' is not");
});

test('the endoscope: the eye at the crosshair, moved and turned by the keyboard', async ({page}) => {
  await page.goto('/#source=rgb&at=96,70,50&camera=0,0,1.6&hidden=skin,fat');
  await rested(page);
  await page.locator('#endoscope').click();
  await expect(page.locator('#endoscope')).toHaveAttribute('aria-pressed', 'true');
  // Voxel (96, 70, 50) is at world (0.42, -21.25, -12.66) mm; azimuth 0 looks along +y.
  await expect(page).toHaveURL(/endo=0\.42,-21\.25,-12\.66,0,0/);
  await rested(page);
  const before = await canvasPng(page);
  await view(page).focus();
  for (let i = 0; i < 3; i++) await page.keyboard.press('w');  // 3 x 2 mm forward, along +y
  await expect(page).toHaveURL(/endo=0\.42,-15\.25,-12\.66,0,0/);
  await page.keyboard.press('d');   // turn 5 degrees right, toward +x
  await page.keyboard.press('q');   // 2 mm up
  await expect(page).toHaveURL(/endo=0\.42,-15\.25,-10\.66,5,0/);
  // The crosshair follows the eye: 6 mm / 0.833 mm along y, 2 mm / 0.9375 mm along z.
  await expect(page).toHaveURL(/at=96,77,52/);
  await rested(page);
  expect((await difference(page, before, await canvasPng(page))).mean).toBeGreaterThan(TOLERANCE.mean);
  await expect(page.locator('#view3d .camera')).toContainText('endoscope at (0.4, -15.3, -10.7) mm, heading 5°');
  const image = await canvasPng(page);
  // The link opens in the endoscope with the same image.
  const again = await page.context().newPage();
  await again.goto(page.url());
  await rested(again);
  await expect(again.locator('#endoscope')).toHaveAttribute('aria-pressed', 'true');
  const d = await difference(again, image, await canvasPng(again));
  expect(d.mean).toBeLessThanOrEqual(TOLERANCE.mean);
  // Off again: the orbit camera as it was.
  await again.locator('#endoscope').click();
  await expect(again).not.toHaveURL(/endo=/);
});

test('downloads: the shown entries as seg.nrrd and glTF, and the view as PNG', async ({page}) => {
  await page.goto('/#source=rgb&under=urinary-system');
  await rested(page);
  const seg = page.waitForEvent('download');
  await page.locator('#download-seg').click();
  const segFile = await seg;
  expect(segFile.suggestedFilename()).toBe('urinary-system.seg.nrrd');
  const segBytes = fs.readFileSync(await segFile.path());
  expect(segBytes.subarray(0, 4).toString()).toBe('NRRD');
  expect(segBytes.toString('latin1')).toContain('kidney_left_medulla');
  // glTF holds one entry per file: the entry picked next to the link.
  await expect(page.locator('#download-note')).toHaveText('glTF: one entry per file');
  await page.locator('#gltf-entry').selectOption('kidney_right');
  const gltf = page.waitForEvent('download');
  await page.locator('#download-gltf').click();
  const gltfFile = await gltf;
  expect(gltfFile.suggestedFilename()).toBe('kidney_right.gltf');
  expect(JSON.parse(fs.readFileSync(await gltfFile.path(), 'utf8')).asset).toBeTruthy();
  // Save PNG: the view rendered at the canvas's size.
  const png = page.waitForEvent('download');
  await page.locator('#save-png').click();
  const pngFile = await png;
  expect(pngFile.suggestedFilename()).toBe('cryoatlas-urinary-system-az0-el20.png');
  const pngBytes = fs.readFileSync(await pngFile.path());
  expect(pngBytes.subarray(1, 4).toString()).toBe('PNG');
  expect([pngBytes.readUInt32BE(16), pngBytes.readUInt32BE(20)]).toEqual([384, 384]);
  // Nothing shown: the links are off and say why.
  await page.locator('#entries-none').click();
  await expect(page.locator('#download-seg')).toHaveAttribute('aria-disabled', 'true');
  await expect(page.locator('#download-note')).toHaveText('no entry shown: nothing to download');
});
