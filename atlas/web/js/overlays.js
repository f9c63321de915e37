// Mask overlays on a slice view: the API sends them as 8-bit PNGs (base64) of a box of the slice
// (the preview: 255 inside; the diff: 255 added, 128 removed). Here they are tinted once into a
// canvas, then drawn over the slice at their box, nearest-neighbour, at the overlay opacity.

/**
 * An overlay as {box: [u0, v0, u1, v1], image}: `png` (base64) decoded and tinted by `colours`,
 * a map from the PNG's values to [r, g, b] (values not in it are transparent). `box` defaults to
 * the whole slice ({width, height}).
 */
export async function decodeMask(png, box, colours) {
  const text = atob(png);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
  const bitmap = await createImageBitmap(new Blob([bytes], {type: 'image/png'}));
  const c = document.createElement('canvas');
  c.width = bitmap.width;
  c.height = bitmap.height;
  const g = c.getContext('2d', {willReadFrequently: true});
  g.drawImage(bitmap, 0, 0);
  const px = g.getImageData(0, 0, c.width, c.height);
  // Each grey value to an RGBA word through a table (transparent where `colours` has none);
  // canvas pixels are little-endian RGBA, so the word is (a << 24) | (b << 16) | (g << 8) | r.
  const table = new Uint32Array(256);
  for (const [value, [r, gr, b]] of Object.entries(colours)) table[Number(value)] = ((255 << 24) | (b << 16) | (gr << 8) | r) >>> 0;
  const words = new Uint32Array(px.data.buffer);
  for (let i = 0; i < words.length; ++i) words[i] = table[words[i] & 255];
  g.putImageData(px, 0, 0);
  return {box: box || [0, 0, bitmap.width, bitmap.height], image: c};
}

/** A preview overlay ({box, png}) tinted in one colour; null for an empty slice. */
export async function decodeOverlay(overlay, rgb) {
  if (!overlay || !overlay.png) return null;
  return (await decodeMask(overlay.png, overlay.box, {255: rgb})).image;
}

/** Draws `o` ({box, image}) on the view at `opacity`. */
export function drawOverlay(g, view, o, opacity) {
  if (!o.image) return;
  const [u0, v0, u1, v1] = o.box;
  const s = view.scale;
  g.save();
  g.globalAlpha = opacity;
  g.imageSmoothingEnabled = false;
  // The box's corner (u0, v0); where v is z (flipped), row 0 is drawn at the bottom, upwards.
  const [x, y] = view.toCanvas(u0 - 0.5, v0 - 0.5);
  g.translate(x, y);
  g.scale(s, view.flipped ? -s : s);
  g.drawImage(o.image, 0, 0, u1 - u0, v1 - v0);
  g.restore();
}
