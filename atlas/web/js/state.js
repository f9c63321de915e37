// The view kept in the URL (after '#'), so that a link shows the same thing. One key per part:
//
//   source=rgb                     the source shown
//   at=X,Y,Z                       the crosshair voxel
//   glob=G tag=T,U ontology=ID under=NAME   the entry browser's query (the `ls` queries)
//   hidden=A,B                     entries not shown
//   style=NAME:COLOUR:OPACITY,...  per-entry style; COLOUR is "texture" or rrggbb, OPACITY in (0, 1]
//   cut=x>10.5,y<-3                cut planes in the scene's shorthand: AXIS>MM removes AXIS > MM
//   camera=AZ,EL,DIST              the orbit camera (degrees, degrees, multiples of the volume size)
//   pan=X,Y,Z                      the orbit target's offset from the volume centre, mm
//   endo=X,Y,Z,YAW,PITCH           the endoscopic camera's eye (world mm) and heading, when it is on
//   view=NAME:CAMERA               a saved view (repeated); CAMERA is "o:AZ,EL,DIST,X,Y,Z" (orbit)
//                                  or "e:X,Y,Z,YAW,PITCH" (endoscope)
//
// writeState changes only the keys of the parts it is given and keeps the others (another panel's
// keys included). Numbers are written rounded (fix); whoever changes them rounds them the same
// way, so that the view on the page and the view from its link are the same numbers.

/** v rounded to `digits` decimals, as written in the URL. */
export function fix(v, digits = 2) {
  return Number(v.toFixed(digits));
}

const NAME = /^[A-Za-z0-9][A-Za-z0-9_.@-]{0,127}$/;

function numbers(text, count) {
  const v = (text || '').split(',').filter((s) => s !== '').map(Number);
  return v.length === count && v.every(Number.isFinite) ? v : null;
}

export function parseOrbit(text) {
  const c = numbers(text, 6) || numbers(text, 3);
  if (!c) return null;
  return {azimuth: c[0], elevation: Math.max(-90, Math.min(90, c[1])), distance: c[2] > 0 ? c[2] : 1.6,
          pan: c.length === 6 ? c.slice(3) : [0, 0, 0]};
}

export function parseEndo(text) {
  const c = numbers(text, 5);
  return c ? {eye: c.slice(0, 3), yaw: c[3], pitch: Math.max(-89, Math.min(89, c[4]))} : null;
}

export function orbitText(cam) {
  return [fix(cam.azimuth, 1), fix(cam.elevation, 1), fix(cam.distance, 3)].join(',');
}

export function endoText(endo) {
  return [...endo.eye.map((v) => fix(v)), fix(endo.yaw, 1), fix(endo.pitch, 1)].join(',');
}

/** A saved view: {kind: 'orbit', camera} or {kind: 'endo', endo}, as "o:..." or "e:...". */
export function viewText(v) {
  return v.kind === 'endo' ? 'e:' + endoText(v.endo) : 'o:' + orbitText(v.camera) + ',' + v.camera.pan.map((x) => fix(x)).join(',');
}

export function parseView(text) {
  const [kind, rest] = [text.slice(0, 2), text.slice(2)];
  if (kind === 'o:') { const camera = parseOrbit(rest); return camera && {kind: 'orbit', camera}; }
  if (kind === 'e:') { const endo = parseEndo(rest); return endo && {kind: 'endo', endo}; }
  return null;
}

function parseStyles(text) {
  const styles = new Map();
  for (const item of (text || '').split(',').filter(Boolean)) {
    const [name, colour, opacity] = item.split(':');
    if (!NAME.test(name || '')) continue;
    const o = Number(opacity);
    styles.set(name, {
      colour: /^[0-9a-f]{6}$/i.test(colour || '') ? '#' + colour.toLowerCase() : 'texture',
      opacity: Number.isFinite(o) && o > 0 && o <= 1 ? o : 1,
    });
  }
  return styles;
}

function parseCuts(text) {
  const cuts = [];
  for (const item of (text || '').split(',').filter(Boolean)) {
    const m = /^([xyz])([<>])([-+]?[0-9.]+(?:e[-+]?[0-9]+)?)$/i.exec(item.trim());
    if (m && Number.isFinite(Number(m[3]))) cuts.push({axis: m[1].toLowerCase(), side: m[2], mm: Number(m[3])});
  }
  return cuts;
}

const list = (text) => (text || '').split(',').filter((s) => s !== '');

export function readState() {
  const p = new URLSearchParams(location.hash.slice(1));
  const at = numbers(p.get('at'), 3);
  const camera = parseOrbit(p.get('camera'));
  const pan = numbers(p.get('pan'), 3);
  if (camera && pan) camera.pan = pan;
  const views = new Map();
  for (const v of p.getAll('view')) {
    const i = v.indexOf(':');
    const view = i > 0 ? parseView(v.slice(i + 1)) : null;
    if (view && NAME.test(v.slice(0, i))) views.set(v.slice(0, i), view);
  }
  return {
    source: p.get('source') || '',
    at,
    filter: {glob: p.get('glob') || '', tag: p.get('tag') || '', ontology: p.get('ontology') || '', under: p.get('under') || ''},
    hidden: list(p.get('hidden')),
    styles: parseStyles(p.get('style')),
    cuts: parseCuts(p.get('cut')),
    camera,
    endo: parseEndo(p.get('endo')),
    views,
  };
}

/** Writes the parts given in `s` (any of the fields readState returns) and keeps the rest. */
export function writeState(s) {
  const p = new URLSearchParams(location.hash.slice(1));
  const put = (key, value) => { if (value) p.set(key, value); else p.delete(key); };
  if ('source' in s) put('source', s.source);
  if ('at' in s) put('at', s.at ? s.at.join(',') : '');
  if ('filter' in s) for (const k of ['glob', 'tag', 'ontology', 'under']) put(k, s.filter[k]);
  if ('hidden' in s) put('hidden', [...s.hidden].join(','));
  if ('styles' in s) {
    put('style', [...s.styles].filter(([, st]) => st.colour !== 'texture' || st.opacity !== 1)
      .map(([name, st]) => `${name}:${st.colour === 'texture' ? 'texture' : st.colour.slice(1)}:${fix(st.opacity)}`).join(','));
  }
  if ('cuts' in s) put('cut', s.cuts.map((c) => `${c.axis}${c.side}${fix(c.mm)}`).join(','));
  if ('camera' in s && s.camera) {
    put('camera', orbitText(s.camera));
    put('pan', s.camera.pan.some((v) => v !== 0) ? s.camera.pan.map((v) => fix(v)).join(',') : '');
  }
  if ('endo' in s) put('endo', s.endo ? endoText(s.endo) : '');
  if ('views' in s) {
    p.delete('view');
    for (const [name, v] of s.views) p.append('view', `${name}:${viewText(v)}`);
  }
  history.replaceState(null, '', '#' + p.toString().replace(/%2C/g, ',').replace(/%3A/g, ':'));
}
