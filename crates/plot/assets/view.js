// The interactive view of a chaplygin run: the surface mesh and its wire-frame, the path
// of the contact point with its start, goal (or end) and switching points, and the frame
// carried along it (the ball's body axes b1, b2, b3; the heading, sigma and the normal
// otherwise) at the time the slider picks. Drag to rotate, wheel to zoom, double-click to
// reset. Reads the run from #chaplygin-data and three.js from #three-js (both in this
// page: nothing is fetched).
const data = JSON.parse(document.getElementById('chaplygin-data').textContent);
const status = document.getElementById('status');

function fail(error) {
  document.body.dataset.state = 'error';
  status.textContent = 'The view could not be drawn: ' + error;
  console.error('chaplygin view: ' + error);
}

try {
  const source = document.getElementById('three-js').textContent;
  const url = URL.createObjectURL(new Blob([source], { type: 'text/javascript' }));
  const THREE = await import(url);
  URL.revokeObjectURL(url);
  build(THREE, data);
  document.body.dataset.state = 'drawn';
} catch (error) {
  fail(error);
}

function build(THREE, d) {
  const o = d.origin;
  const q = d.quantum;
  const points = (ints) => {
    const out = new Float32Array(ints.length);
    for (let i = 0; i < ints.length; i++) out[i] = o[i % 3] + q * ints[i];
    return out;
  };
  const vectors = (flat) => {
    const out = [];
    for (let i = 0; i + 2 < flat.length; i += 3) {
      out.push(new THREE.Vector3(flat[i], flat[i + 1], flat[i + 2]));
    }
    return out;
  };
  const [width, height] = d.size;
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(width, height);
  document.getElementById('view').appendChild(renderer.domElement);

  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xffffff);
  const camera = new THREE.PerspectiveCamera(35, width / height, d.half * 0.01, d.half * 200);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 1.6));
  const light = new THREE.DirectionalLight(0xffffff, 1.6);
  camera.add(light);
  light.position.set(1, 1, 2);
  scene.add(camera);

  const surface = new THREE.BufferGeometry();
  surface.setAttribute('position', new THREE.BufferAttribute(points(d.mesh.positions), 3));
  const normals = new Float32Array(d.mesh.normals.length);
  for (let i = 0; i < normals.length; i++) normals[i] = d.mesh.normals[i] / 1000;
  surface.setAttribute('normal', new THREE.BufferAttribute(normals, 3));
  surface.setIndex(d.mesh.triangles);
  scene.add(new THREE.Mesh(surface, new THREE.MeshLambertMaterial({
    color: 0xc9d6e8, side: THREE.DoubleSide,
    polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
  })));
  const wireMaterial = new THREE.LineBasicMaterial({ color: 0x7f8c9c });
  for (const line of d.wire) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(points(line), 3));
    scene.add(new THREE.Line(g, wireMaterial));
  }

  const r = d.half * 0.011;
  const path = vectors(points(d.path));
  const distinct = (list) => list.filter((p, i) => i === 0 || p.distanceTo(list[i - 1]) > 1e-9 * d.half);
  const tube = (list, radius, material) => {
    const pts = distinct(list);
    if (pts.length < 2) return null;
    const curve = new THREE.CatmullRomCurve3(pts, false, 'centripetal');
    const geometry = new THREE.TubeGeometry(curve, Math.min(4 * pts.length, 2400), radius, 8, false);
    return new THREE.Mesh(geometry, material);
  };
  const pathColor = 0xe6550d;
  const whole = tube(path, r * 0.7, new THREE.MeshLambertMaterial({ color: 0xf5be9f }));
  if (whole) scene.add(whole);
  const travelledMaterial = new THREE.MeshLambertMaterial({ color: pathColor });
  let travelled = null;

  const ball = (at, radius, color) => {
    const m = new THREE.Mesh(new THREE.SphereGeometry(radius, 20, 14),
      new THREE.MeshLambertMaterial({ color }));
    m.position.copy(at);
    scene.add(m);
    return m;
  };
  const start = new THREE.Vector3(...d.start);
  const goal = new THREE.Vector3(...d.goal);
  ball(start, 2.6 * r, 0x111111);
  for (const s of d.switches) {
    const m = ball(new THREE.Vector3(...s), 2.0 * r, 0xffffff);
    const ring = new THREE.LineSegments(new THREE.WireframeGeometry(m.geometry),
      new THREE.LineBasicMaterial({ color: 0x333333 }));
    m.add(ring);
  }
  const cross = new THREE.Group();
  const arm = new THREE.BoxGeometry(7 * r, 1.2 * r, 1.2 * r);
  const black = new THREE.MeshLambertMaterial({ color: 0x111111 });
  for (const [x, y, z] of [[0, 0, Math.PI / 4], [0, 0, -Math.PI / 4], [0, Math.PI / 2, 0]]) {
    const m = new THREE.Mesh(arm, black);
    m.rotation.set(x, y, z);
    cross.add(m);
  }
  cross.position.copy(goal);
  scene.add(cross);

  const here = ball(path[path.length - 1] || start, 2.2 * r, pathColor);
  const axisColors = [0xd62728, 0x2ca02c, 0x1f77b4];
  const arrowLength = d.half * 0.16;
  const arrows = axisColors.map((c) => {
    const a = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), arrowLength, c,
      arrowLength * 0.25, arrowLength * 0.12);
    scene.add(a);
    return a;
  });

  const slider = document.getElementById('time');
  const clock = document.getElementById('clock');
  slider.max = String(Math.max(path.length - 1, 0));
  slider.value = slider.max;
  const render = () => renderer.render(scene, camera);
  const show = (k) => {
    const at = path[k] || start;
    here.position.copy(at);
    arrows.forEach((a, i) => {
      const f = d.frames.slice(9 * k + 3 * i, 9 * k + 3 * i + 3);
      a.position.copy(at);
      if (f.length === 3) a.setDirection(new THREE.Vector3(...f).normalize());
      a.visible = f.length === 3;
    });
    if (travelled) {
      scene.remove(travelled);
      travelled.geometry.dispose();
    }
    travelled = tube(path.slice(0, k + 1), r, travelledMaterial);
    if (travelled) scene.add(travelled);
    clock.textContent = 't = ' + (d.times[k] ?? 0).toFixed(3) + ' / ' + (d.times[d.times.length - 1] ?? 0).toFixed(3);
    render();
  };

  // The orbit: azimuth and elevation about the centre of the box, x3 up.
  const target = new THREE.Vector3(...d.centre);
  // Looking at the path's side of the surface, a little from above.
  const mean = path.reduce((m, p) => m.add(p), new THREE.Vector3()).divideScalar(Math.max(path.length, 1)).sub(target);
  const flat = Math.hypot(mean.x, mean.y) > 0.05 * d.half;
  const home = {
    azimuth: flat ? Math.atan2(mean.y, mean.x) - 0.5 : -0.9,
    elevation: 0.45,
    distance: d.radius / Math.sin((35 / 2) * Math.PI / 180) * 0.95,
  };
  const view = { ...home };
  const place = () => {
    const c = Math.cos(view.elevation);
    camera.position.set(
      target.x + view.distance * c * Math.cos(view.azimuth),
      target.y + view.distance * c * Math.sin(view.azimuth),
      target.z + view.distance * Math.sin(view.elevation));
    camera.lookAt(target);
    render();
  };
  const canvas = renderer.domElement;
  let drag = null;
  canvas.addEventListener('pointerdown', (e) => { drag = { x: e.clientX, y: e.clientY }; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener('pointerup', () => { drag = null; });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag) return;
    view.azimuth -= (e.clientX - drag.x) * 0.01;
    view.elevation = Math.max(-1.55, Math.min(1.55, view.elevation + (e.clientY - drag.y) * 0.01));
    drag = { x: e.clientX, y: e.clientY };
    place();
  });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    view.distance *= Math.exp(e.deltaY * 0.001);
    place();
  }, { passive: false });
  canvas.addEventListener('dblclick', () => { Object.assign(view, home); place(); });

  slider.addEventListener('input', () => show(Number(slider.value)));
  const play = document.getElementById('play');
  let timer = null;
  play.addEventListener('click', () => {
    if (timer) { clearInterval(timer); timer = null; play.textContent = 'play'; return; }
    if (Number(slider.value) >= path.length - 1) slider.value = '0';
    play.textContent = 'pause';
    timer = setInterval(() => {
      const k = Math.min(Number(slider.value) + 1, path.length - 1);
      slider.value = String(k);
      show(k);
      if (k >= path.length - 1) { clearInterval(timer); timer = null; play.textContent = 'play'; }
    }, 1000 / 60);
  });
  place();
  show(path.length - 1);
}
