// The recipe a curator is editing (format 2, schema/recipe.schema.json) and every change made to
// it, as data: the recipe is its base (a new one, or an entry's version) with the changes applied
// in order. So undo and redo are moving along that list, each change has a label ("f 2.5 ->
// 3.0", "outline 4 deleted"), and a rebase replays the same changes on another base (the version
// that won a commit race); a change that no longer applies there is reported, not guessed.
//
// Changes: {type, ...} with
//   class-add {step, cls, value}         class-delete {step, cls, value}    class-set {step, cls, key, from, to}
//   outline-add {step, cls, outline, number}   outline-delete {step, cls, index, outline}
//   step-add {index, step}               step-delete {index, step, what}    step-move {from, to, step}
//   step-replace {index, from, to, what}
// A change names what it expects to find (the value it replaces, the object it deletes or
// moves), so that on another base it applies only where that is still so.

const clone = (x) => structuredClone(x);

/** The colour class a curator starts from: number n, f 2.5, no outlines yet. */
export function newColourClass(n = 1) {
  return {label: `class ${n}`, f: 2.5, outlines: []};
}

export function newRecipe(source, object = '') {
  return {
    format: 'cryoatlas-recipe-2',
    object,
    source: {name: source.name, hash: source.contentHash},
    steps: [{op: 'classify', mode: 'replace', ellipsoids: {method: 'auto', classes: [newColourClass()]}}],
  };
}

/** The index of the first classification by colour, or -1. */
export function firstColourStep(recipe) {
  return recipe.steps.findIndex((s) => s.op === 'classify' && s.ellipsoids);
}

/** The colour classes of step `i`, or null when it is no ellipsoid classification. */
export function classesOf(recipe, i) {
  return recipe.steps[i]?.op === 'classify' ? recipe.steps[i].ellipsoids?.classes || null : null;
}

function classAt(r, step, cls) {
  const classes = classesOf(r, step);
  if (!classes || !classes[cls]) throw new Error(`step ${step + 1} has no colour class ${cls + 1}`);
  return classes[cls];
}

/** A class whose samples or f change: the fit it recorded no longer holds (it is refitted). */
function refitted(k) {
  delete k.ellipsoid;
  return k;
}

function stepAt(r, i) {
  if (!r.steps[i]) throw new Error(`the recipe has no step ${i + 1}`);
  return r.steps[i];
}

const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

/** Throws unless `found` is what the change expects (`expected` undefined: anything). */
function expect(found, expected, what) {
  if (expected !== undefined && !same(found, expected)) throw new Error(`${what} is no longer what was changed`);
}

/** The recipe after one change (a new object); an Error when the change does not apply. */
export function applyChange(recipe, c) {
  const r = clone(recipe);
  switch (c.type) {
    case 'class-add': {
      const classes = classesOf(r, c.step);
      if (!classes) throw new Error(`step ${c.step + 1} classifies no colours`);
      classes.splice(c.cls, 0, clone(c.value));
      break;
    }
    case 'class-delete': {
      const classes = classesOf(r, c.step);
      expect(classAt(r, c.step, c.cls), c.value, `class ${c.cls + 1} of step ${c.step + 1}`);
      if (classes.length === 1) throw new Error('a classification keeps at least one colour class');
      classes.splice(c.cls, 1);
      break;
    }
    case 'class-set': {
      const k = classAt(r, c.step, c.cls);
      expect(k[c.key], c.from, `the ${c.key} of class ${c.cls + 1}`);
      (c.key === 'f' ? refitted(k) : k)[c.key] = c.to;
      break;
    }
    case 'outline-add': refitted(classAt(r, c.step, c.cls)).outlines.push(clone(c.outline)); break;
    case 'outline-delete': {
      const k = refitted(classAt(r, c.step, c.cls));
      if (!k.outlines[c.index]) throw new Error(`class ${c.cls + 1} has no outline ${c.index + 1}`);
      expect(k.outlines[c.index], c.outline, `outline ${c.index + 1} of class ${c.cls + 1}`);
      k.outlines.splice(c.index, 1);
      break;
    }
    case 'step-add': {
      // A step added after the last goes after the last of any base.
      const at = c.atEnd ? r.steps.length : c.index;
      if (at < 0 || at > r.steps.length) throw new Error(`no place ${at + 1} for a step`);
      r.steps.splice(at, 0, clone(c.step));
      break;
    }
    case 'step-delete':
      expect(stepAt(r, c.index), c.step, `step ${c.index + 1}`);
      if (r.steps.length === 1) throw new Error('a recipe keeps at least one step');
      r.steps.splice(c.index, 1);
      break;
    case 'step-move': {
      expect(stepAt(r, c.from), c.step, `step ${c.from + 1}`);
      const [s] = r.steps.splice(c.from, 1);
      if (c.to < 0 || c.to > r.steps.length) throw new Error(`no place ${c.to + 1} for a step`);
      r.steps.splice(c.to, 0, s);
      break;
    }
    case 'step-replace':
      expect(stepAt(r, c.index), c.from, `step ${c.index + 1} (${c.from.op})`);
      r.steps[c.index] = clone(c.to);
      break;
    default: throw new Error(`unknown change ${c.type}`);
  }
  return r;
}

const fmt = (v) => (typeof v === 'number' ? String(+v.toFixed(3)) : JSON.stringify(v));

export function labelOf(c) {
  switch (c.type) {
    case 'class-add': return `class '${c.value.label}' added`;
    case 'class-delete': return `class ${c.cls + 1} deleted`;
    case 'class-set': return `${c.key} ${fmt(c.from)} -> ${fmt(c.to)}`;
    case 'outline-add': return `outline ${c.number} added (${c.outline.axis} ${c.outline.slice})`;
    case 'outline-delete': return `outline ${c.index + 1} deleted`;
    case 'step-add': return `step ${c.index + 1} (${c.step.op}) added`;
    case 'step-delete': return `step ${c.index + 1} (${c.what}) removed`;
    case 'step-move': return `step ${c.from + 1} moved to ${c.to + 1}`;
    case 'step-replace': return c.what || `step ${c.index + 1} changed`;
    default: return c.type;
  }
}

export class RecipeEdits {
  constructor(base) { this.reset(base); }

  /** Starts over from `base` with no changes. */
  reset(base) {
    this.base = clone(base);
    this.done = [];
    this.undone = [];
    this.current = clone(base);
  }

  get recipe() { return this.current; }

  /** Applies and records a change; an Error (nothing changes) when it does not apply. */
  apply(change) {
    if (change.type === 'step-add' && change.index === this.current.steps.length) change = {...change, atEnd: true};
    this.current = applyChange(this.current, change);
    this.done.push(change);
    this.undone = [];
  }

  /** The recipe as it would be with `change`, recorded nowhere (a live preview). */
  peek(change) { return applyChange(this.current, change); }

  undo() {
    const c = this.done.pop();
    if (!c) return null;
    this.undone.push(c);
    this.current = this.done.reduce(applyChange, clone(this.base));
    return c;
  }

  redo() {
    const c = this.undone.pop();
    if (!c) return null;
    this.current = applyChange(this.current, c);
    this.done.push(c);
    return c;
  }

  /** Replays the changes on another base; those that no longer apply are dropped and returned. */
  rebase(base) {
    const kept = [], dropped = [];
    let r = clone(base);
    for (const c of this.done) {
      try {
        r = applyChange(r, c);
        kept.push(c);
      } catch (e) {
        dropped.push({change: c, why: e.message});
      }
    }
    this.base = clone(base);
    this.done = kept;
    this.undone = [];
    this.current = r;
    return dropped;
  }
}
