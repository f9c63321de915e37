// The workbench page: sources, the crosshair shared by the three slice views, the entry browser
// (visibility per entry, search by name glob) and the 3-D view, all kept in the URL.
import {getJson} from './api.js';
import {readState, writeState} from './state.js';
import {SliceView} from './slices.js';
import {View3d} from './view3d.js';
import {Curator} from './curator.js';
import {HistoryPanel} from './history_panel.js';
import {CommitPanel} from './commit_panel.js';

class Workbench {
  constructor() {
    this.sources = [];
    this.source = null;
    this.at = [0, 0, 0];
    this.entries = [];
    this.hidden = new Set();
    this.camera = {azimuth: 0, elevation: 20, distance: 1.6};
    this.window = '';
    this.slices = [...document.querySelectorAll('figure.slice')].map((f) => new SliceView(f, this));
    this.view3d = new View3d(document.getElementById('view3d'), this);
    this.curator = new Curator(this);
    this.history = new HistoryPanel(this, this.curator);
    this.commit = new CommitPanel(this, this.curator, this.history);
    this.curator.attach(this.history, this.commit);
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
      this.slices.forEach((s) => s.load());
    });
    document.getElementById('entry-search').addEventListener('input', (e) => this.loadEntries(e.target.value.trim()));
    this.hidden = new Set(state.hidden);
    if (state.camera) this.camera = state.camera;
    const name = this.sources.some((s) => s.name === state.source) ? state.source : this.sources[0]?.name;
    if (!name) { this.status('the atlas has no sources'); return; }
    select.value = name;
    await this.loadEntries('');
    await this.useSource(name, state.at);
    document.getElementById('curate-open').addEventListener('click', () => {
      const entry = document.getElementById('curate-entry').value.trim();
      if (entry) this.curator.openEntry(entry);
    });
    document.getElementById('curate-new').addEventListener('click', () => this.curator.startNew());
    this.curator.startNew();
  }

  /** An entry was committed: the browser lists it. */
  entriesChanged() {
    return this.loadEntries(document.getElementById('entry-search').value.trim());
  }

  pointerAt(at) { this.curator.pointerAt(at); }

  async useSource(name, at) {
    this.source = this.sources.find((s) => s.name === name);
    const d = this.source.dims;
    const inside = at && at.every((v, a) => Number.isInteger(v) && v >= 0 && v < d[a]);
    this.at = inside ? at : d.map((n) => Math.floor(n / 2));
    await this.moveTo(this.at);
    this.view3d.update();
  }

  async loadEntries(glob) {
    const q = glob ? `?name=${encodeURIComponent(glob)}` : '';
    this.entries = (await getJson('/api/entries' + q)).entries.filter((e) => e.kind === 'mask');
    const list = document.getElementById('entries');
    list.replaceChildren();
    for (const e of this.entries) {
      const li = document.createElement('li');
      const box = document.createElement('input');
      box.type = 'checkbox';
      box.checked = !this.hidden.has(e.entry);
      box.dataset.entry = e.entry;
      box.addEventListener('change', () => {
        if (box.checked) this.hidden.delete(e.entry); else this.hidden.add(e.entry);
        this.saveState();
        this.view3d.update();
      });
      const label = document.createElement('label');
      label.textContent = `${e.entry}@${e.version}`;
      label.title = [e.partOf && `part of ${e.partOf}`, e.ontology, (e.tags || []).join(' ')].filter(Boolean).join(' · ');
      li.append(box, label);
      list.append(li);
    }
    if (this.source) this.view3d.update();
  }

  visibleEntries() {
    return this.entries.filter((e) => !this.hidden.has(e.entry) && e.source === this.source.name).map((e) => e.entry);
  }

  async moveTo(at) {
    this.at = at;
    this.saveState();
    const t0 = performance.now();
    this.curator.slicesMoved();
    this.history.slicesMoved();
    await Promise.all(this.slices.map((s) => s.load().catch((e) => this.status(e.message))));
    this.record('slice', performance.now() - t0);
    this.showVoxel();
  }

  async showVoxel() {
    const [x, y, z] = this.at;
    try {
      const v = await getJson(`/api/sources/${encodeURIComponent(this.source.name)}/voxel?x=${x}&y=${y}&z=${z}`);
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

  saveState() {
    writeState({source: this.source?.name || '', at: this.at, hidden: [...this.hidden], camera: this.camera});
  }
}

const wb = new Workbench();
window.workbench = wb;  // for the browser tests and the console
wb.start().catch((e) => wb.status(e.message));
