// Plane geometry of what curators draw, in slice coordinates (voxel centres at integers, as the
// recipe's polygons): a freehand path thinned to the points that matter, and a brush stroke
// (disks of a radius along a path) turned into the polygon around the voxels it covers, so that
// a brushed sample is an outline like any other and replays the same.

/** The path without points closer than `min` to the previous kept one. */
export function thin(points, min = 0.75) {
  const out = [];
  for (const p of points) {
    const q = out[out.length - 1];
    if (!q || Math.hypot(p[0] - q[0], p[1] - q[1]) >= min) out.push(p);
  }
  return out;
}

/** Twice the signed area of a polygon. */
export function area2(poly) {
  let a = 0;
  for (let i = 0; i < poly.length; ++i) {
    const [x0, y0] = poly[i], [x1, y1] = poly[(i + 1) % poly.length];
    a += x0 * y1 - x1 * y0;
  }
  return a;
}

function distanceToSegment(px, py, a, b) {
  const dx = b[0] - a[0], dy = b[1] - a[1];
  const len2 = dx * dx + dy * dy;
  const t = len2 === 0 ? 0 : Math.max(0, Math.min(1, ((px - a[0]) * dx + (py - a[1]) * dy) / len2));
  return Math.hypot(px - a[0] - t * dx, py - a[1] - t * dy);
}

/** The voxels (integer [u, v]) whose centres lie within `radius` of the path. */
export function brushVoxels(points, radius) {
  const us = points.map((p) => p[0]), vs = points.map((p) => p[1]);
  const u0 = Math.floor(Math.min(...us) - radius), u1 = Math.ceil(Math.max(...us) + radius);
  const v0 = Math.floor(Math.min(...vs) - radius), v1 = Math.ceil(Math.max(...vs) + radius);
  const out = [];
  for (let v = v0; v <= v1; ++v) {
    for (let u = u0; u <= u1; ++u) {
      let d = Infinity;
      if (points.length === 1) d = Math.hypot(u - points[0][0], v - points[0][1]);
      for (let i = 0; i + 1 < points.length && d > radius; ++i) d = Math.min(d, distanceToSegment(u, v, points[i], points[i + 1]));
      if (d <= radius) out.push([u, v]);
    }
  }
  return out;
}

/**
 * The outer boundary of a set of voxels along voxel edges (corners at half-integers), as a
 * polygon without collinear vertices: of the loops that bound the set, the one of largest area
 * (holes are filled; of two parts that touch only at a corner, the larger is kept). Null when
 * the set is empty.
 */
export function outlineOfVoxels(voxels) {
  if (voxels.length === 0) return null;
  const key = (u, v) => `${u},${v}`;
  const set = new Set(voxels.map(([u, v]) => key(u, v)));
  const has = (u, v) => set.has(key(u, v));
  // Directed edges with the set on their right (y down): corner (u, v) is the top-left corner
  // of voxel (u, v).
  const edges = new Map();  // start corner -> [end corners]
  const add = (a, b) => {
    const k = key(...a);
    if (!edges.has(k)) edges.set(k, []);
    edges.get(k).push(b);
  };
  for (const [u, v] of voxels) {
    if (!has(u, v - 1)) add([u, v], [u + 1, v]);
    if (!has(u + 1, v)) add([u + 1, v], [u + 1, v + 1]);
    if (!has(u, v + 1)) add([u + 1, v + 1], [u, v + 1]);
    if (!has(u - 1, v)) add([u, v + 1], [u, v]);
  }
  const loops = [];
  for (const [start, ends] of edges) {
    while (ends.length) {
      let prev = start.split(',').map(Number);
      let cur = ends.pop();
      const loop = [prev];
      while (key(...cur) !== start) {
        loop.push(cur);
        const next = edges.get(key(...cur));
        // At a corner two voxels share diagonally, turn right (towards the set): the parts
        // come apart instead of touching.
        const din = [cur[0] - prev[0], cur[1] - prev[1]];
        let pick = 0;
        if (next.length > 1) {
          const right = [-din[1], din[0]];
          const i = next.findIndex((n) => n[0] - cur[0] === right[0] && n[1] - cur[1] === right[1]);
          pick = i >= 0 ? i : 0;
        }
        prev = cur;
        cur = next.splice(pick, 1)[0];
      }
      loops.push(loop);
    }
  }
  loops.sort((a, b) => Math.abs(area2(b)) - Math.abs(area2(a)));
  const loop = loops[0];
  // Drop the corners where the boundary goes straight on.
  const n = loop.length;
  const corners = loop.filter((p, i) => {
    const a = loop[(i + n - 1) % n], b = loop[(i + 1) % n];
    return (p[0] - a[0]) * (b[1] - p[1]) - (p[1] - a[1]) * (b[0] - p[0]) !== 0;
  });
  return corners.map(([u, v]) => [u - 0.5, v - 0.5]);
}

/** The polygon around the voxels a brush stroke covers. */
export function brushOutline(points, radius) {
  return outlineOfVoxels(brushVoxels(points, radius));
}

/** Whether point (x, y) is inside the polygon (even-odd). */
export function inside(poly, x, y) {
  let c = false;
  for (let i = 0, j = poly.length - 1; i < poly.length; j = i++) {
    const [xi, yi] = poly[i], [xj, yj] = poly[j];
    if ((yi > y) !== (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi) c = !c;
  }
  return c;
}
