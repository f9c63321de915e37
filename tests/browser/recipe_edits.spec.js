// The workbench's model of an edited recipe (atlas/web/js/recipe_edits.js), without a browser:
// undo and redo walk the list of changes, and a rebase replays them on another base, applying a
// change only where what it changed is still there.
const {test, expect} = require('@playwright/test');
const path = require('path');
const {pathToFileURL} = require('url');

const load = () => import(pathToFileURL(path.join(__dirname, '..', '..', 'atlas', 'web', 'js', 'recipe_edits.js')).href);
const source = {name: 'rgb', contentHash: 'e'.repeat(64)};
const outline = (slice) => ({axis: 'z', slice, polygon: [[0, 0], [4, 0], [4, 4]]});

test('undo, redo and labels', async () => {
  const {RecipeEdits, newRecipe, labelOf} = await load();
  const edits = new RecipeEdits(newRecipe(source));
  edits.apply({type: 'outline-add', step: 0, cls: 0, outline: outline(3), number: 1});
  edits.apply({type: 'class-set', step: 0, cls: 0, key: 'f', from: 2.5, to: 3});
  expect(labelOf(edits.done[1])).toBe('f 2.5 -> 3');
  expect(edits.recipe.steps[0].ellipsoids.classes[0].f).toBe(3);
  expect(labelOf(edits.undo())).toBe('f 2.5 -> 3');
  expect(edits.recipe.steps[0].ellipsoids.classes[0].f).toBe(2.5);
  edits.redo();
  expect(edits.recipe.steps[0].ellipsoids.classes[0].f).toBe(3);
  // A change that does not apply changes nothing and is not recorded.
  expect(() => edits.apply({type: 'outline-delete', step: 0, cls: 0, index: 5, outline: outline(9)})).toThrow('no outline 6');
  expect(edits.done).toHaveLength(2);
  // A new change drops what was undone.
  edits.undo();
  edits.apply({type: 'step-add', index: 1, step: {op: 'open', radius: 1}});
  expect(edits.redo()).toBeNull();
});

test('a rebase replays what still applies and reports the rest', async () => {
  const {RecipeEdits, newRecipe, applyChange} = await load();
  const base = applyChange(newRecipe(source), {type: 'outline-add', step: 0, cls: 0, outline: outline(3)});
  const edits = new RecipeEdits(base);
  edits.apply({type: 'class-set', step: 0, cls: 0, key: 'f', from: 2.5, to: 3});
  edits.apply({type: 'step-add', index: 1, step: {op: 'fill-holes'}});  // after the last step
  edits.apply({type: 'outline-delete', step: 0, cls: 0, index: 0, outline: outline(3)});
  // Theirs: f changed to 2, a step added, the outline kept.
  let theirs = applyChange(base, {type: 'class-set', step: 0, cls: 0, key: 'f', from: 2.5, to: 2});
  theirs = applyChange(theirs, {type: 'step-add', index: 1, step: {op: 'open', radius: 1}});
  const dropped = edits.rebase(theirs);
  // Their f stays (mine was a change from 2.5); my step goes after theirs; the outline goes.
  expect(dropped.map((d) => d.why)).toEqual(['the f of class 1 is no longer what was changed']);
  expect(edits.recipe.steps[0].ellipsoids.classes[0].f).toBe(2);
  expect(edits.recipe.steps.map((s) => s.op)).toEqual(['classify', 'open', 'fill-holes']);
  expect(edits.recipe.steps[0].ellipsoids.classes[0].outlines).toHaveLength(0);
  // An outline deleted there already is not deleted again in its place.
  const gone = applyChange(theirs, {type: 'outline-delete', step: 0, cls: 0, index: 0, outline: outline(3)});
  const other = applyChange(gone, {type: 'outline-add', step: 0, cls: 0, outline: outline(7)});
  const again = new RecipeEdits(base);
  again.apply({type: 'outline-delete', step: 0, cls: 0, index: 0, outline: outline(3)});
  expect(again.rebase(other).map((d) => d.why)).toEqual(['outline 1 of class 1 is no longer what was changed']);
  expect(again.recipe.steps[0].ellipsoids.classes[0].outlines).toEqual([outline(7)]);
});
