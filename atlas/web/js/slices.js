// Three linked slice views (axial z, coronal y, sagittal x) of one source. Each shows the slice
// through the crosshair voxel in the (u, v) layout of segment/slice_plane.h: z slices (x, y),
// y slices (x, z), x slices (y, z); coronal and sagittal slices are drawn with z up (superior at
// the top, as radiology shows them). A click moves the crosshair (and so the other two slices);
// arrows step the slice under the pointer by one, Page Up/Down by ten.
import {image} from './api.js';

export const AXES = {z: ['x', 'y'], y: ['x', 'z'], x: ['y', 'z']};
const INDEX = {x: 0, y: 1, z: 2};

export class SliceView {
  constructor(figure, workbench) {
    this.figure = figure;
    this.axis = figure.dataset.axis;
    this.canvas = figure.querySelector('canvas');
    this.label = figure.querySelector('.index');
    this.wb = workbench;
    this.bitmap = null;
    this.request = 0;
    this.canvas.addEventListener('click', (e) => this.onClick(e));
    this.canvas.addEventListener('wheel', (e) => { e.preventDefault(); this.step(e.deltaY > 0 ? 1 : -1); });
    figure.tabIndex = 0;
    figure.addEventListener('keydown', (e) => this.onKey(e));
    figure.addEventListener('mouseenter', () => figure.focus({preventScroll: true}));
  }

  get slice() { return this.wb.at[INDEX[this.axis]]; }
  /** v runs along z on coronal and sagittal slices: drawn bottom to top. */
  get flipped() { return this.axis !== 'z'; }

  step(delta) {
    const a = INDEX[this.axis];
    const n = this.wb.source.dims[a];
    const at = [...this.wb.at];
    at[a] = Math.min(n - 1, Math.max(0, at[a] + delta));
    this.wb.moveTo(at);
  }

  onKey(e) {
    const steps = {ArrowUp: 1, ArrowRight: 1, ArrowDown: -1, ArrowLeft: -1, PageUp: 10, PageDown: -10};
    if (!(e.key in steps)) return;
    e.preventDefault();
    this.step(steps[e.key]);
  }

  onClick(e) {
    if (!this.bitmap) return;
    const r = this.canvas.getBoundingClientRect();
    const u = Math.floor((e.clientX - r.left) / r.width * this.bitmap.width);
    const row = Math.floor((e.clientY - r.top) / r.height * this.bitmap.height);
    const v = this.flipped ? this.bitmap.height - 1 - row : row;
    const [ua, va] = AXES[this.axis];
    const at = [...this.wb.at];
    at[INDEX[ua]] = u;
    at[INDEX[va]] = v;
    this.wb.moveTo(at);
  }

  /** Fetches the slice through the crosshair (a newer fetch wins) and draws it. */
  async load() {
    const src = this.wb.source;
    const id = ++this.request;
    const colour = src.voxelType === 'rgb8';
    let path = `/api/sources/${encodeURIComponent(src.name)}/slice?axis=${this.axis}&slice=${this.slice}` +
               `&format=${colour ? 'jpeg' : 'png'}`;
    if (!colour && this.wb.window) path += `&window=${this.wb.window}`;
    const bitmap = await image(path);
    if (id !== this.request) return;  // superseded by a newer slice
    this.bitmap = bitmap;
    this.draw();
  }

  draw() {
    if (!this.bitmap) return;
    const c = this.canvas;
    if (c.width !== this.bitmap.width || c.height !== this.bitmap.height) {
      c.width = this.bitmap.width;
      c.height = this.bitmap.height;
    }
    const g = c.getContext('2d');
    g.save();
    if (this.flipped) {
      g.translate(0, c.height);
      g.scale(1, -1);
    }
    g.drawImage(this.bitmap, 0, 0);
    g.restore();
    const [ua, va] = AXES[this.axis];
    const u = this.wb.at[INDEX[ua]] + 0.5;
    const v = this.flipped ? c.height - (this.wb.at[INDEX[va]] + 0.5) : this.wb.at[INDEX[va]] + 0.5;
    g.strokeStyle = 'rgba(255, 220, 0, 0.7)';
    g.lineWidth = 1;
    g.beginPath();
    g.moveTo(u, 0); g.lineTo(u, c.height);
    g.moveTo(0, v); g.lineTo(c.width, v);
    g.stroke();
    this.label.textContent = `${this.axis} = ${this.slice}`;
    this.figure.dataset.slice = String(this.slice);
  }
}
