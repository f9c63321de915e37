// The view kept in the URL (after '#'), so that a link shows the same thing: the source, the
// crosshair voxel, the hidden entries, the 3-D camera. Written with replaceState on every change.

export function readState() {
  const p = new URLSearchParams(location.hash.slice(1));
  const nums = (k) => (p.get(k) || '').split(',').filter((s) => s !== '').map(Number);
  const cross = nums('at');
  const cam = nums('camera');
  return {
    source: p.get('source') || '',
    at: cross.length === 3 && cross.every(Number.isFinite) ? cross : null,
    hidden: (p.get('hidden') || '').split(',').filter((s) => s !== ''),
    camera: cam.length === 3 && cam.every(Number.isFinite) ? {azimuth: cam[0], elevation: cam[1], distance: cam[2]} : null,
  };
}

export function writeState(s) {
  const p = new URLSearchParams();
  if (s.source) p.set('source', s.source);
  if (s.at) p.set('at', s.at.join(','));
  if (s.hidden.length) p.set('hidden', s.hidden.join(','));
  if (s.camera) p.set('camera', [s.camera.azimuth, s.camera.elevation, s.camera.distance].map((v) => +v.toFixed(2)).join(','));
  history.replaceState(null, '', '#' + p.toString().replace(/%2C/g, ','));
}
