// History: the versions of the entry being curated (newest first), the difference between two
// versions as an overlay of added (green) and removed (red) voxels on the visible slices with the
// recipe changes as JSON-patch lines (GET /api/diff), and the replay status of the atlas (a
// replay job: does every version's recipe still give its recorded mask, bit for bit).
import {getJson, postJson} from './api.js';
import {decodeMask, drawOverlay} from './overlays.js';

const $ = (id) => document.getElementById(id);
const ADDED = [80, 230, 90], REMOVED = [240, 70, 60];

/**
 * The recipe changes as lines; the numbers of a refitted ellipsoid (a consequence of a change of
 * samples or f, listed beside it) as one line per class.
 */
export function patchLines(ops) {
  const lines = [], refits = new Set();
  for (const op of ops) {
    const m = /^(.*\/classes\/\d+)\/ellipsoid(\/|$)/.exec(op.path);
    if (m) {
      if (!refits.has(m[1])) lines.push(`refit ${m[1]}/ellipsoid`);
      refits.add(m[1]);
      continue;
    }
    lines.push(`${op.op} ${op.path}${op.value !== undefined ? ' = ' + JSON.stringify(op.value).slice(0, 80) : ''}`);
  }
  return lines;
}

export class HistoryPanel {
  constructor(workbench, curator) {
    this.wb = workbench;
    this.curator = curator;
    this.diff = null;   // {from, to, overlays: {axis: {slice, box, image}}}
    this.request = 0;
    for (const view of this.wb.slices) view.layers.push((g, v) => this.layer(g, v));
    $('replay').addEventListener('click', () => this.replay());
    $('diff-clear').addEventListener('click', () => this.clear());
  }

  /** The versions of `entry` (nothing for a new one). */
  async show(entry) {
    this.entry = entry;
    const id = this.listRequest = (this.listRequest || 0) + 1;
    const list = $('versions');
    if (!entry) { list.replaceChildren(); return; }
    let log;
    try {
      log = await getJson(`/api/entries/${encodeURIComponent(entry)}/log`);
    } catch (e) {
      if (id !== this.listRequest) return;
      list.replaceChildren();
      if (e.status !== 404) this.curator.failed(e);
      return;
    }
    if (id !== this.listRequest) return;  // another entry was asked for meanwhile
    list.replaceChildren();
    for (const v of log.versions) {
      const li = document.createElement('li');
      li.dataset.version = String(v.version);
      const text = document.createElement('span');
      text.textContent = `v${v.version} · ${v.statistics?.voxels?.toLocaleString('en') ?? '?'} voxels · ${v.message || ''}`;
      text.title = `${v.time} by ${v.author}, mask ${v.maskHash}`;
      li.append(text);
      if (v.version > 1) {
        const b = document.createElement('button');
        b.textContent = `diff v${v.version - 1}`;
        b.className = 'version-diff';
        b.addEventListener('click', () => this.showDiff(`${entry}@${v.version - 1}`, `${entry}@${v.version}`).catch((e) => this.curator.failed(e)));
        li.append(b);
      }
      const open = document.createElement('button');
      open.textContent = 'open';
      open.title = 'curate from this version';
      open.addEventListener('click', () => this.curator.openEntry(entry, v.version));
      li.append(open);
      list.append(li);
    }
  }

  /** The difference from one version to another on the three visible slices. */
  async showDiff(from, to) {
    const id = ++this.request;
    const planes = this.wb.slices.map((s) => ({axis: s.axis, slice: s.slice}));
    const docs = await Promise.all(planes.map((p) =>
      getJson(`/api/diff?from=${encodeURIComponent(from)}&to=${encodeURIComponent(to)}&axis=${p.axis}&slice=${p.slice}`)));
    if (id !== this.request) return;
    const overlays = {};
    await Promise.all(docs.map(async (d, i) => {
      if (!d.overlay) return;
      const o = await decodeMask(d.overlay.png, null, {[d.overlay.added]: ADDED, [d.overlay.removed]: REMOVED});
      overlays[planes[i].axis] = {slice: planes[i].slice, ...o};
    }));
    if (id !== this.request) return;
    this.diff = {from, to, overlays};
    const d = docs[0];
    const text = $('diff-text');
    text.replaceChildren();
    const head = document.createElement('div');
    head.textContent = `${from} → ${to}: +${d.voxels.added.toLocaleString('en')} added, −${d.voxels.removed.toLocaleString('en')} removed, ${d.voxels.unchanged.toLocaleString('en')} unchanged`;
    text.append(head);
    for (const line of patchLines(d.recipe || [])) {
      const div = document.createElement('div');
      div.className = 'patch';
      div.textContent = line;
      text.append(div);
    }
    $('diff').hidden = false;
    document.body.dataset.diff = `${from}..${to}`;
    this.wb.slices.forEach((s) => s.draw());
    return d;
  }

  clear() {
    this.diff = null;
    ++this.request;
    $('diff').hidden = true;
    delete document.body.dataset.diff;
    this.wb.slices.forEach((s) => s.draw());
  }

  slicesMoved() {
    if (this.diff) this.showDiff(this.diff.from, this.diff.to).catch((e) => this.curator.failed(e));
  }

  layer(g, view) {
    const o = this.diff?.overlays[view.axis];
    if (o && o.slice === view.slice) drawOverlay(g, view, o, 0.8);
  }

  /** Replays every version of the atlas; shows how many give their recorded masks. */
  async replay() {
    const out = $('replay-status');
    out.textContent = 'replaying...';
    try {
      const job = await postJson('/api/jobs', {kind: 'replay'});
      const events = new EventSource(`/api/jobs/${job.id}/events`);
      await new Promise((resolve) => {
        events.addEventListener('progress', (e) => {
          const p = JSON.parse(e.data).progress;
          if (p.total) out.textContent = `replaying: ${p.done} of ${p.total} versions`;
        });
        events.addEventListener('done', (e) => {
          const r = JSON.parse(e.data).result;
          const bad = r.versions.filter((v) => !v.matched).map((v) => `${v.entry}@${v.version}`);
          out.textContent = `${r.matched} of ${r.versions.length} versions replay bit-identical` + (bad.length ? `; differ: ${bad.join(', ')}` : '');
          out.dataset.state = bad.length ? 'mismatch' : 'identical';
          resolve();
        });
        const fail = (e) => { out.textContent = e.data ? JSON.parse(e.data).error : 'the replay failed'; resolve(); };
        events.addEventListener('failed', fail);
        events.addEventListener('cancelled', fail);
        events.onerror = () => { if (events.readyState === EventSource.CLOSED) fail({data: JSON.stringify({error: 'the connection to the server was lost during the replay'})}); };
      }).finally(() => events.close());
    } catch (e) {
      out.textContent = e.message;
    }
  }
}
