// The workbench's only way to the atlas: the HTTP API of `cryoatlas serve` (schema/api.md).
// Errors come back as one JSON object {status, error, field?}; they become exceptions here.

export class ApiError extends Error {
  constructor(status, message, field, body) {
    super(message);
    this.status = status;
    this.field = field;
    this.body = body;  // the whole error object (a 409 names the version that won)
  }
}

async function failure(r) {
  let body = {};
  try { body = await r.json(); } catch { /* not JSON */ }
  return new ApiError(r.status, body.error || r.statusText, body.field, body);
}

/** The API path of a source's voxel at [x, y, z]. */
export function voxelPath(source, [x, y, z]) {
  return `/api/sources/${encodeURIComponent(source)}/voxel?x=${x}&y=${y}&z=${z}`;
}

export async function getJson(path) {
  const r = await fetch(path);
  if (!r.ok) throw await failure(r);
  return r.json();
}

export async function postJson(path, body) {
  const r = await fetch(path, {method: 'POST', headers: {'Content-Type': 'application/json'}, body: JSON.stringify(body)});
  if (!r.ok) throw await failure(r);
  return r.json();
}

/** An image from a GET or POST, decoded off the main thread. */
export async function image(path, body) {
  const r = body === undefined
    ? await fetch(path)
    : await fetch(path, {method: 'POST', headers: {'Content-Type': 'application/json'}, body: JSON.stringify(body)});
  if (!r.ok) throw await failure(r);
  return createImageBitmap(await r.blob());
}

/** The body of a GET or POST as a Blob (a file to download, an image to keep). */
export async function blob(path, body) {
  const r = body === undefined
    ? await fetch(path)
    : await fetch(path, {method: 'POST', headers: {'Content-Type': 'application/json'}, body: JSON.stringify(body)});
  if (!r.ok) throw await failure(r);
  return r.blob();
}

/** A browser download of a Blob under a file name. */
export function download(data, filename) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(data);
  a.download = filename;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}
