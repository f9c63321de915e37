// The curator's loop (the seed's Figure 3) on the slice views: outline samples of each colour
// class (polygon, lasso, brush) on any plane, see them in colour space with their ellipses, move
// f, and see the classified overlay on the visible slices change; then clean up with steps,
// correct with edits, run the whole volume, commit. Every change is a labelled, undoable change
// of the recipe (recipe_edits.js); every result comes from the API (fit, preview, jobs).
import {getJson, postJson, voxelPath, ApiError} from './api.js';
import {RecipeEdits, newRecipe, newColourClass, firstColourStep, classesOf, labelOf} from './recipe_edits.js';
import {OutlineTool} from './outline_tools.js';
import {brushOutline} from './shapes.js';
import {ScatterPanel} from './scatter.js';
import {StepsEditor, defaultStep, ADDABLE} from './steps_editor.js';
import {AXES, INDEX} from './slices.js';
import {decodeOverlay, drawOverlay} from './overlays.js';

/** An outline's identity for hiding it: its plane and vertices (indices move as outlines go). */
const outlineKey = (o) => JSON.stringify([o.axis, o.slice, o.polygon]);

export const CLASS_COLOURS = ['#ff4fa3', '#35d0ff', '#ffd23f', '#7dff6b', '#c08bff', '#ff8c42'];

const $ = (id) => document.getElementById(id);

export class Curator {
  constructor(workbench) {
    this.wb = workbench;
    this.edits = null;
    this.step = 0;        // the classify step whose classes are edited
    this.cls = 0;         // the colour class outlines go to
    this.until = null;    // preview up to this step (null: every step)
    this.hidden = new Set();  // outlines not drawn, by outlineKey
    this.overlays = {};   // per axis: {slice, box, image}
    this.previewId = 0;  // previews drawn so far (the page's data-preview, for the tests)
    this.pendingF = null; // f while the slider is dragged, not yet a change
    this.tool = null;
    this.scatter = new ScatterPanel($('scatter'));
    this.steps = new StepsEditor($('steps'), {
      change: (c) => this.change(c),
      select: (i) => this.selectStep(i),
      crosshair: () => [...this.wb.at],
    });
    this.opacity = 0.55;
    for (const view of this.wb.slices) {
      view.layers.push((g, v) => this.drawOverlayLayer(g, v));
      view.layers.push((g, v) => this.drawOutlines(g, v));
      view.layers.push((g, v) => this.tool?.layer(g, v));
    }
    this.bind();
  }

  /** The panels that show this curator's entry: its history and its commit form. */
  attach(history, commit) {
    this.history = history;
    this.commitPanel = commit;
  }

  get recipe() { return this.edits.recipe; }
  get classes() { return classesOf(this.recipe, this.step) || []; }

  message(text, kind = 'error') {
    const m = $('cur-message');
    m.textContent = text;
    m.dataset.kind = kind;
  }

  bind() {
    for (const op of ADDABLE) $('step-op').add(new Option(op, op));
    $('step-add').addEventListener('click', () => {
      const step = defaultStep($('step-op').value, this.wb.at, this.wb.source);
      const index = this.insertionPoint(step);
      this.change({type: 'step-add', index, step});
    });
    $('class-add').addEventListener('click', () => {
      const n = this.classes.length;
      this.change({type: 'class-add', step: this.step, cls: n, value: newColourClass(n + 1)});
      this.cls = n;
      this.render();
    });
    const f = $('f-range'), fn = $('f-number');
    f.addEventListener('input', () => {
      this.pendingF = Number(f.value);
      fn.value = f.value;
      this.refresh();
    });
    const commitF = (value) => {
      this.pendingF = null;
      const k = this.classes[this.cls];
      if (!k || value === k.f) return this.refresh();
      if (!(value > 0) || !Number.isFinite(value)) {
        this.message(`f must be a number above 0 (samples farther than f times their median distance are rejected); ${fn.value || 'nothing'} was given`);
        this.render();
        return;
      }
      this.change({type: 'class-set', step: this.step, cls: this.cls, key: 'f', from: k.f, to: value});
    };
    f.addEventListener('change', () => commitF(Number(f.value)));
    fn.addEventListener('change', () => commitF(fn.value === '' ? NaN : Number(fn.value)));
    $('class-label').addEventListener('change', (e) => {
      const k = this.classes[this.cls];
      if (k) this.change({type: 'class-set', step: this.step, cls: this.cls, key: 'label', from: k.label, to: e.target.value});
    });
    document.querySelectorAll('#tools button[data-tool]').forEach((b) => b.addEventListener('click', () => this.useTool(b.dataset.tool)));
    $('tool-target').addEventListener('change', () => this.useTool(this.toolKind()));
    $('overlay-opacity').addEventListener('input', (e) => {
      this.opacity = Number(e.target.value);
      this.wb.slices.forEach((s) => s.draw());
    });
    $('undo').addEventListener('click', () => this.undo());
    $('redo').addEventListener('click', () => this.redo());
    document.addEventListener('keydown', (e) => {
      if (!(e.ctrlKey || e.metaKey) || e.target.matches('input, select, textarea')) return;
      const key = e.key.toLowerCase();  // Shift (or Caps Lock) gives 'Z'
      if (key === 'z' && !e.shiftKey) { e.preventDefault(); this.undo(); }
      if ((key === 'z' && e.shiftKey) || key === 'y') { e.preventDefault(); this.redo(); }
    });
    $('run').addEventListener('click', () => this.run());
    $('run-cancel').addEventListener('click', () => this.cancelRun());
  }

  /** A new recipe on the current source, or the recipe of an entry's version. */
  start(recipe) {
    this.edits = new RecipeEdits(recipe || newRecipe(this.wb.source));
    this.generation = (this.generation || 0) + 1;  // results for an earlier recipe are dropped
    this.step = Math.max(0, firstColourStep(this.recipe));
    this.cls = 0;
    this.until = null;
    this.hidden.clear();
    this.steps.results = null;
    this.overlays = {};
    this.render();
    this.refresh();
  }

  /** Curates from a version of an entry (the newest by default): its recipe and its metadata. */
  async openEntry(name, version) {
    try {
      const e = await getJson(`/api/entries/${encodeURIComponent(name)}${version ? `?version=${version}` : ''}`);
      if (e.kind !== 'mask' || !e.recipe) throw new Error(`${name} is a ${e.kind}, with no recipe to curate`);
      if (e.source !== this.wb.source.name) await this.wb.useSource(e.source, null);
      this.start(e.recipe);
      this.commitPanel.fill(e);
      await this.history.show(name);
      this.message(`curating ${name} from v${e.version}`, 'done');
    } catch (e) {
      this.failed(e);
    }
  }

  /** A new entry from scratch on the current source. */
  startNew() {
    this.start(null);
    this.commitPanel.fill(null);
    this.history.show(null);
    this.message('a new recipe: outline samples of the first colour class', 'done');
  }

  /** What the changes since the last commit were, as a commit message. */
  summary() {
    const labels = this.edits.done.map(labelOf);
    return labels.length ? labels.slice(-6).join('; ') : 'recipe committed unchanged';
  }

  /** A commit landed: it is the new base (undo goes back to it, not past it). */
  committed(recipe) {
    this.edits.reset(recipe);
    this.render();
  }

  /** The recipe of the version that won, with this curator's changes replayed on it. */
  rebase(recipe) {
    const dropped = this.edits.rebase(recipe);
    this.afterChange();
    return dropped;
  }

  /** Where a new step goes: classifications and regions before the clean-up, the rest at the end. */
  insertionPoint(step) {
    if (step.op !== 'classify' && step.op !== 'region') return this.recipe.steps.length;
    const i = this.recipe.steps.findIndex((s) => s.op !== 'classify' && s.op !== 'region');
    return i < 0 ? this.recipe.steps.length : i;
  }

  change(c) {
    try {
      this.edits.apply(c);
    } catch (e) {
      this.message(e.message);
      return false;
    }
    this.message(labelOf(c), 'done');
    this.afterChange();
    return true;
  }

  undo() {
    const c = this.edits.undo();
    this.message(c ? `undone: ${labelOf(c)}` : 'nothing to undo', 'done');
    if (c) this.afterChange();
  }

  redo() {
    const c = this.edits.redo();
    this.message(c ? `redone: ${labelOf(c)}` : 'nothing to redo', 'done');
    if (c) this.afterChange();
  }

  afterChange() {
    const n = this.recipe.steps.length;
    this.steps.results = null;  // the last run was of another recipe
    if (!classesOf(this.recipe, this.step)) this.step = Math.max(0, firstColourStep(this.recipe));
    this.cls = Math.min(this.cls, Math.max(0, this.classes.length - 1));
    if (this.until !== null && this.until >= n) this.until = null;
    this.render();
    this.refresh();
  }

  selectStep(i) {
    this.until = this.until === i ? null : i;
    if (classesOf(this.recipe, i)) {
      this.step = i;
      this.cls = 0;
    }
    this.render();
    this.refresh();
  }

  toolKind() {
    const active = document.querySelector('#tools button[data-tool].active');
    return active ? active.dataset.tool : 'navigate';
  }

  useTool(kind) {
    document.querySelectorAll('#tools button[data-tool]').forEach((b) => b.classList.toggle('active', b.dataset.tool === kind));
    this.tool = kind === 'navigate' ? null : new OutlineTool(kind, {
      radius: () => Math.max(0.5, Number($('brush-radius').value) || 2),
      done: (shape, view) => this.drawn(shape, view),
      fail: (m) => this.message(m),
    });
    for (const view of this.wb.slices) {
      view.tool = this.tool;
      view.draw();
    }
    document.body.dataset.tool = kind;
  }

  /** A shape drawn on a slice: a sample outline, an edit step, or a key of fill-between-slices. */
  drawn(shape, view) {
    const target = $('tool-target').value;
    if (this.wb.source.voxelType !== 'rgb8' && target === 'sample') {
      this.message('samples are outlined on a colour source; on CT and MRI use a threshold step, or outline corrections');
      return;
    }
    if (target === 'sample') {
      const polygon = shape.kind === 'brush' ? brushOutline(shape.points, shape.radius) : shape.points;
      if (!polygon) { this.message('the brush stroke covers no voxel centre; use a larger brush'); return; }
      if (!this.classes.length) { this.message('choose a classification step with colour classes first'); return; }
      const k = this.classes[this.cls];
      this.change({type: 'outline-add', step: this.step, cls: this.cls, number: k.outlines.length + 1,
                   outline: {axis: shape.axis, slice: shape.slice, polygon}});
      return;
    }
    const mode = target === 'remove' ? 'remove' : 'add';
    if (target === 'keys') {
      if (shape.kind === 'brush') { this.message('key slices are outlined with the polygon or the lasso'); return; }
      const last = this.recipe.steps.length - 1;
      const step = this.recipe.steps[last];
      const key = {slice: shape.slice, polygon: shape.points};
      if (step.op === 'fill-between-slices' && step.axis === shape.axis && step.outlines) {
        const to = structuredClone(step);
        to.outlines = to.outlines.filter((o) => o.slice !== shape.slice).concat([key]);
        to.outlines.sort((a, b) => a.slice - b.slice);
        this.change({type: 'step-replace', index: last, from: step, to, what: `key slice ${shape.axis} ${shape.slice} outlined`});
      } else {
        this.change({type: 'step-add', index: this.recipe.steps.length,
                     step: {op: 'fill-between-slices', axis: shape.axis, mode: 'add', outlines: [key]}});
      }
      return;
    }
    if (shape.kind === 'polygon') {
      this.change({type: 'step-add', index: this.recipe.steps.length,
                   step: {op: 'edit', mode, polygon: {axis: shape.axis, slice: shape.slice, points: shape.points}}});
      return;
    }
    // A brush edit: the stroke's voxels, its radius in mm (the plane's finer spacing).
    const [ua, va] = AXES[shape.axis];
    const spacing = this.wb.source.geometry.spacing;
    const mm = shape.radius * Math.min(spacing[INDEX[ua]], spacing[INDEX[va]]);
    const points = shape.points.map(([u, v]) => {
      const p = [0, 0, 0];
      p[INDEX[ua]] = u;
      p[INDEX[va]] = v;
      p[INDEX[shape.axis]] = shape.slice;
      return p;
    });
    const brush = {radius: +mm.toFixed(3), points, units: 'voxel'};
    if (!$('brush-sphere').checked) brush.axis = shape.axis;
    this.change({type: 'step-add', index: this.recipe.steps.length, step: {op: 'edit', mode, brush}});
  }

  /** The recipe the overlay and the fits show: with f as the slider has it while dragged. */
  shownRecipe() {
    const k = this.classes[this.cls];
    if (this.pendingF === null || !k) return this.recipe;
    return this.edits.peek({type: 'class-set', step: this.step, cls: this.cls, key: 'f', from: k.f, to: this.pendingF});
  }

  /** Whether every colour class has an outline: only then does the recipe run. */
  runnable(recipe) {
    return recipe.steps.every((s) => !s.ellipsoids || s.ellipsoids.classes.every((k) => k.outlines.length > 0));
  }

  /** The fits, the scatter plots and the overlays again, for the recipe as it is now. */
  refresh() {
    this.latest('fit', () => this.refitOnce());
    this.latest('preview', () => this.previewOnce());
  }

  /**
   * Runs `work` with at most one of its kind in flight: asked again meanwhile (the f slider
   * moves faster than a preview comes back), it runs once more when the one in flight ends, for
   * the recipe as it is then; the requests in between are never sent.
   */
  async latest(kind, work) {
    const s = (this.inFlight ||= {})[kind] ||= {busy: false, again: false};
    if (s.busy) { s.again = true; return; }
    s.busy = true;
    try {
      do {
        s.again = false;
        await work();
      } while (s.again);
    } finally {
      s.busy = false;
    }
  }

  async refitOnce() {
    const generation = this.generation;
    const recipe = this.shownRecipe();
    const classes = classesOf(recipe, this.step) || [];
    try {
      const fits = await Promise.all(classes.map((k) => k.outlines.length === 0 ? null : postJson('/api/fit', {
        source: recipe.source.name, f: k.f, outlines: k.outlines, maxTriples: 4000})));
      if (generation !== this.generation) return;  // another recipe was started meanwhile
      this.fits = fits;
      this.scatter.show(classes.map((k, i) => ({label: k.label || `class ${i + 1}`, colour: CLASS_COLOURS[i % CLASS_COLOURS.length], fit: fits[i]})));
      this.renderClassStats();
    } catch (e) {
      if (generation === this.generation) this.failed(e);
    }
  }

  /** Shows an API error; a field names where in the recipe it is. */
  failed(e) {
    const where = e instanceof ApiError && e.field ? ` (${e.field})` : '';
    this.message(e.message + where);
    const m = e.field && /\/steps\/(\d+)/.exec(e.field);
    document.querySelectorAll('#steps li').forEach((li) => li.classList.toggle('invalid', !!m && li.dataset.index === m[1]));
  }

  async previewOnce() {
    const recipe = this.shownRecipe();
    const generation = this.generation;
    const id = ++this.previewId;
    if (!this.runnable(recipe)) {
      this.previewed = null;
      this.overlays = {};
      this.wb.slices.forEach((s) => s.draw());
      $('preview-info').textContent = 'outline every colour class to see the classified voxels';
      return;
    }
    const planes = this.wb.slices.map((s) => ({axis: s.axis, slice: s.slice}));
    const body = {recipe, planes};
    if (this.until !== null) body.until = this.until;
    const t0 = performance.now();
    try {
      const r = await postJson('/api/preview', body);
      const overlays = {};
      await Promise.all(r.slices.map(async (s) => { overlays[s.axis] = {slice: s.slice, box: s.overlay.box, voxels: s.voxels, image: await decodeOverlay(s.overlay, [255, 70, 170])}; }));
      if (generation !== this.generation) return;  // another recipe was started meanwhile
      this.overlays = overlays;
      this.previewed = JSON.stringify(body);
      this.wb.slices.forEach((s) => s.draw());
      const shown = r.slices.map((s) => `${s.axis} ${s.slice}: ${s.voxels}`).join(' · ');
      $('preview-info').textContent = `preview (${r.plan}, ${r.stepsRun} step${r.stepsRun === 1 ? '' : 's'}) ${shown} voxels`;
      document.body.dataset.preview = String(id);
      document.querySelectorAll('#steps li.invalid').forEach((li) => li.classList.remove('invalid'));
      this.wb.record?.('preview', performance.now() - t0);
    } catch (e) {
      this.previewed = null;
      if (generation === this.generation) this.failed(e);
    }
  }

  /** Whether the overlays shown are those of the recipe and the slices as they are now. */
  previewIsCurrent() {
    const body = {recipe: this.shownRecipe(), planes: this.wb.slices.map((s) => ({axis: s.axis, slice: s.slice}))};
    if (this.until !== null) body.until = this.until;
    return this.previewed === JSON.stringify(body);
  }

  /** The slices moved: the overlay follows them. */
  slicesMoved() {
    if (this.edits) this.latest('preview', () => this.previewOnce());
  }

  drawOverlayLayer(g, view) {
    const o = this.overlays[view.axis];
    if (!o || o.slice !== view.slice) return;
    drawOverlay(g, view, o, this.opacity);
  }

  drawOutlines(g, view) {
    if (!this.edits) return;
    const lines = (poly, colour, dashed) => {
      g.strokeStyle = colour;
      g.setLineDash(dashed ? [4, 3] : []);
      g.beginPath();
      poly.forEach(([u, v], i) => {
        const [x, y] = view.toCanvas(u, v);
        if (i === 0) g.moveTo(x, y); else g.lineTo(x, y);
      });
      g.closePath();
      g.stroke();
    };
    g.save();
    g.lineWidth = 1.5;
    this.recipe.steps.forEach((s, si) => {
      (classesOf(this.recipe, si) || []).forEach((k, ci) => k.outlines.forEach((o, oi) => {
        if (o.axis !== view.axis || o.slice !== view.slice || this.hidden.has(outlineKey(o))) return;
        lines(o.polygon, CLASS_COLOURS[ci % CLASS_COLOURS.length], si !== this.step);
      }));
      if (s.op === 'edit' && s.polygon && s.polygon.axis === view.axis && s.polygon.slice === view.slice)
        lines(s.polygon.points, s.mode === 'add' ? '#7dff6b' : '#ff5a4f', true);
      if (s.op === 'fill-between-slices' && s.axis === view.axis)
        for (const o of s.outlines || []) if (o.slice === view.slice) lines(o.polygon, '#ffffff', true);
    });
    g.restore();
  }

  render() {
    if (!this.edits) return;
    const recipe = this.recipe;
    this.steps.render(recipe, this.step, this.until);
    // The classes of the chosen classification.
    const list = $('classes');
    list.replaceChildren();
    this.classes.forEach((k, i) => {
      const li = document.createElement('li');
      li.dataset.index = String(i);
      if (i === this.cls) li.classList.add('selected');
      const swatch = document.createElement('span');
      swatch.className = 'swatch';
      swatch.style.background = CLASS_COLOURS[i % CLASS_COLOURS.length];
      li.append(swatch);
      const name = document.createElement('button');
      name.textContent = `${k.label || `class ${i + 1}`} · f ${k.f} · ${k.outlines.length} outline${k.outlines.length === 1 ? '' : 's'}`;
      name.addEventListener('click', () => { this.cls = i; this.render(); });
      const stats = document.createElement('span');
      stats.className = 'class-stats';
      const del = document.createElement('button');
      del.textContent = '✕';
      del.title = 'delete this class';
      del.disabled = this.classes.length === 1;
      del.addEventListener('click', () => this.change({type: 'class-delete', step: this.step, cls: i, value: k}));
      li.append(name, stats, del);
      list.append(li);
    });
    const k = this.classes[this.cls];
    $('f-range').value = k ? String(this.pendingF ?? k.f) : '2.5';
    $('f-number').value = k ? String(this.pendingF ?? k.f) : '';
    $('class-label').value = k ? k.label || '' : '';
    // The outlines of the chosen class.
    const outlines = $('outlines');
    outlines.replaceChildren();
    (k?.outlines || []).forEach((o, i) => {
      const li = document.createElement('li');
      const key = outlineKey(o);
      const go = document.createElement('button');
      go.textContent = `${i + 1}: ${o.axis} ${o.slice}, ${o.polygon.length} vertices`;
      go.title = 'go to its slice';
      go.addEventListener('click', () => {
        const at = [...this.wb.at];
        at[INDEX[o.axis]] = o.slice;
        const [ua, va] = AXES[o.axis];
        at[INDEX[ua]] = Math.round(o.polygon.reduce((s, p) => s + p[0], 0) / o.polygon.length);
        at[INDEX[va]] = Math.round(o.polygon.reduce((s, p) => s + p[1], 0) / o.polygon.length);
        this.wb.moveTo(at);
      });
      const hide = document.createElement('input');
      hide.type = 'checkbox';
      hide.checked = !this.hidden.has(key);
      hide.title = 'shown';
      hide.addEventListener('change', () => {
        if (hide.checked) this.hidden.delete(key); else this.hidden.add(key);
        this.wb.slices.forEach((s) => s.draw());
      });
      const del = document.createElement('button');
      del.textContent = '✕';
      del.title = 'delete this outline';
      del.className = 'outline-delete';
      del.addEventListener('click', () => this.change({type: 'outline-delete', step: this.step, cls: this.cls, index: i, outline: o}));
      li.append(hide, go, del);
      outlines.append(li);
    });
    const last = this.edits.done[this.edits.done.length - 1], next = this.edits.undone[this.edits.undone.length - 1];
    $('undo').disabled = !last;
    $('undo').textContent = last ? `undo ${labelOf(last)}` : 'undo';
    $('redo').disabled = !next;
    $('redo').textContent = next ? `redo ${labelOf(next)}` : 'redo';
    this.renderClassStats();
    this.wb.slices.forEach((s) => s.draw());
  }

  renderClassStats() {
    document.querySelectorAll('#classes li').forEach((li) => {
      const fit = this.fits?.[Number(li.dataset.index)];
      li.querySelector('.class-stats').textContent = fit ? `${fit.kept} kept, ${fit.rejected} rejected` : '';
    });
  }

  /** The voxel under the pointer, marked in colour space. */
  async pointerAt(at) {
    if (!at || this.wb.source.voxelType !== 'rgb8') return;
    const key = at.join(',');
    if (key === this.pointerKey) return;
    this.pointerKey = key;
    if (this.pointerBusy) return;  // one at a time; the last position is fetched next
    this.pointerBusy = true;
    try {
      while (this.pointerFetched !== this.pointerKey) {
        const k = this.pointerKey;
        const v = await getJson(voxelPath(this.wb.source.name, k.split(',')));
        this.pointerFetched = k;
        this.scatter.mark(v.value);
      }
    } catch (e) {
      this.failed(e);
    } finally {
      this.pointerBusy = false;
    }
  }

  async run() {
    if (!this.runnable(this.recipe)) { this.message('outline every colour class before running'); return; }
    const body = {kind: 'run', recipe: this.recipe};
    if (this.until !== null) body.until = this.until;
    try {
      const job = await postJson('/api/jobs', body);
      this.job = job.id;
      $('run').disabled = true;
      $('run-cancel').disabled = false;
      const bar = $('run-progress');
      bar.value = 0;
      const events = new EventSource(`/api/jobs/${job.id}/events`);
      const end = (text, kind) => {
        events.close();
        this.job = null;
        $('run').disabled = false;
        $('run-cancel').disabled = true;
        this.message(text, kind);
      };
      const ran = this.recipe;
      events.addEventListener('progress', (e) => {
        const p = JSON.parse(e.data).progress;
        if (p.total) bar.value = p.done / p.total;
      });
      events.addEventListener('done', (e) => {
        const r = JSON.parse(e.data).result;
        bar.value = 1;
        if (this.recipe === ran) this.steps.results = r.steps;
        this.render();
        end(`ran ${r.stepsRun} steps on the whole volume: ${r.statistics.voxels.toLocaleString('en')} voxels, hash ${r.hash.slice(0, 12)}`, 'done');
        document.body.dataset.run = r.hash;
      });
      events.addEventListener('failed', (e) => end(JSON.parse(e.data).error || 'the run failed'));
      events.onerror = () => { if (events.readyState === EventSource.CLOSED) end('the connection to the server was lost during the run'); };
      events.addEventListener('cancelled', () => end('the run was cancelled; nothing was written', 'done'));
    } catch (e) {
      this.failed(e);
    }
  }

  async cancelRun() {
    if (this.job) await postJson(`/api/jobs/${this.job}/cancel`, {}).catch((e) => this.failed(e));
  }
}
