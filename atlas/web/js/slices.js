// Three linked slice views (axial z, coronal y, sagittal x) of one source. Each shows the slice
// through the crosshair voxel in the (u, v) layout of segment/slice_plane.h: z slices (x, y),
// y slices (x, z), x slices (y, z); coronal and sagittal slices are drawn with z up (superior at
// the top, as radiology shows them).
//
// Navigation: a click moves the crosshair (and so the other two slices); arrows step the slice
// under the pointer by one, Page Up/Down by ten, the wheel by one; Ctrl+wheel or +/- zoom about
// the pointer, a right-button drag pans, 0 resets the zoom. While a drawing tool is active
// (outline_tools.js) the left button draws instead of moving the crosshair.
//
// What is drawn over the slice comes from layers: functions (g, view) called in order after the
// image, each drawing in slice coordinates through view.toCanvas (the classified overlay, the
// outlines, the shape being drawn). Slice coordinates put voxel centres at integers, as the
// recipe's polygons do: pixel u covers [u - 0.5, u + 0.5].
import {image} from './api.js';

export const AXES = {z: ['x', 'y'], y: ['x', 'z'], x: ['y', 'z']};
export const INDEX = {x: 0, y: 1, z: 2};

export class SliceView {
  constructor(figure, workbench) {
    this.figure = figure;
    this.axis = figure.dataset.axis;
    this.canvas = figure.querySelector('canvas');
    this.label = figure.querySelector('.index');
    this.wb = workbench;
    this.bitmap = null;
    this.request = 0;
    this.zoom = 1;
    this.centre = null;  // the slice point at the canvas centre, null: the slice's centre
    this.layers = [];
    this.tool = null;    // the active drawing tool: {down(e, p), move(e, p), up(e, p)} or null
    this.pan = null;
    this.canvas.addEventListener('pointerdown', (e) => this.onDown(e));
    this.canvas.addEventListener('pointermove', (e) => this.onMove(e));
    this.canvas.addEventListener('pointerup', (e) => this.onUp(e));
    this.canvas.addEventListener('dblclick', (e) => this.tool?.dblclick?.(e, this.toSlice(e)));
    this.canvas.addEventListener('contextmenu', (e) => e.preventDefault());
    this.canvas.addEventListener('wheel', (e) => this.onWheel(e), {passive: false});
    figure.tabIndex = 0;
    figure.addEventListener('keydown', (e) => this.onKey(e));
    figure.addEventListener('mouseenter', () => figure.focus({preventScroll: true}));
    new ResizeObserver(() => this.draw()).observe(this.canvas);
  }

  get slice() { return this.wb.at[INDEX[this.axis]]; }
  /** v runs along z on coronal and sagittal slices: drawn bottom to top. */
  get flipped() { return this.axis !== 'z'; }
  /** The slice's size in voxels (u, v). */
  get size() {
    const [ua, va] = AXES[this.axis];
    const d = this.wb.source.dims;
    return [d[INDEX[ua]], d[INDEX[va]]];
  }

  /** Canvas pixels per voxel. */
  get scale() { return (this.canvas.width / this.size[0]) * this.zoom; }

  /** Slice coordinates (voxel centres at integers) to canvas pixels. */
  toCanvas(u, v) {
    const [w, h] = this.size;
    const [cu, cv] = this.centre || [w / 2, h / 2];
    const s = this.scale;
    const row = this.flipped ? h - (v + 0.5) : v + 0.5;
    return [(u + 0.5 - cu) * s + this.canvas.width / 2, (row - (this.flipped ? h - cv : cv)) * s + this.canvas.height / 2];
  }

  /** A pointer event's position in slice coordinates ({u, v}, continuous). */
  toSlice(e) {
    const r = this.canvas.getBoundingClientRect();
    const x = (e.clientX - r.left) / r.width * this.canvas.width;
    const y = (e.clientY - r.top) / r.height * this.canvas.height;
    const [w, h] = this.size;
    const [cu, cv] = this.centre || [w / 2, h / 2];
    const s = this.scale;
    const u = (x - this.canvas.width / 2) / s + cu - 0.5;
    const row = (y - this.canvas.height / 2) / s + (this.flipped ? h - cv : cv);
    const v = this.flipped ? h - row - 0.5 : row - 0.5;
    return {u, v};
  }

  /** The voxel [x, y, z] at slice point (u, v), or null outside the slice. */
  voxelAt({u, v}) {
    const [w, h] = this.size;
    const iu = Math.round(u), iv = Math.round(v);
    if (iu < 0 || iv < 0 || iu >= w || iv >= h) return null;
    const [ua, va] = AXES[this.axis];
    const at = [...this.wb.at];
    at[INDEX[ua]] = iu;
    at[INDEX[va]] = iv;
    return at;
  }

  step(delta) {
    const a = INDEX[this.axis];
    const n = this.wb.source.dims[a];
    const at = [...this.wb.at];
    at[a] = Math.min(n - 1, Math.max(0, at[a] + delta));
    this.wb.moveTo(at);
  }

  zoomAbout(factor, p) {
    const [w, h] = this.size;
    const c = this.centre || [w / 2, h / 2];
    const zoom = Math.min(32, Math.max(1, this.zoom * factor));
    const k = this.zoom / zoom;
    // Keep the slice point under the pointer where it is.
    const pu = p ? p.u + 0.5 : c[0], pv = p ? p.v + 0.5 : c[1];
    this.centre = zoom === 1 ? null : [pu + (c[0] - pu) * k, pv + (c[1] - pv) * k];
    this.zoom = zoom;
    this.draw();
  }

  onKey(e) {
    if (this.tool?.key?.(e)) return;
    const steps = {ArrowUp: 1, ArrowRight: 1, ArrowDown: -1, ArrowLeft: -1, PageUp: 10, PageDown: -10};
    if (e.key in steps) {
      e.preventDefault();
      this.step(steps[e.key]);
    } else if (e.key === '+' || e.key === '=') {
      this.zoomAbout(1.25, null);
    } else if (e.key === '-') {
      this.zoomAbout(0.8, null);
    } else if (e.key === '0') {
      this.zoom = 1;
      this.centre = null;
      this.draw();
    }
  }

  onWheel(e) {
    e.preventDefault();
    if (e.ctrlKey) this.zoomAbout(e.deltaY > 0 ? 0.8 : 1.25, this.toSlice(e));
    else this.step(e.deltaY > 0 ? -1 : 1);
  }

  onDown(e) {
    if (!this.bitmap) return;
    if (e.button === 2 || e.button === 1) {
      const [w, h] = this.size;
      this.pan = {x: e.clientX, y: e.clientY, centre: this.centre || [w / 2, h / 2]};
      this.canvas.setPointerCapture(e.pointerId);
      return;
    }
    if (this.tool) {
      this.canvas.setPointerCapture(e.pointerId);
      this.tool.down(e, this.toSlice(e), this);
      return;
    }
    const at = this.voxelAt(this.toSlice(e));
    if (at) this.wb.moveTo(at);
  }

  onMove(e) {
    if (this.pan) {
      const r = this.canvas.getBoundingClientRect();
      const perVoxel = this.scale * r.width / this.canvas.width;
      const du = (e.clientX - this.pan.x) / perVoxel, dv = (e.clientY - this.pan.y) / perVoxel;
      this.centre = [this.pan.centre[0] - du, this.pan.centre[1] + (this.flipped ? dv : -dv)];
      this.draw();
      return;
    }
    const p = this.toSlice(e);
    this.wb.pointerAt?.(this.voxelAt(p), this);
    if (this.tool) this.tool.move(e, p, this);
  }

  onUp(e) {
    if (this.pan) { this.pan = null; return; }
    if (this.tool) this.tool.up(e, this.toSlice(e), this);
  }

  /**
   * Fetches the slice through the crosshair (a newer fetch wins) and draws it; the slice shown
   * already (only the crosshair moved across it) is drawn again without a fetch.
   */
  async load() {
    const src = this.wb.source;
    const id = ++this.request;
    const colour = src.voxelType === 'rgb8';
    let path = `/api/sources/${encodeURIComponent(src.name)}/slice?axis=${this.axis}&slice=${this.slice}` +
               `&format=${colour ? 'jpeg' : 'png'}`;
    if (!colour && this.wb.window) path += `&window=${encodeURIComponent(this.wb.window)}`;
    if (path === this.shown) {
      this.draw();
      return;
    }
    const bitmap = await image(path);
    if (id !== this.request) return;  // superseded by a newer slice
    this.bitmap = bitmap;
    this.shown = path;
    this.draw();
  }

  draw() {
    if (!this.bitmap) return;
    const c = this.canvas;
    const [w, h] = this.size;
    const width = Math.max(1, Math.round(c.clientWidth * (window.devicePixelRatio || 1)));
    const height = Math.max(1, Math.round(width * h / w));
    if (c.width !== width || c.height !== height) {
      c.width = width;
      c.height = height;
    }
    const g = c.getContext('2d');
    g.imageSmoothingEnabled = false;
    g.fillStyle = '#000';
    g.fillRect(0, 0, c.width, c.height);
    // The image's corner (u, v) = (-0.5, -0.5) in slice coordinates, drawn flipped where v is z.
    const [x0, y0] = this.toCanvas(-0.5, this.flipped ? h - 0.5 : -0.5);
    const s = this.scale;
    g.save();
    if (this.flipped) {
      g.translate(x0, y0 + h * s);
      g.scale(s, -s);
    } else {
      g.translate(x0, y0);
      g.scale(s, s);
    }
    g.drawImage(this.bitmap, 0, 0);
    g.restore();
    for (const layer of this.layers) layer(g, this);
    const [ua, va] = AXES[this.axis];
    const [cx, cy] = this.toCanvas(this.wb.at[INDEX[ua]], this.wb.at[INDEX[va]]);
    g.strokeStyle = 'rgba(255, 220, 0, 0.7)';
    g.lineWidth = 1;
    g.beginPath();
    g.moveTo(cx, 0); g.lineTo(cx, c.height);
    g.moveTo(0, cy); g.lineTo(c.width, cy);
    g.stroke();
    this.label.textContent = `${this.axis} = ${this.slice}` + (this.zoom > 1 ? ` · ${this.zoom.toFixed(1)}x` : '');
    this.figure.dataset.slice = String(this.slice);
  }
}
