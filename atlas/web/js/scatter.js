// The colour-space panel: the outlined samples of each colour class as RGB scatter projections
// on the planes R-G, R-B and G-B (as `cryoatlas fit --plot` draws them), kept triples in their
// own colour and rejected ones as grey crosses, each class's ellipse (the ellipsoid's shadow on
// the plane, from POST /api/fit), and the voxel under the pointer, with its distance to each
// class's ellipsoid: d = sqrt(sum_k (a_k . (c - m))^2 / sigma2_k) / s, inside when d <= 1.

const PLANES = [['r', 'g'], ['r', 'b'], ['g', 'b']];
const CH = {r: 0, g: 1, b: 2};
const SIZE = 256;

/** The Mahalanobis distance of colour c to an ellipsoid of the fit, in units of its extent. */
export function ellipsoidDistance(e, c) {
  let q = 0;
  for (let k = 0; k < 3; ++k) {
    const a = e.axes[k];
    const p = a[0] * (c[0] - e.centre[0]) + a[1] * (c[1] - e.centre[1]) + a[2] * (c[2] - e.centre[2]);
    q += p * p / e.sigma2[k];
  }
  return Math.sqrt(q) / e.scale;
}

/** The ellipse {y : (y - c)^T S^-1 (y - c) <= 1} as points, through the Cholesky factor of S. */
function ellipsePoints(centre, S, n = 72) {
  const l00 = Math.sqrt(S[0][0]);
  const l10 = S[1][0] / l00;
  const l11 = Math.sqrt(Math.max(0, S[1][1] - l10 * l10));
  const out = [];
  for (let i = 0; i <= n; ++i) {
    const t = 2 * Math.PI * i / n, x = Math.cos(t), y = Math.sin(t);
    out.push([centre[0] + l00 * x, centre[1] + l10 * x + l11 * y]);
  }
  return out;
}

export class ScatterPanel {
  constructor(element) {
    this.element = element;
    this.canvases = PLANES.map(([a, b]) => {
      const fig = document.createElement('figure');
      const c = document.createElement('canvas');
      c.width = SIZE;
      c.height = SIZE;
      c.dataset.plane = a + b;
      const cap = document.createElement('figcaption');
      cap.textContent = `${a.toUpperCase()} → ${b.toUpperCase()} ↑`;
      fig.append(c, cap);
      element.querySelector('.planes').append(fig);
      return c;
    });
    this.readout = element.querySelector('.cursor');
    this.fits = [];     // per class: {label, colour, fit} (fit null while it has no outlines)
    this.cursor = null; // a colour [r, g, b], or null
  }

  show(fits) {
    this.fits = fits;
    this.draw();
  }

  mark(colour) {
    this.cursor = colour;
    this.draw();
  }

  draw() {
    PLANES.forEach(([a, b], i) => {
      const g = this.canvases[i].getContext('2d');
      g.fillStyle = '#0b0c10';
      g.fillRect(0, 0, SIZE, SIZE);
      g.strokeStyle = '#2a2d36';
      g.strokeRect(0.5, 0.5, SIZE - 1, SIZE - 1);
      const x = (t) => t[CH[a]] + 0.5, y = (t) => SIZE - 0.5 - t[CH[b]];
      for (const {fit} of this.fits) {
        if (!fit) continue;
        g.strokeStyle = 'rgba(170, 170, 170, 0.8)';
        for (const t of fit.rejectedTriples) {
          g.beginPath();
          g.moveTo(x(t) - 1.5, y(t) - 1.5); g.lineTo(x(t) + 1.5, y(t) + 1.5);
          g.moveTo(x(t) - 1.5, y(t) + 1.5); g.lineTo(x(t) + 1.5, y(t) - 1.5);
          g.stroke();
        }
        for (const t of fit.keptTriples) {
          g.fillStyle = `rgb(${t[0]}, ${t[1]}, ${t[2]})`;
          g.fillRect(x(t) - 1, y(t) - 1, 2, 2);
        }
      }
      for (const {fit, colour} of this.fits) {
        const shadow = fit?.shadows.find((s) => s.channels[0] === a && s.channels[1] === b);
        if (!shadow) continue;
        g.strokeStyle = colour;
        g.lineWidth = 1.5;
        g.beginPath();
        ellipsePoints(shadow.centre, shadow.shape).forEach((p, k) => {
          const px = p[0] + 0.5, py = SIZE - 0.5 - p[1];
          if (k === 0) g.moveTo(px, py); else g.lineTo(px, py);
        });
        g.stroke();
        g.lineWidth = 1;
      }
      if (this.cursor) {
        g.strokeStyle = '#fff';
        g.beginPath();
        g.arc(x(this.cursor), y(this.cursor), 5, 0, 2 * Math.PI);
        g.moveTo(x(this.cursor) - 8, y(this.cursor)); g.lineTo(x(this.cursor) + 8, y(this.cursor));
        g.moveTo(x(this.cursor), y(this.cursor) - 8); g.lineTo(x(this.cursor), y(this.cursor) + 8);
        g.stroke();
      }
    });
    this.readout.replaceChildren();
    if (!this.cursor) return;
    const head = document.createElement('div');
    head.textContent = `pointer (${this.cursor.join(', ')})`;
    this.readout.append(head);
    for (const {label, colour, fit} of this.fits) {
      if (!fit) continue;
      const d = ellipsoidDistance(fit.ellipsoid, this.cursor);
      const row = document.createElement('div');
      row.className = d <= 1 ? 'in' : 'out';
      const swatch = document.createElement('span');
      swatch.className = 'swatch';
      swatch.style.background = colour;
      row.append(swatch, `${label}: d = ${d.toFixed(2)}, ${d <= 1 ? 'inside' : 'outside'}`);
      this.readout.append(row);
    }
  }
}
