// The workbench page: the wiring of its parts around one state (the source, the crosshair shared
// by the three slice views, the entry browser's query, hidden entries and styles, the 3-D view's
// cameras, cuts and saved views), all kept in the URL (state.js). The parts: slices.js (the slice
// views), entries.js (the entry browser and downloads), view3d.js (the 3-D view, with cuts.js and
// views.js), curator.js (the curator's loop, with history_panel.js and commit_panel.js).
import {getJson, voxelPath} from './api.js';
import {readState, writeState} from './state.js';
import {SliceView} from './slices.js';
import {View3d} from './view3d.js';
import {Curator} from './curator.js';
import {HistoryPanel} from './history_panel.js';
import {CommitPanel} from './commit_panel.js';
import {EntryBrowser} from './entries.js';

class Workbench {
  constructor() {
    this.sources = [];
    this.source = null;
    this.at = [0, 0, 0];
    this.filter = {glob: '', tag: '', ontology: '', under: ''};
    this.hidden = new Set();
    this.styles = new Map();
    this.cuts = [];
    this.camera = {azimuth: 0, elevation: 20, distance: 1.6, pan: [0, 0, 0]};
    this.endo = null;
    this.views = new Map();
    this.window = '';
    this.ready = false;  // true once a source is shown: the 3-D view renders from then on
    this.slices = [...document.querySelectorAll('figure.slice')].map((f) => new SliceView(f, this));
    this.view3d = new View3d(document.getElementById('view3d'), this);
    this.curator = new Curator(this);
    this.history = new HistoryPanel(this, this.curator);
    this.commit = new CommitPanel(this, this.curator, this.history);
    this.curator.attach(this.history, this.commit);
    this.browser = new EntryBrowser(document.getElementById('entries-panel'), this);
    this.timings = {};  // per kind of update, its latencies in ms (the browser tests print them)
  }

  /** Records how long an update took until it showed. */
  record(kind, ms) {
    (this.timings[kind] ||= []).push(ms);
  }

  status(text) { document.getElementById('status').textContent = text; }

  async start() {
    const state = readState();
    this.sources = (await getJson('/api/sources')).sources;
    const select = document.getElementById('source');
    for (const s of this.sources) select.add(new Option(`${s.name} (${s.modality}, ${s.dims.join('x')})`, s.name));
    select.addEventListener('change', () => this.useSource(select.value, null));
    document.getElementById('window').addEventListener('change', (e) => {
      this.window = e.target.value.trim();
      this.slices.forEach((s) => s.load().catch((x) => this.status(`window: ${x.message}`)));
    });
    Object.assign(this, {filter: state.filter, hidden: new Set(state.hidden), styles: state.styles, cuts: state.cuts,
                         endo: state.endo, views: state.views});
    if (state.camera) this.camera = state.camera;
    const name = this.sources.some((s) => s.name === state.source) ? state.source : this.sources[0]?.name;
    if (!name) { this.status('the atlas has no sources'); return; }
    select.value = name;
    this.source = this.sources.find((s) => s.name === name);
    await this.browser.load();
    await this.useSource(name, state.at);
    document.getElementById('curate-open').addEventListener('click', () => {
      const entry = document.getElementById('curate-entry').value.trim();
      if (entry) this.curator.openEntry(entry);
    });
    document.getElementById('curate-new').addEventListener('click', () => this.curator.startNew());
    this.curator.startNew();
  }

  /** An entry was committed: the browser lists it. */
  entryCommitted() { return this.browser.reload(); }

  pointerAt(at) { this.curator.pointerAt(at); }

  async useSource(name, at) {
    const source = this.sources.find((s) => s.name === name);
    if (!source) { this.status(`the atlas has no source '${name}'`); return; }
    this.source = source;
    document.getElementById('source').value = name;
    // A recipe is of one source: another source starts a new one.
    if (this.curator.edits && this.curator.recipe.source.name !== name) this.curator.startNew();
    const d = this.source.dims;
    const inside = at && at.every((v, a) => Number.isInteger(v) && v >= 0 && v < d[a]);
    this.at = inside ? at : d.map((n) => Math.floor(n / 2));
    this.view3d.show();
    this.browser.refresh();
    this.ready = true;
    await this.moveTo(this.at);
    this.view3d.update();
  }

  /** The entry browser's list, visibility or styles changed. */
  entriesChanged() {
    this.saveState();
    if (this.ready) this.view3d.update();
  }

  sceneEntries() { return this.browser.sceneEntries(); }
  visibleEntries() { return this.browser.visibleNames(); }
  selectionName() { return this.browser.selectionName(); }

  async moveTo(at) {
    this.at = at;
    this.saveState();
    const t0 = performance.now();
    this.curator.slicesMoved();
    this.history.slicesMoved();
    let failed = false;
    await Promise.all(this.slices.map((s) => s.load().catch((e) => { failed = true; this.status(e.message); })));
    if (!failed) this.record('slice', performance.now() - t0);
    this.showVoxel();
  }

  async showVoxel() {
    const [x, y, z] = this.at;
    const id = this.voxelRequest = (this.voxelRequest || 0) + 1;
    try {
      const v = await getJson(voxelPath(this.source.name, this.at));
      if (id !== this.voxelRequest) return;  // the crosshair moved on meanwhile
      const inside = v.entries.map((e) => e.entry).join(', ') || 'no entry';
      document.getElementById('voxel').textContent = `(${x}, ${y}, ${z}) = ${JSON.stringify(v.value)}: ${inside}`;
    } catch (e) {
      this.status(e.message);
    }
  }

  cameraMoved() {
    this.saveState();
    this.view3d.update();
  }

  /** Writes the view into the URL, once the changes pause for 100 ms (browsers ignore bursts). */
  saveState() {
    clearTimeout(this.stateTimer);
    this.stateTimer = setTimeout(() => this.writeStateNow(), 100);
  }

  writeStateNow() {
    writeState({source: this.source?.name || '', at: this.at, filter: this.filter, hidden: this.hidden, styles: this.styles,
                cuts: this.cuts, camera: this.camera, endo: this.endo, views: this.views});
  }
}

const wb = new Workbench();
window.workbench = wb;  // for the browser tests and the console
wb.start().catch((e) => wb.status(e.message));
