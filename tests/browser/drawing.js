// What the specs do with the slice views as a curator does it: find where a voxel of a slice is
// on the screen, and draw polygons, lassos and brush strokes there with the mouse.

/** The page point of slice coordinates (u, v) on the view of `axis`. */
async function pagePoint(page, axis, u, v) {
  return page.evaluate(([axis, u, v]) => {
    const s = window.workbench.slices.find((s) => s.axis === axis);
    const [x, y] = s.toCanvas(u, v);
    const r = s.canvas.getBoundingClientRect();
    return [r.left + x / s.canvas.width * r.width, r.top + y / s.canvas.height * r.height];
  }, [axis, u, v]);
}

async function tool(page, name) {
  await page.click(`#tools button[data-tool="${name}"]`);
}

/** A polygon by its vertices, closed with Enter. */
async function polygon(page, axis, points) {
  await tool(page, 'polygon');
  for (const [u, v] of points) {
    const [x, y] = await pagePoint(page, axis, u, v);
    await page.mouse.click(x, y);
  }
  await page.keyboard.press('Enter');
}

/** A drag through the points with the lasso or the brush. */
async function drag(page, name, axis, points) {
  await tool(page, name);
  let [x, y] = await pagePoint(page, axis, ...points[0]);
  await page.mouse.move(x, y);
  await page.mouse.down();
  for (const p of points.slice(1)) {
    [x, y] = await pagePoint(page, axis, ...p);
    await page.mouse.move(x, y, {steps: 4});
  }
  await page.mouse.up();
}

/**
 * Waits for a preview drawn after `after` that is of the recipe and slices as they are now (not
 * one that was on its way before the last change), and gives its voxels per axis.
 */
async function previewVoxels(page, after) {
  await page.waitForFunction((n) => Number(document.body.dataset.preview || 0) > n &&
                                    window.workbench.curator.previewIsCurrent(), after);
  return page.evaluate(() => Object.fromEntries(Object.entries(window.workbench.curator.overlays).map(([a, o]) => [a, o.voxels])));
}

const previewCount = (page) => page.evaluate(() => Number(document.body.dataset.preview || 0));

module.exports = {pagePoint, tool, polygon, drag, previewVoxels, previewCount};
