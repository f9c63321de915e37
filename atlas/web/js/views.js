// The 3-D view's cameras as geometry: the orbit camera (azimuth and elevation around a target,
// the volume's centre plus a pan offset, at a distance in multiples of the volume's size), the
// endoscopic camera (an eye inside the volume with a heading: yaw about +z, pitch up or down), and
// the six named anatomical views. World millimetres, +x patient left, +y posterior, +z superior.
// Azimuth 0 looks from the front (the eye anterior, at -y); azimuth 90 from the patient's left.
// Each camera becomes the scene's eye, look_at and up (schema/scene.schema.json), and gives the
// screen's right and up directions and its millimetres per pixel, for panning and dragging cuts.
import {fix} from './state.js';

export const ORBIT_FOV = 36;
export const ENDO_FOV = 70;

/** The named views as orbit angles [azimuth, elevation]. */
export const NAMED_VIEWS = {
  anterior: [0, 0], posterior: [180, 0], left: [90, 0], right: [-90, 0], superior: [0, 90], inferior: [0, -90],
};

const RAD = Math.PI / 180;
export const add = (a, b) => a.map((v, i) => v + b[i]);
export const scale = (a, s) => a.map((v) => v * s);
export const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
export const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
export const normalise = (a) => scale(a, 1 / Math.hypot(...a));

/** The source's centre in world mm and its largest extent in mm. */
export function volumeFrame(src) {
  const m = src.worldFromVoxel;
  const c = [0, 1, 2].map((a) => (src.dims[a] - 1) / 2);
  const centre = [0, 1, 2].map((r) => m[r][0] * c[0] + m[r][1] * c[1] + m[r][2] * c[2] + m[r][3]);
  const extent = Math.max(...[0, 1, 2].map((a) => src.dims[a] * src.geometry.spacing[a]));
  return {centre, extent};
}

export function worldFromVoxel(src, v) {
  const m = src.worldFromVoxel;
  return [0, 1, 2].map((r) => m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2] + m[r][3]);
}

/** The voxel nearest a world point (rounded, unclamped): the inverse of worldFromVoxel. */
export function voxelFromWorld(src, p) {
  const m = src.worldFromVoxel;
  const a = [0, 1, 2].map((r) => [m[r][0], m[r][1], m[r][2]]);
  const b = [0, 1, 2].map((r) => p[r] - m[r][3]);
  const det = dot(a[0], cross(a[1], a[2]));
  // Cramer's rule on the 3x3 part.
  const col = (i, vec) => a.map((row, r) => row.map((x, c) => (c === i ? vec[r] : x)));
  const d3 = (q) => dot(q[0], cross(q[1], q[2]));
  return [0, 1, 2].map((i) => Math.round(d3(col(i, b)) / det));
}

/** The world box of the source's voxel centres: [[x0, y0, z0], [x1, y1, z1]]. */
export function volumeBounds(src) {
  const corners = [];
  for (const i of [0, src.dims[0] - 1]) for (const j of [0, src.dims[1] - 1]) for (const k of [0, src.dims[2] - 1]) corners.push(worldFromVoxel(src, [i, j, k]));
  return [0, 1].map((hi) => [0, 1, 2].map((a) => (hi ? Math.max : Math.min)(...corners.map((c) => c[a]))));
}

/** The orbit camera's eye, target, up and field of view. */
export function orbitCamera(src, cam) {
  const {centre, extent} = volumeFrame(src);
  const az = cam.azimuth * RAD, el = cam.elevation * RAD;
  const d = cam.distance * extent;
  const target = add(centre, cam.pan);
  const out = [Math.cos(el) * Math.sin(az), -Math.cos(el) * Math.cos(az), Math.sin(el)];
  // Up is perpendicular to the line of sight, so that the poles (elevation +-90) are views too.
  const up = [-Math.sin(el) * Math.sin(az), Math.sin(el) * Math.cos(az), Math.cos(el)];
  return {eye: add(target, scale(out, d)), target, up, fov: ORBIT_FOV, distance: d};
}

export function endoForward(endo) {
  const y = endo.yaw * RAD, p = endo.pitch * RAD;
  return [Math.sin(y) * Math.cos(p), Math.cos(y) * Math.cos(p), Math.sin(p)];
}

export function endoUp(endo) {
  const y = endo.yaw * RAD, p = endo.pitch * RAD;
  return [-Math.sin(y) * Math.sin(p), -Math.cos(y) * Math.sin(p), Math.cos(p)];
}

/** The endoscope's eye, a target 10 mm ahead, up and field of view. */
export function endoCamera(endo) {
  return {eye: endo.eye, target: add(endo.eye, scale(endoForward(endo), 10)), up: endoUp(endo), fov: ENDO_FOV, distance: 10};
}

/** An endoscope at a world point looking where the orbit camera looks. */
export function endoFromOrbit(cam, eye) {
  return {eye: eye.map((v) => fix(v)), yaw: fix(-cam.azimuth, 1), pitch: fix(Math.max(-89, Math.min(89, -cam.elevation)), 1)};
}

/** The camera's screen basis: right and up unit vectors and millimetres per pixel at the target. */
export function screenBasis(c, pixelsHigh) {
  const forward = normalise(add(c.target, scale(c.eye, -1)));
  const right = normalise(cross(forward, c.up));
  const up = cross(right, forward);
  const mmPerPixel = 2 * c.distance * Math.tan(c.fov * RAD / 2) / pixelsHigh;
  return {forward, right, up, mmPerPixel};
}

/** The scene's camera (schema/scene.schema.json) for a camera from orbitCamera or endoCamera. */
export function sceneCamera(c) {
  const r = (v) => v.map((x) => fix(x, 4));
  return {projection: 'perspective', eye: r(c.eye), look_at: r(c.target), up: r(c.up), fov_deg: c.fov};
}
