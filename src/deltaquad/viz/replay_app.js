// The replay page's application (an ES module inlined by deltaquad.viz.replay).
// World frame W: z up, metres, seconds. Poses arrive per display frame as float32
// arrays (positions xyz, quaternions wxyz) relative to each body's parent frame.
const { threeURL, bin, meta } = await window.__dqReady;
const THREE = await import(threeURL);

function arr(ref) {
  if (!ref) return null;
  const C = ref.type === 'f64' ? Float64Array : Float32Array;
  return new C(bin, ref.offset, ref.count);
}

const N = meta.frames;
const times = arr(meta.t);
const view = document.getElementById('view');
// Multisampling costs a software rasteriser (SwiftShader, llvmpipe: no GPU) about 2.5x per frame: off there.
function softwareGL() {
  const gl = document.createElement('canvas').getContext('webgl2');
  const ext = gl && gl.getExtension('WEBGL_debug_renderer_info');
  const name = ext ? String(gl.getParameter(ext.UNMASKED_RENDERER_WEBGL)) : '';
  if (gl) gl.getExtension('WEBGL_lose_context')?.loseContext();
  return /swiftshader|llvmpipe|softpipe|software/i.test(name);
}
const renderer = new THREE.WebGLRenderer({ antialias: !softwareGL(), preserveDrawingBuffer: true });
renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xdde3ea);
const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 200);
camera.up.set(0, 0, 1);
scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.8);
sun.position.set(3, -4, 6);
scene.add(sun);

const qx90 = new THREE.Quaternion().setFromAxisAngle(new THREE.Vector3(1, 0, 0), Math.PI / 2);
const materials = new Map();
function material(rgba) {
  const key = rgba.join(',');
  if (!materials.has(key)) {
    const m = new THREE.MeshLambertMaterial({ color: new THREE.Color(rgba[0], rgba[1], rgba[2]), transparent: rgba[3] < 1, opacity: rgba[3], depthWrite: rgba[3] >= 1 });
    materials.set(key, m);
  }
  return materials.get(key);
}
function shapeMesh(s) {
  let geo;
  if (s.kind === 'box') geo = new THREE.BoxGeometry(s.size[0], s.size[1], s.size[2]);
  else if (s.kind === 'sphere') geo = new THREE.SphereGeometry(s.size[0] / 2, 20, 14);
  else geo = new THREE.CylinderGeometry(s.size[0] / 2, s.size[0] / 2, s.size[2], 28);
  const mat = s.role === 'disc' ? material(s.rgba).clone() : material(s.rgba);
  const mesh = new THREE.Mesh(geo, mat);
  mesh.position.set(s.pos[0], s.pos[1], s.pos[2]);
  mesh.quaternion.set(s.quat[1], s.quat[2], s.quat[3], s.quat[0]);
  if (s.kind === 'cylinder') mesh.quaternion.multiply(qx90);  // three's cylinders run along y; ours along z
  return mesh;
}

// world: floor, shelves, obstacles, objects
for (const w of meta.world) {
  const m = shapeMesh(w);
  m.name = w.name;
  scene.add(m);
}
const grid = new THREE.GridHelper(10, 20, 0x888888, 0xaaaaaa);
grid.quaternion.copy(qx90);
grid.position.z = 0.001;
scene.add(grid);

// bodies: a group per frame, nested as in the log's frame tree
const groups = new Map();
const dynamic = [];
const discs = [];
for (const b of meta.bodies) {
  const g = new THREE.Group();
  g.name = b.name;
  for (const s of b.shapes) {
    const m = shapeMesh(s);
    if (s.role === 'disc') discs.push({ mesh: m, rotor: b.rotor });
    g.add(m);
  }
  (b.parent === 'world' ? scene : groups.get(b.parent)).add(g);
  groups.set(b.name, g);
  const p = arr(b.p), q = arr(b.q);
  if (b.static) { g.position.set(p[0], p[1], p[2]); g.quaternion.set(q[1], q[2], q[3], q[0]); }
  else dynamic.push({ g, p, q });
}
const omega = arr(meta.omega);

function trail(name, ref, color) {
  if (!ref) return null;
  const geo = new THREE.BufferGeometry();
  geo.setAttribute('position', new THREE.BufferAttribute(arr(ref), 3));
  const line = new THREE.Line(geo, new THREE.LineBasicMaterial({ color }));
  line.name = name;
  line.frustumCulled = false;
  scene.add(line);
  return line;
}
const trails = [trail('trail_vehicle', meta.trails.vehicle, 0x1f5fbf), trail('trail_end_effector', meta.trails.end_effector, 0xd0531f)].filter(Boolean);

// ---- camera: orbit about a target (the vehicle when following) ----
const centre = new THREE.Vector3(...meta.centre);
const orbit = { r: meta.view_radius, az: -2.2, el: 0.45, target: centre.clone() };
function placeCamera() {
  if (document.getElementById('follow').checked) groups.get('airframe').getWorldPosition(orbit.target);
  else orbit.target.copy(centre);
  const c = Math.cos(orbit.el);
  camera.position.set(orbit.target.x + orbit.r * c * Math.cos(orbit.az), orbit.target.y + orbit.r * c * Math.sin(orbit.az),
                      orbit.target.z + orbit.r * Math.sin(orbit.el));
  camera.lookAt(orbit.target);
}
let drag = null;
renderer.domElement.addEventListener('pointerdown', (e) => { drag = { x: e.clientX, y: e.clientY }; });
window.addEventListener('pointerup', () => { drag = null; });
window.addEventListener('pointermove', (e) => {
  if (!drag) return;
  orbit.az -= 0.005 * (e.clientX - drag.x);
  orbit.el = Math.max(-1.4, Math.min(1.5, orbit.el + 0.005 * (e.clientY - drag.y)));
  drag = { x: e.clientX, y: e.clientY };
  dirty = true;
});
renderer.domElement.addEventListener('wheel', (e) => {
  e.preventDefault();
  orbit.r = Math.max(0.1, Math.min(50, orbit.r * Math.exp(0.001 * e.deltaY)));
  dirty = true;
}, { passive: false });

// ---- plot: attitude error and reaction torque, min/max envelope per display bin ----
const plotCanvas = document.getElementById('plot');
const plotCtx = plotCanvas.getContext('2d');
const plotT = arr(meta.plot.t);
const panels = meta.plot.panels.map((p) => ({ ...p, series: p.series.map(arr) }));
const PL = 46, PR = 8, PT = 16, GAP = 22;
const panelH = (plotCanvas.height - PT - GAP * panels.length) / panels.length;
const t0 = times[0], t1 = times[N - 1];
const xOf = (t) => PL + (plotCanvas.width - PL - PR) * (t - t0) / Math.max(t1 - t0, 1e-9);
const background = document.createElement('canvas');
background.width = plotCanvas.width; background.height = plotCanvas.height;
{
  const c = background.getContext('2d');
  c.font = '11px system-ui, sans-serif';
  const colors = ['#d62728', '#2ca02c', '#1f77b4'];
  panels.forEach((p, i) => {
    const top = PT + i * (panelH + GAP);
    let lo = Infinity, hi = -Infinity;
    for (const s of p.series) for (const v of s) if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    if (!Number.isFinite(lo)) { lo = -1; hi = 1; }
    if (hi - lo < 1e-9) { lo -= 1e-3; hi += 1e-3; }
    const pad = 0.08 * (hi - lo); lo -= pad; hi += pad;
    const yOf = (v) => top + panelH * (hi - v) / (hi - lo);
    c.strokeStyle = '#999'; c.strokeRect(PL, top, plotCanvas.width - PL - PR, panelH);
    c.fillStyle = '#222'; c.fillText(p.title, PL, top - 4);
    c.fillText(hi.toPrecision(3), 2, top + 9); c.fillText(lo.toPrecision(3), 2, top + panelH);
    if (lo < 0 && hi > 0) { c.strokeStyle = '#ccc'; c.beginPath(); c.moveTo(PL, yOf(0)); c.lineTo(plotCanvas.width - PR, yOf(0)); c.stroke(); }
    p.series.forEach((s, k) => {
      c.strokeStyle = colors[k % 3]; c.lineWidth = 1; c.beginPath();
      let pen = false;
      for (let j = 0; j < s.length; j++) {
        if (!Number.isFinite(s[j])) { pen = false; continue; }
        const x = xOf(plotT[j]), y = yOf(s[j]);
        if (pen) c.lineTo(x, y); else c.moveTo(x, y);
        pen = true;
      }
      c.stroke();
      c.fillStyle = colors[k % 3]; c.fillText(p.labels[k], plotCanvas.width - PR - 36 * (p.series.length - k), top - 4);
    });
  });
  c.fillStyle = '#222'; c.fillText(`t [s]  ${t0.toFixed(1)} .. ${t1.toFixed(1)}`, PL, plotCanvas.height - 4);
}
function drawPlot(t) {
  plotCtx.clearRect(0, 0, plotCanvas.width, plotCanvas.height);
  plotCtx.drawImage(background, 0, 0);
  const x = xOf(t);
  plotCtx.strokeStyle = '#000'; plotCtx.lineWidth = 1.5;
  plotCtx.beginPath(); plotCtx.moveTo(x, PT - 2); plotCtx.lineTo(x, plotCanvas.height - 14); plotCtx.stroke();
}

// ---- time ----
const slider = document.getElementById('slider');
slider.max = String(N - 1);
const timeLabel = document.getElementById('time');
let frame = 0, dirty = true, playing = false, playT = t0, lastWall = 0;
function setFrame(k) {
  frame = Math.max(0, Math.min(N - 1, k | 0));
  for (const d of dynamic) {
    d.g.position.set(d.p[3 * frame], d.p[3 * frame + 1], d.p[3 * frame + 2]);
    d.g.quaternion.set(d.q[4 * frame + 1], d.q[4 * frame + 2], d.q[4 * frame + 3], d.q[4 * frame]);
  }
  if (omega) for (const d of discs) d.mesh.material.opacity = 0.08 + 0.45 * Math.min(1, omega[4 * frame + d.rotor] / meta.omega_max);
  for (const tr of trails) tr.geometry.setDrawRange(0, frame + 1);
  slider.value = String(frame);
  timeLabel.textContent = `t = ${times[frame].toFixed(3)} s`;
  dirty = true;
  return frame;
}
function frameAt(t) {  // last display frame at or before t (binary search)
  let lo = 0, hi = N - 1;
  while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (times[mid] <= t) lo = mid; else hi = mid - 1; }
  return lo;
}
slider.addEventListener('input', () => { setFrame(Number(slider.value)); playT = times[frame]; });
const playBtn = document.getElementById('play');
function setPlaying(on) {
  playing = on;
  playBtn.textContent = on ? 'pause' : 'play';
  if (on && frame >= N - 1) setFrame(0);
  playT = times[frame];
  lastWall = performance.now();
}
playBtn.addEventListener('click', () => setPlaying(!playing));
document.getElementById('follow').addEventListener('change', () => { dirty = true; });
window.addEventListener('keydown', (e) => {
  if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
  else if (e.key === 'ArrowRight') setFrame(frame + 1);
  else if (e.key === 'ArrowLeft') setFrame(frame - 1);
});
plotCanvas.addEventListener('click', (e) => {
  const r = plotCanvas.getBoundingClientRect();
  const t = t0 + (e.clientX - r.left - PL) / (plotCanvas.width - PL - PR) * (t1 - t0);
  setFrame(frameAt(t)); playT = times[frame];
});
function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  dirty = true;
}
window.addEventListener('resize', resize);
resize();

function loop(now) {
  if (playing) {
    const speed = Number(document.getElementById('speed').value);
    playT += speed * (now - lastWall) / 1000;
    lastWall = now;
    if (playT >= t1) { playT = t1; setPlaying(false); }
    const k = frameAt(playT);
    if (k !== frame) setFrame(k);
  }
  if (dirty) {
    placeCamera();
    renderer.render(scene, camera);
    drawPlot(times[frame]);
    dirty = false;
  }
  requestAnimationFrame(loop);
}

const info = document.getElementById('info');
info.innerHTML = meta.info.map((line) => `<div>${line.replace(/[<>&]/g, (c) => ({ '<': '&lt;', '>': '&gt;', '&': '&amp;' }[c]))}</div>`).join('');
document.getElementById('status').remove();
setFrame(0);
placeCamera();
renderer.render(scene, camera);
drawPlot(times[0]);
requestAnimationFrame(loop);

// for tests and the console: the scene and a way to step it
window.replay = {
  THREE, scene, camera, renderer, frames: N, times, setFrame, get frame() { return frame; },
  render() { placeCamera(); renderer.render(scene, camera); drawPlot(times[frame]); },
  worldPosition(name) { const o = scene.getObjectByName(name); if (!o) return null; o.updateWorldMatrix(true, false); const v = o.getWorldPosition(new THREE.Vector3()); return [v.x, v.y, v.z]; },
  loadMs: performance.now() - window.__dqT0,
  errors: window.__dqErrors,
};
document.body.dataset.ready = '1';
