// The workbench as a teacher and a curator use it: three linked slice views stepped with the
// keyboard and moved by clicks, the entry browser's visibility, the 3-D view, and the view kept
// in the URL so that a link opens the same view.
const {test, expect} = require('@playwright/test');

const slice = (page, axis) => page.locator(`figure.slice[data-axis="${axis}"]`);

test('three linked slices, stepped by the keyboard and moved by a click', async ({page}) => {
  await page.goto('/#source=rgb');
  for (const axis of ['z', 'y', 'x']) await expect(slice(page, axis)).toHaveAttribute('data-slice', /\d+/);
  await expect(slice(page, 'z')).toHaveAttribute('data-slice', '64');  // the middle of 128
  await slice(page, 'z').hover();
  await page.keyboard.press('ArrowUp');
  await expect(slice(page, 'z')).toHaveAttribute('data-slice', '65');
  await page.keyboard.press('PageDown');
  await expect(slice(page, 'z')).toHaveAttribute('data-slice', '55');
  await expect(page).toHaveURL(/at=96,96,55/);
  // A click on the coronal slice (x across, z up) moves x and z: the axial slice follows.
  const box = await slice(page, 'y').locator('canvas').boundingBox();
  await page.mouse.click(box.x + box.width * 0.25, box.y + box.height * 0.25);
  // The upper quarter is superior: z near 3/4 of 128.
  await expect.poll(async () => Number(await slice(page, 'z').getAttribute('data-slice'))).toBeGreaterThan(85);
  const z = Number(await slice(page, 'z').getAttribute('data-slice'));
  await expect(page.locator('#voxel')).toContainText(`, ${z}) =`);
});

test('entries shown in 3-D, hidden by their box, and the view restored from its link', async ({page}) => {
  await page.goto('/#source=rgb');
  const canvas = page.locator('#view3d canvas');
  await expect(canvas).toHaveAttribute('data-frame', 'rested', {timeout: 30000});
  await page.locator('input[data-entry="skin"]').uncheck();
  await page.locator('input[data-entry="fat"]').uncheck();
  await expect(page).toHaveURL(/hidden=(skin,fat|fat,skin)/);
  // Orbit: a drag changes the camera, a small frame comes first, then the full one.
  const b = await canvas.boundingBox();
  await page.mouse.move(b.x + b.width / 2, b.y + b.height / 2);
  await page.mouse.down();
  await page.mouse.move(b.x + b.width / 2 + 60, b.y + b.height / 2, {steps: 4});
  await page.mouse.up();
  await expect(page).toHaveURL(/camera=30,20,1.6/);
  await expect(canvas).toHaveAttribute('data-frame', 'rested', {timeout: 30000});
  const url = page.url();
  const image = await canvas.screenshot();
  // The same link in a new page: the same boxes, the same camera, the same image.
  const again = await page.context().newPage();
  await again.goto(url);
  await expect(again.locator('input[data-entry="skin"]')).not.toBeChecked();
  await expect(again.locator('input[data-entry="liver"]')).toBeChecked();
  await expect(again.locator('#view3d canvas')).toHaveAttribute('data-frame', 'rested', {timeout: 30000});
  expect(await again.locator('#view3d canvas').screenshot()).toEqual(image);
});
