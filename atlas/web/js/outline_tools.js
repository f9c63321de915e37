// The drawing tools of the slice views: a polygon (click the vertices; double-click or Enter
// closes it, Backspace takes the last vertex back, Escape drops it), a freehand lasso (drag; it
// closes when the button is let go) and a brush (drag; disks of the brush radius along the path).
// A finished shape goes to `done(shape, view)` with its axis and slice:
//   {kind: 'polygon', axis, slice, points: [[u, v], ...]}   (polygon and lasso)
//   {kind: 'brush', axis, slice, points: [[u, v], ...], radius}
// in slice coordinates; a shape too small to be one goes to `fail(message)`. While drawing,
// the shape shows on its view (the tool is one of the view's layers).
import {thin} from './shapes.js';

export class OutlineTool {
  constructor(kind, {radius = () => 2, done, fail}) {
    this.kind = kind;
    this.radius = radius;
    this.done = done;
    this.fail = fail;
    this.points = [];
    this.view = null;
    this.hover = null;
    this.drawing = false;
  }

  begin(view) {
    if (this.view && this.view !== view) this.cancel();
    this.view = view;
  }

  down(e, p, view) {
    if (e.button !== 0) return;
    this.begin(view);
    // The shape belongs to the slice it was begun on (a wheel step while drawing moves the view).
    if (!this.points.length || this.kind !== 'polygon') this.slice = view.slice;
    if (this.kind === 'polygon') {
      this.points.push([p.u, p.v]);
    } else {
      this.points = [[p.u, p.v]];
      this.drawing = true;
    }
    view.draw();
  }

  move(e, p, view) {
    this.hover = {view, p};
    if (this.drawing && view === this.view) this.points.push([p.u, p.v]);
    if (this.points.length || this.kind === 'brush') view.draw();
  }

  up(e, p, view) {
    if (!this.drawing || view !== this.view) return;
    this.drawing = false;
    this.finish();
  }

  dblclick() {
    if (this.kind !== 'polygon') return;
    // The double click's two clicks each added the same vertex.
    this.points = thin(this.points, 0.01);
    this.finish();
  }

  key(e) {
    if (this.kind !== 'polygon' || !this.points.length) return false;
    if (e.key === 'Enter') this.finish();
    else if (e.key === 'Escape') this.cancel();
    else if (e.key === 'Backspace') { this.points.pop(); this.view.draw(); }
    else return false;
    e.preventDefault();
    return true;
  }

  cancel() {
    const view = this.view;
    this.points = [];
    this.drawing = false;
    view?.draw();
  }

  finish() {
    const view = this.view;
    const points = this.kind === 'polygon' ? this.points : thin(this.points);
    this.points = [];
    const shape = {kind: this.kind === 'brush' ? 'brush' : 'polygon', axis: view.axis, slice: this.slice,
                   points: points.map(([u, v]) => [+u.toFixed(2), +v.toFixed(2)])};
    if (shape.kind === 'brush') shape.radius = this.radius();
    view.draw();
    if (shape.kind === 'polygon' && shape.points.length < 3) {
      this.fail(`an outline needs at least 3 points; this one has ${shape.points.length}`);
      return;
    }
    this.done(shape, view);
  }

  /** The layer: the shape being drawn, and the brush under the pointer. */
  layer(g, view) {
    g.save();
    g.strokeStyle = '#ffe14d';
    g.fillStyle = 'rgba(255, 225, 77, 0.25)';
    g.lineWidth = 1.5;
    if (view === this.view && this.points.length) {
      if (this.kind === 'brush') {
        const r = this.radius() * view.scale;
        for (const [u, v] of this.points) {
          const [x, y] = view.toCanvas(u, v);
          g.beginPath();
          g.arc(x, y, r, 0, 2 * Math.PI);
          g.fill();
        }
      } else {
        g.beginPath();
        this.points.forEach(([u, v], i) => {
          const [x, y] = view.toCanvas(u, v);
          if (i === 0) g.moveTo(x, y); else g.lineTo(x, y);
        });
        if (this.kind === 'polygon' && this.hover?.view === view) g.lineTo(...view.toCanvas(this.hover.p.u, this.hover.p.v));
        g.stroke();
      }
    }
    if (this.kind === 'brush' && this.hover?.view === view) {
      const [x, y] = view.toCanvas(this.hover.p.u, this.hover.p.v);
      g.beginPath();
      g.arc(x, y, this.radius() * view.scale, 0, 2 * Math.PI);
      g.stroke();
    }
    g.restore();
  }
}
