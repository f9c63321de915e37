// Commit: the recipe being curated becomes a new version of an entry (POST
// /api/entries/NAME/versions) with its part-of parent, ontology id, tags and message, on top of
// the version it was opened from (`expectVersion`). When another commit got there first (409),
// the conflict dialog shows what that commit changed (the diff overlay and the recipe changes)
// and lets the curator rebase (replay their own changes on the version that won, then look and
// commit again) or overwrite (commit their recipe as it is, on top of the version that won, which
// stays in the history). Nothing is lost either way.
import {getJson, postJson, ApiError} from './api.js';
import {patchLines} from './history_panel.js';

const $ = (id) => document.getElementById(id);

export class CommitPanel {
  constructor(workbench, curator, history) {
    this.wb = workbench;
    this.curator = curator;
    this.history = history;
    this.expect = null;   // the version the recipe was opened from, or null for a new entry
    $('commit').addEventListener('click', () => this.commit(this.expect));
    $('conflict-rebase').addEventListener('click', () => this.rebase());
    $('conflict-overwrite').addEventListener('click', () => {
      $('conflict').close();
      this.commit(this.winner.version);
    });
    $('conflict-cancel').addEventListener('click', () => $('conflict').close());
  }

  /** The form for an entry's version (its metadata), or for a new entry. */
  fill(entry) {
    this.opened = entry || null;  // its metadata: a field emptied since is cleared on commit
    $('commit-name').value = entry?.entry || '';
    $('commit-part-of').value = entry?.partOf || '';
    $('commit-ontology').value = entry?.ontology || '';
    $('commit-tags').value = (entry?.tags || []).join(', ');
    $('commit-message').value = '';
    this.setExpect(entry ? entry.version : null);
  }

  setExpect(version) {
    this.expect = version;
    $('commit-expect').textContent = version ? `on top of v${version}` : 'a new entry';
  }

  async commit(expectVersion) {
    const name = $('commit-name').value.trim();
    if (!name) { this.curator.message('give the entry a name'); return; }
    if (!this.curator.runnable(this.curator.recipe)) { this.curator.message('outline every colour class before committing'); return; }
    const recipe = {...this.curator.recipe, object: name};
    const body = {recipe, message: $('commit-message').value.trim() || this.curator.summary()};
    const partOf = $('commit-part-of').value.trim(), ontology = $('commit-ontology').value.trim();
    const tags = $('commit-tags').value.split(',').map((t) => t.trim()).filter(Boolean);
    // Left out, a field keeps the previous version's value; emptied, it is cleared ('' or []).
    const had = this.opened && this.opened.entry === name ? this.opened : null;
    if (partOf || had?.partOf) body.partOf = partOf;
    if (ontology || had?.ontology) body.ontology = ontology;
    if (tags.length || had?.tags?.length) body.tags = tags;
    // 0: a new entry, which must not exist yet (a name taken meanwhile is a conflict).
    body.expectVersion = expectVersion || 0;
    $('commit').disabled = true;
    try {
      const v = await postJson(`/api/entries/${encodeURIComponent(name)}/versions`, body);
      this.setExpect(v.version);
      this.opened = {entry: v.entry, partOf: body.partOf, ontology: body.ontology, tags: body.tags};
      this.curator.committed(recipe, v);
      this.curator.message(`committed ${v.entry}@${v.version}: ${v.statistics.voxels.toLocaleString('en')} voxels, mask ${v.maskHash.slice(0, 12)}`, 'done');
      document.body.dataset.committed = `${v.entry}@${v.version}`;
      await this.history.show(v.entry);
      await this.wb.entryCommitted();
    } catch (e) {
      if (e instanceof ApiError && e.status === 409 && e.body?.version) await this.conflict(name, expectVersion, e.body.version);
      else this.curator.failed(e);
    } finally {
      $('commit').disabled = false;
    }
  }

  /** Another commit won: what it changed, and the choice. */
  async conflict(name, mine, winner) {
    this.winner = winner;
    this.conflictEntry = name;
    $('conflict-text').textContent = mine
      ? `${name} is at v${winner.version} (“${winner.message || ''}”, ${winner.time}), not v${mine}, which this recipe was opened from.`
      : `${name} already exists, at v${winner.version} (“${winner.message || ''}”, ${winner.time}); this recipe was started as a new entry.`;
    $('conflict-overwrite').textContent = `Overwrite: commit mine as v${winner.version + 1}`;
    $('conflict-rebase').textContent = `Rebase my changes onto v${winner.version}`;
    $('conflict').showModal();
    if (!mine) {
      $('conflict-diff').textContent = 'rebase replays this recipe\'s changes on that version; overwrite commits this recipe on top of it';
      return;
    }
    try {
      const d = await this.history.showDiff(`${name}@${mine}`, `${name}@${winner.version}`);
      $('conflict-diff').textContent = [`${name}@${mine} → ${name}@${winner.version}: +${d.voxels.added} added, −${d.voxels.removed} removed`,
                                        ...patchLines(d.recipe || [])].join('\n');
    } catch (e) {
      $('conflict-diff').textContent = e.message;
    }
  }

  async rebase() {
    $('conflict').close();
    const name = this.conflictEntry, version = this.winner.version;
    try {
      const theirs = await getJson(`/api/entries/${encodeURIComponent(name)}?version=${version}`);
      const dropped = this.curator.rebase(theirs.recipe);
      this.setExpect(version);
      this.curator.message(`rebased onto ${name}@${version}: ${this.curator.edits.done.length} change(s) replayed` +
        (dropped.length ? `, ${dropped.length} no longer apply: ${dropped.map((d) => d.why).join('; ')}` : '') +
        '; look at the preview, then commit', dropped.length ? 'error' : 'done');
    } catch (e) {
      this.curator.failed(e);
    }
  }
}
