// The 3-D view, rendered by the project's ray caster (POST /api/render). Two cameras (views.js):
// the orbit camera (drag to orbit, Shift-drag or right-drag to pan, wheel to zoom; the named
// anatomical views and views saved by name set it) and the endoscope, whose eye starts at the
// slice crosshair inside the volume and moves with the keyboard (W/S forward and back, A/D and
// Left/Right turn, Up/Down look up and down, Q/E rise and sink; Shift for longer steps; drag to
// look around, wheel to move) while the crosshair follows it. Cut planes (cuts.js) follow Alt-drag.
// Frames are progressive: while the camera moves the coarse pass is asked for (every 4th pixel in
// each direction, drawn scaled up), and when it rests for 200 ms the rest pass, which the server
// completes from the coarse pass it kept (it traces the other 15 pixels in 16); each request
// carries this view's client id, so the server cancels the frame a newer one superseded (it
// answers 409, ignored here), and a frame older than the one drawn is dropped.
// The canvas's data-frame says what it shows: pending, moving, rested, empty or error.
// "Save PNG" renders the view at the canvas's size as PNG and downloads it.
import {image, blob, download, ApiError} from './api.js';
import {fix} from './state.js';
import {Cuts} from './cuts.js';
import {NAMED_VIEWS, orbitCamera, endoCamera, endoForward, endoUp, endoFromOrbit, screenBasis, sceneCamera,
        worldFromVoxel, voxelFromWorld, add, scale} from './views.js';

const CLIENT = 'view3d-' + Math.random().toString(36).slice(2);
const VIEW_NAME = /^[A-Za-z0-9][A-Za-z0-9_.-]{0,31}$/;

export class View3d {
  constructor(figure, workbench) {
    this.figure = figure;
    this.canvas = figure.querySelector('canvas');
    this.caption = figure.querySelector('.camera');
    this.wb = workbench;
    this.timer = null;
    this.drag = null;
    this.sent = 0;   // the id of the last frame asked for
    this.drawn = 0;  // the id of the frame on the canvas
    this.cuts = new Cuts(figure.querySelector('#cuts'), workbench, () => this.changed());
    this.canvas.tabIndex = 0;
    this.canvas.addEventListener('pointerdown', (e) => this.onPointerDown(e));
    this.canvas.addEventListener('pointermove', (e) => this.onPointerMove(e));
    this.canvas.addEventListener('pointerup', () => { this.drag = null; });
    this.canvas.addEventListener('contextmenu', (e) => e.preventDefault());
    this.canvas.addEventListener('mouseenter', () => this.canvas.focus({preventScroll: true}));
    this.canvas.addEventListener('wheel', (e) => this.onWheel(e));
    this.canvas.addEventListener('keydown', (e) => this.onKey(e));
    this.wireToolbar();
  }

  wireToolbar() {
    const f = this.figure;
    for (const b of f.querySelectorAll('button[data-view]')) b.addEventListener('click', () => this.namedView(b.dataset.view));
    for (const b of f.querySelectorAll('button[data-cut]')) {
      b.addEventListener('click', () => this.cuts.add(b.dataset.cut, this.camera().eye, worldFromVoxel(this.wb.source, this.wb.at)));
    }
    f.querySelector('#endoscope').addEventListener('click', () => this.setEndoscope(!this.wb.endo));
    f.querySelector('#save-png').addEventListener('click', () => this.savePng());
    const name = f.querySelector('#view-name');
    f.querySelector('#save-view').addEventListener('click', () => this.saveView(name.value.trim()));
    name.addEventListener('keydown', (e) => { if (e.key === 'Enter') this.saveView(name.value.trim()); });
  }

  /** The camera in use: the endoscope when it is on, else the orbit camera. */
  camera() {
    return this.wb.endo ? endoCamera(this.wb.endo) : orbitCamera(this.wb.source, this.wb.camera);
  }

  changed() {
    this.wb.saveState();
    this.update();
  }

  // --- pointer and keyboard ---

  onPointerDown(e) {
    this.canvas.focus({preventScroll: true});
    let mode = this.wb.endo ? 'look' : 'orbit';
    if ((e.altKey || e.ctrlKey) && this.wb.cuts.length) mode = 'cut';
    else if (!this.wb.endo && (e.shiftKey || e.button === 1 || e.button === 2)) mode = 'pan';
    this.drag = {x: e.clientX, y: e.clientY, mode};
    this.canvas.setPointerCapture(e.pointerId);
    e.preventDefault();
  }

  onPointerMove(e) {
    if (!this.drag) return;
    const dx = e.clientX - this.drag.x, dy = e.clientY - this.drag.y;
    this.drag.x = e.clientX;
    this.drag.y = e.clientY;
    const pixelsHigh = this.canvas.getBoundingClientRect().height || this.canvas.height;
    if (this.drag.mode === 'cut') {
      if (this.cuts.active < 0) this.cuts.active = this.wb.cuts.length - 1;
      this.cuts.drag(dx, dy, screenBasis(this.camera(), pixelsHigh));
      return;
    }
    if (this.drag.mode === 'pan') {
      const b = screenBasis(this.camera(), pixelsHigh);
      const move = add(scale(b.right, -dx * b.mmPerPixel), scale(b.up, dy * b.mmPerPixel));
      this.wb.camera.pan = add(this.wb.camera.pan, move).map((v) => fix(v));
    } else if (this.drag.mode === 'look') {
      const endo = this.wb.endo;
      endo.yaw = fix((endo.yaw + dx * 0.3) % 360, 1);
      endo.pitch = fix(Math.max(-89, Math.min(89, endo.pitch - dy * 0.3)), 1);
    } else {
      const cam = this.wb.camera;
      cam.azimuth = fix((cam.azimuth + dx * 0.5) % 360, 1);
      cam.elevation = fix(Math.max(-90, Math.min(90, cam.elevation + dy * 0.5)), 1);
    }
    this.changed();
  }

  onWheel(e) {
    e.preventDefault();
    if (this.wb.endo) { this.moveEye(e.deltaY > 0 ? -2 : 2, 0); return; }
    const cam = this.wb.camera;
    cam.distance = fix(Math.max(0.2, Math.min(6, cam.distance * (e.deltaY > 0 ? 1.1 : 1 / 1.1))), 3);
    this.changed();
  }

  onKey(e) {
    if (!this.wb.endo) return;
    const step = e.shiftKey ? 10 : 2, turn = e.shiftKey ? 15 : 5;
    const endo = this.wb.endo;
    switch (e.key.length === 1 ? e.key.toLowerCase() : e.key) {
      case 'w': this.moveEye(step, 0); break;
      case 's': this.moveEye(-step, 0); break;
      case 'q': this.moveEye(0, step); break;
      case 'e': this.moveEye(0, -step); break;
      case 'a': case 'ArrowLeft': endo.yaw = fix((endo.yaw - turn) % 360, 1); this.changed(); break;
      case 'd': case 'ArrowRight': endo.yaw = fix((endo.yaw + turn) % 360, 1); this.changed(); break;
      case 'ArrowUp': endo.pitch = fix(Math.min(89, endo.pitch + turn), 1); this.changed(); break;
      case 'ArrowDown': endo.pitch = fix(Math.max(-89, endo.pitch - turn), 1); this.changed(); break;
      default: return;
    }
    e.preventDefault();
  }

  /** Moves the endoscope's eye `ahead` mm along its line of sight and `rise` mm along its up. */
  moveEye(ahead, rise) {
    const endo = this.wb.endo;
    endo.eye = add(endo.eye, add(scale(endoForward(endo), ahead), scale(endoUp(endo), rise))).map((v) => fix(v));
    this.followEye();
    this.changed();
  }

  /** The crosshair (and so the slices) follows the eye while it is inside the volume. */
  followEye() {
    const src = this.wb.source;
    const v = voxelFromWorld(src, this.wb.endo.eye);
    if (v.every((x, a) => x >= 0 && x < src.dims[a]) && v.some((x, a) => x !== this.wb.at[a])) this.wb.moveTo(v);
  }

  // --- the camera's modes and views ---

  setEndoscope(on) {
    if (on) this.wb.endo = endoFromOrbit(this.wb.camera, worldFromVoxel(this.wb.source, this.wb.at));
    else this.wb.endo = null;
    this.showMode();
    this.changed();
    if (on) this.canvas.focus({preventScroll: true});
  }

  namedView(name) {
    const [azimuth, elevation] = NAMED_VIEWS[name];
    Object.assign(this.wb.camera, {azimuth, elevation, pan: [0, 0, 0]});
    this.wb.endo = null;
    this.showMode();
    this.changed();
  }

  saveView(name) {
    if (!VIEW_NAME.test(name)) {
      this.wb.status(`a view name is 1 to 32 letters, digits, '_', '-' or '.', starting with a letter or digit: '${name}' is not`);
      return;
    }
    this.wb.views.set(name, this.wb.endo
      ? {kind: 'endo', endo: structuredClone(this.wb.endo)}
      : {kind: 'orbit', camera: structuredClone(this.wb.camera)});
    this.showViews();
    this.wb.saveState();
    this.wb.status(`view '${name}' saved in the link`);
  }

  restoreView(name) {
    const v = this.wb.views.get(name);
    if (v.kind === 'endo') this.wb.endo = structuredClone(v.endo);
    else { this.wb.camera = structuredClone(v.camera); this.wb.endo = null; }
    this.showMode();
    this.changed();
  }

  showViews() {
    const box = this.figure.querySelector('#saved-views');
    box.replaceChildren();
    for (const [name] of this.wb.views) {
      const b = document.createElement('button');
      b.textContent = name;
      b.dataset.savedView = name;
      b.title = `back to the view saved as '${name}'`;
      b.addEventListener('click', () => this.restoreView(name));
      const drop = document.createElement('button');
      drop.textContent = '×';
      drop.className = 'drop';
      drop.title = `forget view '${name}'`;
      drop.addEventListener('click', () => { this.wb.views.delete(name); this.showViews(); this.wb.saveState(); });
      const span = document.createElement('span');
      span.className = 'saved-view';
      span.append(b, drop);
      box.append(span);
    }
  }

  showMode() {
    const b = this.figure.querySelector('#endoscope');
    b.setAttribute('aria-pressed', String(!!this.wb.endo));
    this.figure.classList.toggle('endoscope', !!this.wb.endo);
  }

  /** Everything shown from the state (after the page opens or the source changes). */
  show() {
    this.cuts.show();
    this.showViews();
    this.showMode();
  }

  // --- frames ---

  scene(width, height) {
    const scene = {
      format: 'cryoatlas-scene-1',
      defaults: {colour: 'texture'},
      entries: this.wb.sceneEntries(),
      camera: sceneCamera(this.camera()),
      quality: {rays_per_pixel: 1, steps_per_voxel: 2},
      image: {width, height, background: [0.05, 0.05, 0.08]},
    };
    if (this.wb.cuts.length) scene.cuts = this.cuts.scene();
    return scene;
  }

  /** The coarse pass now, the rest once the camera rests. */
  update() {
    clearTimeout(this.timer);
    this.movedAt = performance.now();  // the latencies of the frames that follow (wb.record)
    this.canvas.dataset.frame = 'pending';
    this.frame('moving');
    this.timer = setTimeout(() => this.frame('rested'), 200);
  }

  async frame(phase, retry = 0) {
    const id = ++this.sent;
    if (this.wb.sceneEntries().length === 0) {
      const g = this.canvas.getContext('2d');
      g.fillStyle = '#0d0d14';
      g.fillRect(0, 0, this.canvas.width, this.canvas.height);
      g.fillStyle = '#9ab';
      g.font = '14px system-ui, sans-serif';
      g.fillText('no entry shown: tick one in the list', 16, this.canvas.height / 2);
      this.drawn = id;
      this.canvas.dataset.frame = 'empty';
      return;
    }
    try {
      const pass = phase === 'moving' ? 'coarse' : 'rest';
      const bitmap = await image('/api/render', {scene: this.scene(this.canvas.width, this.canvas.height), format: 'jpeg', client: CLIENT, pass});
      if (id < this.drawn) return;  // an older frame than the one shown
      this.drawn = id;
      const g = this.canvas.getContext('2d');
      if (pass === 'coarse') {
        // Coarse pixel (i, j) is the frame's pixel (4i, 4j): its centre lands on (4i + 0.5, 4j + 0.5).
        g.drawImage(bitmap, -1.5, -1.5, bitmap.width * 4, bitmap.height * 4);
      } else {
        g.drawImage(bitmap, 0, 0, this.canvas.width, this.canvas.height);
      }
      if (id === this.sent) this.canvas.dataset.frame = phase;
      this.wb.record(phase === 'moving' ? 'frame-first' : 'frame-refined', performance.now() - this.movedAt);
      this.caption.textContent = this.describe();
    } catch (e) {
      if (e instanceof ApiError && e.status === 409) {
        // Superseded: by a newer frame, or, when this one is still the newest, by an older one
        // that reached the server after it (two connections need not keep their order): then
        // this one is asked for again.
        if (id === this.sent && retry < 3) this.frame(phase, retry + 1);
        return;
      }
      if (id === this.sent) this.canvas.dataset.frame = 'error';
      this.wb.status(`3-D view: ${e.message}`);
    }
  }

  describe() {
    const e = this.wb.endo;
    if (e) return `endoscope at (${e.eye.map((v) => v.toFixed(1)).join(', ')}) mm, heading ${e.yaw.toFixed(0)}°, pitch ${e.pitch.toFixed(0)}°`;
    const cam = this.wb.camera;
    return `azimuth ${cam.azimuth.toFixed(0)}°, elevation ${cam.elevation.toFixed(0)}°`;
  }

  filename() {
    const cam = this.wb.camera;
    const where = this.wb.endo ? 'endoscope' : `az${Math.round(cam.azimuth)}-el${Math.round(cam.elevation)}`;
    return `cryoatlas-${this.wb.selectionName()}-${where}.png`.replace(/[^A-Za-z0-9_.-]/g, '_');
  }

  async savePng() {
    if (this.wb.sceneEntries().length === 0) { this.wb.status('Save PNG: no entry is shown'); return; }
    try {
      const png = await blob('/api/render', {scene: this.scene(this.canvas.width, this.canvas.height), format: 'png'});
      download(png, this.filename());
      this.wb.status(`saved ${this.filename()}`);
    } catch (e) {
      this.wb.status(`Save PNG: ${e.message}`);
    }
  }
}
