// The 3-D view, rendered by the project's ray caster (POST /api/render): an orbit camera around
// the source's centre (drag to orbit, wheel to zoom). While the camera moves a small frame is
// asked for, and when it rests for 200 ms the full one; each request carries this view's client
// id, so the server cancels the frame a newer camera superseded (it answers 409, ignored here).
import {image, ApiError} from './api.js';

const CLIENT = 'view3d-' + Math.random().toString(36).slice(2);

function centreAndSize(src) {
  const m = src.worldFromVoxel;
  const c = [0, 1, 2].map((a) => (src.dims[a] - 1) / 2);
  const centre = [0, 1, 2].map((r) => m[r][0] * c[0] + m[r][1] * c[1] + m[r][2] * c[2] + m[r][3]);
  const extent = Math.max(...[0, 1, 2].map((a) => src.dims[a] * src.geometry.spacing[a]));
  return {centre, extent};
}

export class View3d {
  constructor(figure, workbench) {
    this.canvas = figure.querySelector('canvas');
    this.caption = figure.querySelector('.camera');
    this.wb = workbench;
    this.timer = null;
    this.drag = null;
    this.canvas.addEventListener('pointerdown', (e) => {
      this.drag = {x: e.clientX, y: e.clientY};
      this.canvas.setPointerCapture(e.pointerId);
    });
    this.canvas.addEventListener('pointermove', (e) => {
      if (!this.drag) return;
      const cam = this.wb.camera;
      cam.azimuth = (cam.azimuth + (e.clientX - this.drag.x) * 0.5) % 360;
      cam.elevation = Math.max(-89, Math.min(89, cam.elevation + (e.clientY - this.drag.y) * 0.5));
      this.drag = {x: e.clientX, y: e.clientY};
      this.wb.cameraMoved();
    });
    this.canvas.addEventListener('pointerup', () => { this.drag = null; });
    this.canvas.addEventListener('wheel', (e) => {
      e.preventDefault();
      const cam = this.wb.camera;
      cam.distance = Math.max(0.2, Math.min(6, cam.distance * (e.deltaY > 0 ? 1.1 : 1 / 1.1)));
      this.wb.cameraMoved();
    });
  }

  scene(width, height) {
    const {centre, extent} = centreAndSize(this.wb.source);
    const cam = this.wb.camera;
    const az = cam.azimuth * Math.PI / 180, el = cam.elevation * Math.PI / 180;
    const d = cam.distance * extent;
    // Azimuth 0 looks from the front (anterior, -y in LPS), elevation from above (+z).
    const eye = [centre[0] + d * Math.cos(el) * Math.sin(az), centre[1] - d * Math.cos(el) * Math.cos(az),
                 centre[2] + d * Math.sin(el)];
    const entries = this.wb.visibleEntries().map((name) => ({name}));
    return {
      format: 'cryoatlas-scene-1',
      defaults: {colour: 'texture'},
      entries,
      camera: {projection: 'perspective', eye, look_at: centre, up: [0, 0, 1], fov_deg: 36},
      quality: {rays_per_pixel: 1, steps_per_voxel: 2},
      image: {width, height, background: [0.05, 0.05, 0.08]},
    };
  }

  /** A small frame now, the full one once the camera rests. */
  update() {
    clearTimeout(this.timer);
    this.frame(this.canvas.width / 4, this.canvas.height / 4, 'moving');
    this.timer = setTimeout(() => this.frame(this.canvas.width, this.canvas.height, 'rested'), 200);
  }

  async frame(width, height, phase) {
    if (this.wb.visibleEntries().length === 0) {
      this.canvas.getContext('2d').clearRect(0, 0, this.canvas.width, this.canvas.height);
      this.canvas.dataset.frame = 'empty';
      return;
    }
    try {
      const bitmap = await image('/api/render', {scene: this.scene(Math.round(width), Math.round(height)), format: 'jpeg', client: CLIENT});
      this.canvas.getContext('2d').drawImage(bitmap, 0, 0, this.canvas.width, this.canvas.height);
      this.canvas.dataset.frame = phase;
      const cam = this.wb.camera;
      this.caption.textContent = `azimuth ${cam.azimuth.toFixed(0)}°, elevation ${cam.elevation.toFixed(0)}°`;
    } catch (e) {
      if (e instanceof ApiError && e.status === 409) return;  // superseded by a newer camera
      this.wb.status(e.message);
    }
  }
}
