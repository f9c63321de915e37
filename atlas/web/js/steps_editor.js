// The steps editor: the recipe's steps in order (format 2), each with its parameters as inputs,
// buttons to move it up or down and remove it, a mark for "preview up to here", and, after a
// whole-volume run, its time, voxels and volume in mm³. Every edit goes out as a change
// (recipe_edits.js) through `change`; nothing here holds the recipe. A parameter shows only
// where the step's other choices use it (count for n-largest, sigma for a Gaussian).

import {newColourClass} from './recipe_edits.js';

const MORPHOLOGY = [['radius', 'number'], ['unit', ['voxel', 'mm']], ['element', ['ball', '6', '18', '26']]];
const FIELDS = {
  erode: MORPHOLOGY, dilate: MORPHOLOGY, open: MORPHOLOGY, close: MORPHOLOGY,
  margin: [['distance', 'number']],
  hollow: [['thickness', 'number'], ['side', ['inside', 'outside', 'centred']]],
  'fill-holes': [['axis', ['', 'x', 'y', 'z']], ['connectivity', ['6', '18', '26']]],
  components: [['select', ['largest', 'n-largest', 'seeds', 'remove-seeds', 'min-size']],
               ['connectivity', ['6', '18', '26']], ['count', 'number', (s) => s.select === 'n-largest'],
               ['minSize', 'number', (s) => s.select === 'min-size'],
               ['minSizeUnit', ['voxel', 'mm3'], (s) => s.select === 'min-size']],
  smooth: [['method', ['median', 'gaussian']], ['radius', 'number', (s) => s.method !== 'gaussian'],
           ['sigma', 'number', (s) => s.method === 'gaussian']],
  classify: [['mode', ['replace', 'union', 'intersect', 'subtract']]],
  logical: [['operation', ['union', 'intersect', 'subtract']]],
  edit: [['mode', ['add', 'remove']]],
  'fill-between-slices': [['axis', ['x', 'y', 'z']], ['mode', ['add', 'remove']]],
  region: [],
};
const NUMERIC = new Set(['connectivity']);

/** A new step of kind `op`, with the parameters a curator starts from. */
export function defaultStep(op, at, source) {
  const morphology = {radius: 1, unit: 'voxel', element: 'ball'};
  switch (op) {
    case 'erode': case 'dilate': case 'open': case 'close': return {op, ...morphology};
    case 'margin': return {op, distance: 1};
    case 'hollow': return {op, thickness: 1, side: 'inside'};
    case 'fill-holes': return {op};
    case 'components': return {op, connectivity: 6, select: 'largest'};
    case 'smooth': return {op, method: 'median', radius: 1, unit: 'voxel'};
    case 'region': {
      const d = source.dims;
      const lo = at.map((v, a) => Math.max(0, v - 16)), hi = at.map((v, a) => Math.min(d[a] - 1, v + 16));
      return {op, box: {min: lo, max: hi, unit: 'voxel'}};
    }
    case 'classify-colour':
      return {op: 'classify', mode: 'union', ellipsoids: {method: 'auto', classes: [newColourClass()]}};
    case 'classify-threshold': return {op: 'classify', mode: 'replace', threshold: {lo: 200, hi: 3000}};
    default: throw new Error(`no step ${op}`);
  }
}

export const ADDABLE = ['classify-colour', 'classify-threshold', 'region', 'erode', 'dilate', 'open', 'close',
                        'margin', 'hollow', 'fill-holes', 'components', 'smooth'];

function summary(step) {
  if (step.op === 'classify') {
    if (step.ellipsoids) return `${step.ellipsoids.classes.length} colour class(es)`;
    if (step.threshold) return 'threshold';
    return 'imported labels';
  }
  if (step.op === 'edit') {
    if (step.polygon) return `polygon on ${step.polygon.axis} ${step.polygon.slice}`;
    return `brush, ${step.brush.points.length} points${step.brush.axis ? ` on ${step.brush.axis}` : ' (sphere)'}`;
  }
  if (step.op === 'fill-between-slices') return `${(step.outlines || []).length} key outline(s)`;
  if (step.op === 'logical') return `${step.entry.name}@${step.entry.version}`;
  if (step.op === 'components' && step.seeds) return `${step.seeds.length} seed(s)`;
  return '';
}

export class StepsEditor {
  /**
   * @param list the <ol> to fill
   * @param hooks {change(c), select(i), crosshair()}: a change to record, a step chosen (its
   *   colour classes edited, the preview taken up to it), the crosshair voxel for seeds and boxes
   */
  constructor(list, hooks) {
    this.list = list;
    this.hooks = hooks;
    this.results = null;  // per step {seconds, voxels, volumeMm3} of the last whole-volume run
  }

  render(recipe, selected, until) {
    this.list.replaceChildren();
    recipe.steps.forEach((step, i) => this.list.append(this.row(recipe, step, i, selected, until)));
  }

  row(recipe, step, i, selected, until) {
    const li = document.createElement('li');
    li.dataset.op = step.op;
    li.dataset.index = String(i);
    if (i === selected) li.classList.add('selected');
    if (until !== null && i > until) li.classList.add('after-preview');
    const head = document.createElement('div');
    head.className = 'step-head';
    const name = document.createElement('button');
    name.className = 'step-name';
    name.textContent = `${i + 1}. ${step.op}`;
    name.title = 'preview up to this step (and edit its colour classes)';
    name.addEventListener('click', () => this.hooks.select(i));
    const info = document.createElement('span');
    info.className = 'step-summary';
    info.textContent = summary(step);
    const tools = document.createElement('span');
    tools.className = 'step-tools';
    const button = (text, title, on, disabled) => {
      const b = document.createElement('button');
      b.textContent = text;
      b.title = title;
      b.disabled = disabled;
      b.addEventListener('click', on);
      tools.append(b);
      return b;
    };
    const n = recipe.steps.length;
    button('↑', 'move up', () => this.hooks.change({type: 'step-move', from: i, to: i - 1, step}), i === 0);
    button('↓', 'move down', () => this.hooks.change({type: 'step-move', from: i, to: i + 1, step}), i === n - 1);
    button('✕', 'remove', () => this.hooks.change({type: 'step-delete', index: i, step, what: step.op}), n === 1).className = 'step-remove';
    head.append(name, info, tools);
    li.append(head);

    const fields = document.createElement('div');
    fields.className = 'step-fields';
    const set = (key, value, shown) => {
      const to = structuredClone(step);
      if (value === '' || value === undefined) delete to[key]; else to[key] = value;
      this.hooks.change({type: 'step-replace', index: i, from: step, to,
                         what: `${step.op} ${key} ${shown(step[key])} -> ${shown(value)}`});
    };
    const target = step.threshold || step;
    for (const [key, kind, shown] of FIELDS[step.op] || []) {
      if (shown && !shown(step)) continue;  // a parameter of another choice
      const label = document.createElement('label');
      label.textContent = key + ' ';
      let input;
      if (Array.isArray(kind)) {
        input = document.createElement('select');
        for (const v of kind) input.add(new Option(v === '' ? '3-D' : v, v));
        input.value = step[key] === undefined ? '' : String(step[key]);
      } else {
        input = document.createElement('input');
        input.type = 'number';
        input.step = 'any';
        input.value = step[key] ?? '';
      }
      input.name = key;
      input.addEventListener('change', () => {
        const raw = input.value;
        const value = raw === '' ? '' : (kind === 'number' || NUMERIC.has(key)) ? Number(raw) : raw;
        set(key, value, (v) => (v === undefined || v === '' ? 'none' : String(v)));
      });
      label.append(input);
      fields.append(label);
    }
    if (step.threshold) {
      for (const key of ['lo', 'hi']) {
        const label = document.createElement('label');
        label.textContent = key + ' ';
        const input = document.createElement('input');
        input.type = 'number';
        input.step = 'any';
        input.name = key;
        input.value = target[key];
        input.addEventListener('change', () => {
          const to = structuredClone(step);
          to.threshold[key] = Number(input.value);
          this.hooks.change({type: 'step-replace', index: i, from: step, to, what: `threshold ${key} ${step.threshold[key]} -> ${input.value}`});
        });
        label.append(input);
        fields.append(label);
      }
    }
    if (step.op === 'region' && step.box) {
      for (const corner of ['min', 'max']) {
        const label = document.createElement('label');
        label.textContent = corner + ' ';
        const input = document.createElement('input');
        input.name = corner;
        input.size = 12;
        input.value = step.box[corner].join(',');
        input.addEventListener('change', () => {
          const v = input.value.split(',').map((s) => Number(s.trim()));
          const to = structuredClone(step);
          to.box[corner] = v;
          this.hooks.change({type: 'step-replace', index: i, from: step, to, what: `region ${corner} ${step.box[corner]} -> ${input.value}`});
        });
        label.append(input);
        fields.append(label);
      }
    }
    if (step.op === 'components' || step.op === 'region') {
      const b = document.createElement('button');
      b.textContent = step.op === 'components' ? '+ seed at crosshair' : 'centre on crosshair';
      b.className = 'step-crosshair';
      b.addEventListener('click', () => {
        const at = this.hooks.crosshair();
        const to = structuredClone(step);
        if (step.op === 'components') {
          to.select = step.select === 'remove-seeds' ? 'remove-seeds' : 'seeds';
          to.seedUnits = 'voxel';
          to.seeds = [...(step.seeds || []), at];
          this.hooks.change({type: 'step-replace', index: i, from: step, to, what: `seed (${at.join(', ')}) added`});
        } else {
          const half = step.box.max.map((v, a) => Math.round((v - step.box.min[a]) / 2));
          to.box.min = at.map((v, a) => v - half[a]);
          to.box.max = at.map((v, a) => v + half[a]);
          this.hooks.change({type: 'step-replace', index: i, from: step, to, what: `region centred on (${at.join(', ')})`});
        }
      });
      fields.append(b);
    }
    if (fields.childElementCount) li.append(fields);

    const r = this.results?.[i];
    if (r) {
      const out = document.createElement('div');
      out.className = 'step-result';
      out.textContent = `${r.voxels.toLocaleString('en')} voxels · ${r.volumeMm3.toFixed(1)} mm³ · ${(r.seconds * 1000).toFixed(0)} ms`;
      li.append(out);
    }
    return li;
  }
}
