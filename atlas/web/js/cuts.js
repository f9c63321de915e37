// Cut planes of the 3-D view: axis-aligned planes, each removing the half-space on one side
// ({axis, side, mm}: side '>' removes axis > mm, the scene's shorthand "x>10"; schema/scene.
// schema.json). Where a cut meets a shown entry the renderer draws the cut face in the raw colours
// of the volume. Each cut has a row in the 3-D view's toolbar: its axis, a slider over the volume's
// extent along the axis, a flip of the removed side and a remove button. The active cut (the one
// last added, moved or clicked) also follows Alt-drag (or Ctrl-drag) in the view: the pointer's
// motion along the axis as the screen shows it moves the plane by as many millimetres.
import {fix} from './state.js';
import {volumeBounds, dot} from './views.js';
import {INDEX} from './slices.js';

const UNIT = {x: [1, 0, 0], y: [0, 1, 0], z: [0, 0, 1]};

export class Cuts {
  /** `list` is the element the rows go in; `wb` the workbench, which holds wb.cuts. */
  constructor(list, workbench, changed) {
    this.list = list;
    this.wb = workbench;
    this.changed = changed;  // called after every change (writes the URL, renders)
    this.active = -1;
  }

  bounds(axis) {
    const [lo, hi] = volumeBounds(this.wb.source);
    return [fix(lo[INDEX[axis]], 1), fix(hi[INDEX[axis]], 1)];
  }

  /** A new cut through the crosshair, removing the side toward the camera's eye. */
  add(axis, eye, at) {
    const mm = fix(at[INDEX[axis]]);
    this.wb.cuts.push({axis, side: eye[INDEX[axis]] > mm ? '>' : '<', mm});
    this.active = this.wb.cuts.length - 1;
    this.show();
    this.changed();
  }

  remove(i) {
    this.wb.cuts.splice(i, 1);
    // The active cut stays active (it moved up a row when an earlier one went).
    this.active = Math.min(this.active > i ? this.active - 1 : this.active, this.wb.cuts.length - 1);
    this.show();
    this.changed();
  }

  /** Moves cut i to mm (clamped to the volume, rounded as the URL writes it). */
  move(i, mm) {
    const cut = this.wb.cuts[i];
    const [lo, hi] = this.bounds(cut.axis);
    cut.mm = fix(Math.max(lo, Math.min(hi, mm)));
    this.active = i;
    this.showValues();
    this.changed();
  }

  /**
   * Alt-drag: the pointer moved (dx, dy) screen pixels; the active cut moves along its axis by
   * the part of that motion along the axis' direction on the screen (basis from screenBasis).
   */
  drag(dx, dy, basis) {
    const cut = this.wb.cuts[this.active];
    if (!cut) return false;
    const a = UNIT[cut.axis];
    const sx = dot(a, basis.right), sy = -dot(a, basis.up);  // the axis on the screen, y down
    const len2 = sx * sx + sy * sy;
    // An axis that the screen shows shorter than half its length runs near the line of sight:
    // then upward motion pushes the plane away, a millimetre per pixel at the target.
    const along = len2 > 0.25 ? (dx * sx + dy * sy) / len2 : -dy;
    this.move(this.active, cut.mm + along * basis.mmPerPixel);
    return true;
  }

  scene() {
    return this.wb.cuts.map((c) => `${c.axis}${c.side}${c.mm}`);
  }

  /** Rebuilds the rows (after a cut is added or removed, or the source changes). */
  show() {
    this.list.replaceChildren();
    this.wb.cuts.forEach((cut, i) => {
      const li = document.createElement('li');
      li.dataset.cut = String(i);
      const [lo, hi] = this.bounds(cut.axis);
      const label = document.createElement('span');
      label.className = 'cut-label';
      const slider = document.createElement('input');
      Object.assign(slider, {type: 'range', min: String(lo), max: String(hi), step: '0.5', value: String(cut.mm)});
      slider.className = 'cut-offset';
      slider.title = `the plane's position along ${cut.axis}, mm (or Alt-drag in the view)`;
      slider.addEventListener('input', () => this.move(i, Number(slider.value)));
      const flip = document.createElement('button');
      flip.className = 'cut-flip';
      flip.textContent = '⇄';
      flip.title = 'remove the other side';
      flip.addEventListener('click', () => {
        cut.side = cut.side === '>' ? '<' : '>';
        this.active = i;
        this.showValues();
        this.changed();
      });
      const drop = document.createElement('button');
      drop.className = 'cut-remove';
      drop.textContent = '×';
      drop.title = 'remove this cut';
      drop.addEventListener('click', () => this.remove(i));
      li.addEventListener('pointerdown', () => { this.active = i; this.showValues(); });
      li.append(label, slider, flip, drop);
      this.list.append(li);
    });
    this.showValues();
  }

  showValues() {
    [...this.list.children].forEach((li, i) => {
      const cut = this.wb.cuts[i];
      li.classList.toggle('active', i === this.active);
      li.querySelector(".cut-label").textContent = `removes ${cut.axis} ${cut.side} ${cut.mm.toFixed(1)} mm`;
      const slider = li.querySelector('.cut-offset');
      if (Number(slider.value) !== cut.mm) slider.value = String(cut.mm);
    });
  }
}
