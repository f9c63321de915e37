// The entry browser (the left panel): the atlas's entries as their part-of tree (each entry's
// partOf names its parent), nested and collapsible, narrowed by the `ls` queries (GET /api/entries
// with name glob, tags, ontology id and under; the matches are shown with their ancestors, which
// are greyed where they do not match themselves). Per mask entry: a box for its visibility, a
// colour ("texture", the real tissue colour, until one is picked; ↺ goes back to texture) and an
// opacity slider; a group's box shows and hides every mask under it. What the 3-D view renders is
// the matching masks of the current source that are not hidden, with their styles (sceneEntries).
// Below the tree: downloads of the shown entries, as one 3D Slicer segmentation (.seg.nrrd) or as
// glTF meshes, one entry per file (the export holds one entry per mesh file).
import {getJson, blob, download} from './api.js';

const NAME = /^[A-Za-z0-9][A-Za-z0-9_.-]{0,127}$/;
const ONTOLOGY = /^[A-Za-z][A-Za-z0-9]{0,15}:[A-Za-z0-9_.-]{1,64}$/;

/** Why a name glob is not one (null when it is): names' characters, '*', '?' and closed [..]. */
export function globError(glob) {
  if (glob.length > 128) return 'a name glob is at most 128 characters';
  const bad = glob.match(/[^A-Za-z0-9_.\-*?[\]!^]/);
  if (bad) return `'${bad[0]}' cannot be part of an entry name: use letters, digits, '_', '-', '.', and * ? [..]`;
  let open = false;
  for (let i = 0; i < glob.length; i++) {
    if (glob[i] === '[') {
      if (open) return `'[' inside a [..] set at ${i + 1}`;
      open = true;
      if (glob[i + 1] === '!' || glob[i + 1] === '^') i++;
      if (glob[i + 1] === ']') return `an empty [] set at ${i + 1}`;
    } else if (glob[i] === ']') {
      if (!open) return `']' without its '[' at ${i + 1}`;
      open = false;
    }
  }
  return open ? "a '[' set is not closed with ']'" : null;
}

/** The query's problems, one message, or null; and the API query string. */
export function queryOf(filter) {
  const p = new URLSearchParams();
  const tags = filter.tag.split(/[\s,]+/).filter(Boolean);
  if (filter.glob) {
    const why = globError(filter.glob);
    if (why) return {error: `name glob '${filter.glob}': ${why}`, field: 'glob'};
    p.set('name', filter.glob);
  }
  for (const t of tags) {
    if (!NAME.test(t)) return {error: `tag '${t}' is not a name (letters, digits, '_', '-', '.')`, field: 'tag'};
    p.append('tag', t);
  }
  if (filter.ontology) {
    if (!ONTOLOGY.test(filter.ontology)) return {error: `ontology '${filter.ontology}' is not PREFIX:ID, such as FMA:7203`, field: 'ontology'};
    p.set('ontology', filter.ontology);
  }
  if (filter.under) {
    if (!NAME.test(filter.under)) return {error: `under '${filter.under}' is not an entry or group name`, field: 'under'};
    p.set('under', filter.under);
  }
  return {query: p.toString()};
}

const hex = (c) => c.slice(1).match(/../g).map((h) => Math.round(parseInt(h, 16) / 255 * 1e4) / 1e4);

export class EntryBrowser {
  constructor(panel, workbench) {
    this.panel = panel;
    this.wb = workbench;
    this.all = new Map();       // every entry of the atlas by name
    this.matched = new Set();   // the names the query matches
    this.children = new Map();  // name -> child names (of the entries shown)
    this.collapsed = new Set();
    this.rows = new Map();      // name -> its <li>
    this.request = 0;
    this.inputs = {glob: '#entry-search', tag: '#entry-tag', ontology: '#entry-ontology', under: '#entry-under'};
    for (const [k, sel] of Object.entries(this.inputs)) {
      const input = panel.querySelector(sel);
      this.inputs[k] = input;
      let timer = null;
      input.addEventListener('input', () => { clearTimeout(timer); timer = setTimeout(() => this.search(), 250); });
      input.addEventListener('change', () => { clearTimeout(timer); this.search(); });
    }
    panel.querySelector('#entries-all').addEventListener('click', () => this.setVisible(this.shownMasks(), true));
    panel.querySelector('#entries-none').addEventListener('click', () => this.setVisible(this.shownMasks(), false));
    panel.querySelector('#gltf-entry').addEventListener('change', () => this.showDownloads());
    // The server names its files (entries.seg.nrrd); fetched here, they get the selection's name,
    // and a refused export shows its message.
    for (const a of panel.querySelectorAll('.downloads a')) a.addEventListener('click', (e) => { e.preventDefault(); this.fetchDownload(a); });
  }

  /** The query from the inputs, written into the URL, then the list. */
  search() {
    for (const [k, input] of Object.entries(this.inputs)) this.wb.filter[k] = input.value.trim();
    this.wb.saveState();
    return this.load();
  }

  /** The list again from the atlas (an entry was committed). */
  async reload() {
    // Fetched before the old list goes, so that the tree works on meanwhile.
    const all = await getJson('/api/entries');
    this.all = new Map(all.entries.map((e) => [e.entry, e]));
    this.panel.querySelector('#entry-names').replaceChildren(...[...this.all.keys()].map((n) => new Option('', n)));
    return this.load();
  }

  async load() {
    for (const [k, input] of Object.entries(this.inputs)) if (input.value.trim() !== this.wb.filter[k]) input.value = this.wb.filter[k];
    const id = ++this.request;
    const q = queryOf(this.wb.filter);
    for (const [k, input] of Object.entries(this.inputs)) input.classList.toggle('invalid', q.field === k);
    if (q.error) {
      this.wb.status(q.error);
      this.panel.querySelector('#entries-message').textContent = q.error;
      return;
    }
    try {
      const [all, matched] = await Promise.all([
        this.all.size ? null : getJson('/api/entries'),
        q.query ? getJson('/api/entries?' + q.query) : null,
      ]);
      if (id !== this.request) return;  // a newer query is on its way
      if (all) {
        this.all = new Map(all.entries.map((e) => [e.entry, e]));
        this.panel.querySelector('#entry-names').replaceChildren(...[...this.all.keys()].map((n) => new Option('', n)));
      }
      this.matched = new Set(matched ? matched.entries.map((e) => e.entry) : this.all.keys());
      this.panel.querySelector('#entries-message').textContent = this.matched.size ? '' : 'no entry matches the query';
      if (q.query) this.wb.status(`${this.matched.size} entr${this.matched.size === 1 ? 'y matches' : 'ies match'}`);
    } catch (e) {
      if (id !== this.request) return;
      this.matched = new Set();
      this.inputs[e.field === '/under' ? 'under' : e.field === '/ontology' ? 'ontology' : e.field === '/tag' ? 'tag' : 'glob'].classList.add('invalid');
      this.panel.querySelector('#entries-message').textContent = e.message;
      this.wb.status(`entries: ${e.message}`);
    }
    this.build();
    this.wb.entriesChanged();
  }

  parentOf(name) {
    const p = this.all.get(name)?.partOf;
    return p && this.all.has(p) && p !== name ? p : '';
  }

  /** The tree of the matching entries and their ancestors. */
  build() {
    const shown = new Set();
    for (const name of this.matched) {
      for (let n = name, depth = 0; n && !shown.has(n) && depth < 64; n = this.parentOf(n), depth++) shown.add(n);
    }
    this.children = new Map([...shown].map((n) => [n, []]));
    const roots = [];
    for (const n of [...shown].sort()) {
      const p = this.parentOf(n);
      if (p && shown.has(p)) this.children.get(p).push(n); else roots.push(n);
    }
    this.rows = new Map();
    const list = this.panel.querySelector('#entries');
    list.replaceChildren(...roots.map((n) => this.row(n)));
    this.refresh();
  }

  row(name) {
    const e = this.all.get(name);
    const li = document.createElement('li');
    li.dataset.name = name;
    li.classList.toggle('context', !this.matched.has(name));
    const line = document.createElement('div');
    line.className = 'entry-line';
    const kids = this.children.get(name);
    const twisty = document.createElement('button');
    twisty.className = 'twisty';
    if (kids.length) {
      twisty.title = 'show or hide the entries part of this one';
      twisty.addEventListener('click', () => {
        if (this.collapsed.has(name)) this.collapsed.delete(name); else this.collapsed.add(name);
        this.refresh();
      });
    } else {
      twisty.disabled = true;
      twisty.classList.add('leaf');
    }
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.dataset.entry = name;
    const label = document.createElement('label');
    label.textContent = e.kind === 'group' ? name : `${name}@${e.version}`;
    label.title = [e.kind, e.partOf && `part of ${e.partOf}`, e.ontology, (e.tags || []).join(' '), e.source && `on ${e.source}`]
      .filter(Boolean).join(' · ');
    label.addEventListener('click', () => box.click());
    line.append(twisty, box, label);
    if (e.kind === 'group' || !this.matched.has(name)) {
      box.title = 'show or hide every entry under this one';
      box.addEventListener('change', () => this.setVisible(this.masksUnder(name), box.checked));
    } else {
      box.addEventListener('change', () => this.setVisible([name], box.checked));
      line.append(...this.styleControls(name));
    }
    li.append(line);
    if (kids.length) {
      const ul = document.createElement('ul');
      ul.append(...kids.map((k) => this.row(k)));
      li.append(ul);
    }
    this.rows.set(name, li);
    return li;
  }

  styleControls(name) {
    const colour = document.createElement('input');
    colour.type = 'color';
    colour.className = 'entry-colour';
    colour.dataset.styleOf = name;
    colour.title = 'an artificial colour for this entry (texture: the real tissue colour)';
    const texture = document.createElement('button');
    texture.className = 'entry-texture';
    texture.dataset.styleOf = name;
    texture.textContent = '↺';
    texture.title = 'back to texture: the real tissue colour';
    const opacity = document.createElement('input');
    Object.assign(opacity, {type: 'range', min: '0.05', max: '1', step: '0.05', className: 'entry-opacity'});
    opacity.dataset.styleOf = name;
    opacity.title = 'opacity';
    const style = () => this.wb.styles.get(name) || {colour: 'texture', opacity: 1};
    const set = (change) => {
      this.wb.styles.set(name, {...style(), ...change});
      this.refreshStyle(name);
      this.wb.entriesChanged();
    };
    colour.addEventListener('input', () => set({colour: colour.value}));
    texture.addEventListener('click', () => set({colour: 'texture'}));
    opacity.addEventListener('input', () => set({opacity: Number(opacity.value)}));
    return [colour, texture, opacity];
  }

  /** The masks under a name (itself included) that the query matches. */
  masksUnder(name) {
    const out = [];
    const walk = (n) => {
      if (this.matched.has(n) && this.all.get(n).kind === 'mask') out.push(n);
      for (const k of this.children.get(n) || []) walk(k);
    };
    walk(name);
    return out;
  }

  shownMasks() {
    return [...this.matched].filter((n) => this.all.get(n)?.kind === 'mask');
  }

  setVisible(names, visible) {
    for (const n of names) { if (visible) this.wb.hidden.delete(n); else this.wb.hidden.add(n); }
    this.refresh();
    this.wb.entriesChanged();
  }

  /** Boxes, indeterminate groups, collapsed subtrees and styles from the state. */
  refresh() {
    const src = this.wb.source?.name;
    for (const [name, li] of this.rows) {
      const e = this.all.get(name);
      const box = li.querySelector(':scope > .entry-line > input[type=checkbox]');
      const masks = e.kind === 'mask' && this.matched.has(name) ? [name] : this.masksUnder(name);
      const on = masks.filter((n) => !this.wb.hidden.has(n)).length;
      box.checked = masks.length > 0 && on === masks.length;
      box.indeterminate = on > 0 && on < masks.length;
      box.disabled = masks.length === 0;
      li.classList.toggle('other-source', e.kind === 'mask' && !!src && e.source !== src);
      li.classList.toggle('collapsed', this.collapsed.has(name));
      const twisty = li.querySelector(':scope > .entry-line > .twisty');
      if (!twisty.classList.contains('leaf')) twisty.textContent = this.collapsed.has(name) ? '▸' : '▾';
      if (e.kind === 'mask' && this.matched.has(name)) this.refreshStyle(name);
    }
    this.showDownloads();
  }

  refreshStyle(name) {
    const li = this.rows.get(name);
    if (!li) return;
    const st = this.wb.styles.get(name) || {colour: 'texture', opacity: 1};
    const colour = li.querySelector(':scope > .entry-line > .entry-colour');
    colour.classList.toggle('texture', st.colour === 'texture');
    if (st.colour !== 'texture' && colour.value !== st.colour) colour.value = st.colour;
    li.querySelector(':scope > .entry-line > .entry-texture').hidden = st.colour === 'texture';
    const opacity = li.querySelector(':scope > .entry-line > .entry-opacity');
    if (Number(opacity.value) !== st.opacity) opacity.value = String(st.opacity);
  }

  /** The shown masks on the current source: matched, not hidden. */
  visibleNames() {
    const src = this.wb.source?.name;
    return this.shownMasks().filter((n) => !this.wb.hidden.has(n) && this.all.get(n).source === src).sort();
  }

  /** The scene's entries (schema/scene.schema.json) with their colours and opacities. */
  sceneEntries() {
    return this.visibleNames().map((name) => {
      const st = this.wb.styles.get(name);
      const entry = {name};
      if (st && st.colour !== 'texture') entry.colour = hex(st.colour);
      if (st && st.opacity !== 1) entry.opacity = st.opacity;
      return entry;
    });
  }

  /** A name for the shown entries, for file names: the one entry, or their nearest common group. */
  selectionName() {
    const names = this.visibleNames();
    if (names.length === 1) return names[0];
    const chain = (n) => { const c = []; for (let p = this.parentOf(n); p && c.length < 64; p = this.parentOf(p)) c.push(p); return c; };
    if (names.length === 0) return 'nothing';
    let common = chain(names[0]);
    for (const n of names.slice(1)) { const c = new Set([n, ...chain(n)]); common = common.filter((p) => c.has(p)); }
    return common[0] || 'entries';
  }

  async fetchDownload(a) {
    if (!a.getAttribute('href')) { this.wb.status('nothing to download: no entry is shown'); return; }
    try {
      download(await blob(a.getAttribute('href')), a.download);
      this.wb.status(`downloaded ${a.download}`);
    } catch (e) {
      this.wb.status(`download: ${e.message}`);
    }
  }

  showDownloads() {
    const names = this.visibleNames();
    const seg = this.panel.querySelector('#download-seg');
    const gltf = this.panel.querySelector('#download-gltf');
    const pick = this.panel.querySelector('#gltf-entry');
    const note = this.panel.querySelector('#download-note');
    if (names.length === 0) {
      seg.removeAttribute('href');
      seg.setAttribute('aria-disabled', 'true');
      note.textContent = 'no entry shown: nothing to download';
    } else {
      seg.href = `/api/export?format=seg.nrrd&entries=${names.map(encodeURIComponent).join(',')}`;
      seg.download = `${this.selectionName()}.seg.nrrd`;
      seg.removeAttribute('aria-disabled');
      seg.title = `the ${names.length} shown entr${names.length === 1 ? 'y' : 'ies'} as one 3D Slicer segmentation`;
      note.textContent = names.length > 1 ? 'glTF: one entry per file' : '';
    }
    const keep = names.includes(pick.value) ? pick.value : names[0];
    pick.replaceChildren(...names.map((n) => new Option(n, n)));
    pick.disabled = names.length === 0;
    if (keep) pick.value = keep;
    if (keep) {
      gltf.href = `/api/export?format=gltf&entries=${encodeURIComponent(keep)}`;
      gltf.download = `${keep}.gltf`;
      gltf.removeAttribute('aria-disabled');
    } else {
      gltf.removeAttribute('href');
      gltf.setAttribute('aria-disabled', 'true');
    }
  }
}
