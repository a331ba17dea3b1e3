// The surgeon's console in the browser: the reconstructed surface, the bounding box with
// three.js TransformControls handles (move, rotate, resize), sampled points, the plan coloured
// by speed, the live tool, registration quality, safety state and events, three slices with
// window level/width, and the stop button. It talks to the console component over one
// WebSocket (messages: components/console/include/lamina/console/messages.hpp).
//
// window.lamina exposes counters the browser test and the benchmark read (surfaceVersion,
// latencies, ...); nothing in it changes what the page does.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { TransformControls } from 'three/addons/controls/TransformControls.js';

const EDIT_INTERVAL_MS = 100;  // box edits published at most this often while dragging
const MIN_SIDE_MM = 0.5;

const state = {
  connected: false,
  messages: 0,
  boxRevision: 0,        // revision of the box shown
  boxReceived: false,
  surfaceVersion: 0,     // meshes drawn so far
  surfaceRevision: -1,   // box revision of the mesh drawn last
  surfaceTriangles: 0,
  pairsVersion: 0,
  pathVersion: 0,
  slicesDrawn: { axial: 0, coronal: 0, sagittal: 0 },
  edits: new Map(),      // edit_id -> {t0, revision, done}
  latencies: [],         // {edit_id, revision, ms, superseded}
  errors: [],
  events: [],
  stopAcks: [],
  commandAcks: [],
  volume: null,
  renderMs: [],          // renderer.render() call times, the last 200
};
window.lamina = state;

const $ = (id) => document.getElementById(id);

// ---- scene ----------------------------------------------------------------------------------
const container = $('view3d');
// ?antialias=0 for a slow software GPU (headless tests, VMs): MSAA costs most of a frame there.
const query = new URLSearchParams(location.search);
const renderer = new THREE.WebGLRenderer({ antialias: query.get('antialias') !== '0' });
renderer.setPixelRatio(window.devicePixelRatio);
container.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x101318);
const camera = new THREE.PerspectiveCamera(40, 1, 0.5, 5000);
camera.up.set(0, 0, 1);  // LPS: +z is superior
camera.position.set(0, -250, 120);
scene.add(new THREE.HemisphereLight(0xffffff, 0x303040, 1.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
scene.add(sun);
scene.add(camera);
sun.position.set(0.3, -0.5, 1);
camera.add(sun);
sun.target.position.set(0, 0, -1);
camera.add(sun.target);

const orbit = new OrbitControls(camera, renderer.domElement);
orbit.enableDamping = false;

// The box: a unit cube scaled to its size, drawn as faint faces plus edges.
const boxObject = new THREE.Mesh(
  new THREE.BoxGeometry(1, 1, 1),
  new THREE.MeshBasicMaterial({ color: 0x3d8bff, transparent: true, opacity: 0.12, depthWrite: false }));
boxObject.add(new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(1, 1, 1)),
  new THREE.LineBasicMaterial({ color: 0x6fb0ff })));
// The +z face is the upper face (the lights fall along -z): mark it.
const topMark = new THREE.Mesh(new THREE.PlaneGeometry(1, 1),
  new THREE.MeshBasicMaterial({ color: 0x6fb0ff, transparent: true, opacity: 0.25, side: THREE.DoubleSide, depthWrite: false }));
topMark.position.z = 0.5;
boxObject.add(topMark);
boxObject.visible = false;
scene.add(boxObject);

const transform = new TransformControls(camera, renderer.domElement);
transform.attach(boxObject);
transform.setSpace('local');
transform.enabled = false;
const gizmo = transform.getHelper();
gizmo.visible = false;
scene.add(gizmo);

const surfaceMaterial = new THREE.MeshStandardMaterial({ color: 0xe8dcc4, roughness: 0.7, metalness: 0.0, side: THREE.DoubleSide });
let surface = null;
const upperPoints = new THREE.Points(new THREE.BufferGeometry(), new THREE.PointsMaterial({ color: 0x4be37a, size: 0.9 }));
const lowerPoints = new THREE.Points(new THREE.BufferGeometry(), new THREE.PointsMaterial({ color: 0x3aa0ff, size: 0.9 }));
scene.add(upperPoints, lowerPoints);
const pathLine = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ vertexColors: true }));
scene.add(pathLine);
let pathPositions = null;
const waypointMarker = new THREE.Mesh(new THREE.SphereGeometry(0.8, 16, 12), new THREE.MeshBasicMaterial({ color: 0xffffff }));
waypointMarker.visible = false;
scene.add(waypointMarker);
const toolMarker = new THREE.Mesh(new THREE.SphereGeometry(1.5, 20, 14), new THREE.MeshStandardMaterial({ color: 0xffd23a, emissive: 0x664400 }));
toolMarker.visible = false;
scene.add(toolMarker);

// Render on demand: the machine may be busy (and a headless test runs on a software GPU).
let renderQueued = false;
const afterDraw = [];
function requestRender(callback) {
  if (callback) afterDraw.push(callback);
  if (renderQueued) return;
  renderQueued = true;
  requestAnimationFrame(() => {
    renderQueued = false;
    const start = performance.now();
    renderer.render(scene, camera);
    const now = performance.now();
    state.renderMs.push(now - start);
    if (state.renderMs.length > 200) state.renderMs.shift();
    for (const cb of afterDraw.splice(0)) cb(now);
  });
}
orbit.addEventListener('change', () => requestRender());
transform.addEventListener('change', () => requestRender());

function resize() {
  const w = container.clientWidth, h = container.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  requestRender();
}
new ResizeObserver(resize).observe(container);

// ---- WebSocket ------------------------------------------------------------------------------
let ws = null;
function connect() {
  ws = new WebSocket(`ws://${location.host}/ws`);
  ws.binaryType = 'arraybuffer';
  ws.onopen = () => { state.connected = true; setConnection(true); };
  ws.onclose = () => { state.connected = false; setConnection(false); setTimeout(connect, 1000); };
  ws.onmessage = (ev) => {
    state.messages++;
    try {
      if (typeof ev.data === 'string') onText(JSON.parse(ev.data));
      else onFrame(decodeFrame(ev.data));
    } catch (e) {
      showError(`bad message from the console: ${e.message}`);
    }
  };
}
function send(obj) {
  if (!ws || ws.readyState !== WebSocket.OPEN) { showError('not connected: nothing sent'); return false; }
  ws.send(JSON.stringify(obj));
  return true;
}
window.lamina.sendRaw = (text) => ws && ws.send(text);  // for the test's malformed-message check

function setConnection(ok) {
  $('connection').textContent = ok ? 'connected' : 'disconnected';
  $('connection').className = `pill ${ok ? 'ok' : 'bad'}`;
}

// Frame layout: "LMN1", uint32 header length, JSON header, arrays at 8-byte aligned offsets.
const DTYPES = { float32: Float32Array, uint32: Uint32Array, int16: Int16Array, uint8: Uint8Array };
function decodeFrame(buffer) {
  const view = new DataView(buffer);
  const magic = String.fromCharCode(view.getUint8(0), view.getUint8(1), view.getUint8(2), view.getUint8(3));
  if (magic !== 'LMN1') throw new Error('frame without LMN1 magic');
  const headerLength = view.getUint32(4, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 8, headerLength)));
  const arrays = {};
  for (const a of header.arrays) arrays[a.name] = new DTYPES[a.dtype](buffer, a.offset, a.count);
  return { header, arrays };
}

function onText(m) {
  switch (m.type) {
    case 'hello': break;
    case 'box': onBox(m); break;
    case 'box_ack': onBoxAck(m); break;
    case 'volume': onVolume(m); break;
    case 'registration': onRegistration(m); break;
    case 'tour': onTour(m); break;
    case 'approach': onApproach(m); break;
    case 'tool_calibration': onCalibration(m); break;
    case 'robot': onRobot(m); break;
    case 'motion': onMotion(m); break;
    case 'tools': onTools(m); break;
    case 'safety_status': onSafetyStatus(m); break;
    case 'safety_event': onSafetyEvent(m); break;
    case 'heartbeat': onHeartbeat(m); break;
    case 'stop_ack': state.stopAcks.push(m); addEvent({ severity: 'stop', rule: 'operator', message: `STOP sent to ${m.readers} reader(s)${m.sent ? '' : ' — NOT SENT'}` }); break;
    case 'command_ack': state.commandAcks.push(m); addEvent({ severity: 'info', rule: m.command, message: `${m.command} sent to ${m.readers} reader(s)` }); break;
    case 'error': showError(m.message); break;
    default: break;
  }
}

function onFrame({ header, arrays }) {
  if (header.kind === 'mesh') onMesh(header, arrays);
  else if (header.kind === 'pairs') onPairs(header, arrays);
  else if (header.kind === 'path') onPath(header, arrays);
  else if (header.kind === 'slice') onSlice(header, arrays);
}

function showError(text) {
  state.errors.push(text);
  const d = document.createElement('div');
  d.textContent = text;
  $('errors').prepend(d);
  setTimeout(() => d.remove(), 8000);
}

// ---- the box --------------------------------------------------------------------------------
let dragging = false;
let editId = 0;
let lastEditSent = 0;
let firstBox = true;
let slicesAfterSurface = false;

function onBox(m) {
  state.boxReceived = true;
  if (dragging) return;  // the surgeon's hand wins; the next edit supersedes this one
  if (m.source === 'browser-echo') return;
  state.boxRevision = m.revision;
  state.boxId = m.box_id;
  const b = m.bounds_mm;
  const T = new THREE.Matrix4().set(...m.T_image_box);  // set() takes row-major order
  const centre = new THREE.Matrix4().makeTranslation((b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2);
  const size = new THREE.Matrix4().makeScale(b[1] - b[0], b[3] - b[2], b[5] - b[4]);
  T.multiply(centre).multiply(size).decompose(boxObject.position, boxObject.quaternion, boxObject.scale);
  boxObject.visible = true;
  gizmo.visible = true;
  transform.enabled = true;
  updateBoxInfo(m.source);
  if (firstBox) { firstBox = false; frameBox(); }
  requestRender();
}

function frameBox() {
  const radius = Math.max(boxObject.scale.x, boxObject.scale.y, boxObject.scale.z) * 2.2 + 12;
  orbit.target.copy(boxObject.position);
  const dir = new THREE.Vector3(0.35, -1, 0.55).normalize();  // from the patient's anterior-right, above
  camera.position.copy(boxObject.position).addScaledVector(dir, radius);
  orbit.update();
  requestRender();
}

function updateBoxInfo(source) {
  const s = boxObject.scale, p = boxObject.position;
  $('box-info').textContent = `box ${state.boxId ?? ''} r${state.boxRevision} ` +
    `${s.x.toFixed(1)} x ${s.y.toFixed(1)} x ${s.z.toFixed(1)} mm at (${p.x.toFixed(1)}, ${p.y.toFixed(1)}, ${p.z.toFixed(1)})` +
    (source ? ` from ${source}` : '');
}

function currentBoxMessage() {
  const s = boxObject.scale;
  const sx = Math.max(Math.abs(s.x), MIN_SIDE_MM), sy = Math.max(Math.abs(s.y), MIN_SIDE_MM), sz = Math.max(Math.abs(s.z), MIN_SIDE_MM);
  const rigid = new THREE.Matrix4().compose(boxObject.position, boxObject.quaternion, new THREE.Vector3(1, 1, 1));
  return {
    type: 'box', edit_id: ++editId, box_id: state.boxId || 'console',
    bounds_mm: [-sx / 2, sx / 2, -sy / 2, sy / 2, -sz / 2, sz / 2],
    T_image_box: rigid.clone().transpose().toArray(),  // toArray() is column-major: transpose to row-major
  };
}

function sendEdit() {
  const m = currentBoxMessage();
  state.edits.set(m.edit_id, { t0: performance.now(), revision: null, done: false });
  lastEditSent = performance.now();
  send(m);
  updateBoxInfo('this console');
}
window.lamina.sendEdit = sendEdit;

transform.addEventListener('dragging-changed', (e) => {
  dragging = e.value;
  orbit.enabled = !e.value;
  if (!e.value) {
    sendEdit();  // the drag's end always publishes
    slicesAfterSurface = $('follow-box').checked;  // the surface first, then the slices
  }
});
transform.addEventListener('objectChange', () => {
  updateBoxInfo('this console');
  if (dragging && performance.now() - lastEditSent >= EDIT_INTERVAL_MS) sendEdit();
});

function onBoxAck(m) {
  const e = state.edits.get(m.edit_id);
  if (e) { e.revision = m.revision; e.acked = performance.now(); }
  state.boxRevision = Math.max(state.boxRevision, m.revision);
  if (m.readers === 0) {
    showError('box published, but no roi or sampler is listening');
    if (slicesAfterSurface) { slicesAfterSurface = false; requestSlicesAtBox(); }
  }
}

function setMode(mode) {
  transform.setMode(mode);
  for (const b of document.querySelectorAll('button.mode')) b.classList.toggle('active', b.id === `mode-${mode}`);
  requestRender();
}
$('mode-translate').onclick = () => setMode('translate');
$('mode-rotate').onclick = () => setMode('rotate');
$('mode-scale').onclick = () => setMode('scale');
$('view-box').onclick = frameBox;
window.addEventListener('keydown', (e) => {
  if (e.target instanceof HTMLInputElement) return;
  if (e.key === 'w') setMode('translate');
  else if (e.key === 'e') setMode('rotate');
  else if (e.key === 'r') setMode('scale');
  else if (e.key === 'f') frameBox();
});
// Where the box's centre is on the screen (CSS pixels of the page), for tests and benchmarks
// that drag its handle with the mouse.
window.lamina.boxCentreOnScreen = () => {
  const p = boxObject.position.clone().project(camera);
  const r = renderer.domElement.getBoundingClientRect();
  return { x: r.left + (p.x + 1) / 2 * r.width, y: r.top + (1 - p.y) / 2 * r.height };
};
window.lamina.boxPosition = () => boxObject.position.toArray();
window.lamina.boxSize = () => boxObject.scale.toArray().map(Math.abs);
window.lamina.boxQuaternion = () => boxObject.quaternion.toArray();
// A point on a handle of the gizmo (the picker mesh named `axis` in the current mode, e.g. the
// X arrow), scaled by `s` from the box centre to the picker's centre, and the screen direction
// of that axis: where a mouse drag must start and which way it moves the box.
window.lamina.handleOnScreen = (axis, s = 1) => {
  let picker = null;
  const group = transform._gizmo && transform._gizmo.picker[transform.mode];  // TransformControlsGizmo's pickers
  if (group) picker = group.children.find((o) => o.name === axis) || null;
  if (!picker) return null;
  gizmo.updateMatrixWorld(true);
  let centre = new THREE.Box3().setFromObject(picker).getCenter(new THREE.Vector3());
  let point = boxObject.position.clone().lerp(centre, s);
  if (transform.mode === 'rotate') {
    // The rotate pickers are rings (radius 0.5 in gizmo units) around the box's local axes:
    // take the ring's point nearest the camera, and the ring's tangent there as the direction.
    const axisWorld = new THREE.Vector3(axis === 'X' ? 1 : 0, axis === 'Y' ? 1 : 0, axis === 'Z' ? 1 : 0).applyQuaternion(boxObject.quaternion);
    const toCamera = camera.position.clone().sub(boxObject.position).projectOnPlane(axisWorld).normalize();
    const radius = 0.5 * picker.getWorldScale(new THREE.Vector3()).x * s;
    point = boxObject.position.clone().addScaledVector(toCamera, radius);
    centre = point.clone().addScaledVector(axisWorld.clone().cross(toCamera), radius);  // along the tangent
    const toScreen = (v) => {
      const p = v.clone().project(camera);
      const r = renderer.domElement.getBoundingClientRect();
      return { x: r.left + (p.x + 1) / 2 * r.width, y: r.top + (1 - p.y) / 2 * r.height };
    };
    const a = toScreen(point), b = toScreen(centre);
    const len = Math.hypot(b.x - a.x, b.y - a.y) || 1;
    return { x: a.x, y: a.y, dir: { x: (b.x - a.x) / len, y: (b.y - a.y) / len } };
  }
  const toScreen = (v) => {
    const p = v.clone().project(camera);
    const r = renderer.domElement.getBoundingClientRect();
    return { x: r.left + (p.x + 1) / 2 * r.width, y: r.top + (1 - p.y) / 2 * r.height };
  };
  const a = toScreen(boxObject.position), b = toScreen(centre), q = toScreen(point);
  const len = Math.hypot(b.x - a.x, b.y - a.y) || 1;
  return { x: q.x, y: q.y, dir: { x: (b.x - a.x) / len, y: (b.y - a.y) / len } };
};
window.lamina.hoveredAxis = () => transform.axis;

// ---- surface, points, path --------------------------------------------------------------------
function onMesh(h, a) {
  const arrived = performance.now();
  for (const e of state.edits.values()) if (e.revision !== null && e.revision <= h.box_revision && e.arrived === undefined) e.arrived = arrived;
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(a.vertices, 3));
  g.setIndex(new THREE.BufferAttribute(a.triangles, 1));
  g.computeVertexNormals();
  if (surface) { scene.remove(surface); surface.geometry.dispose(); }
  surface = new THREE.Mesh(g, surfaceMaterial);
  scene.add(surface);
  if (firstBox && !boxObject.visible) {
    // A console started after the box was sent sees the (latched) surface but not the box:
    // look at the surface.
    g.computeBoundingSphere();
    firstBox = false;
    orbit.target.copy(g.boundingSphere.center);
    camera.position.copy(g.boundingSphere.center).addScaledVector(new THREE.Vector3(0.35, -1, 0.55).normalize(), g.boundingSphere.radius * 4 + 12);
    orbit.update();
  }
  const revision = h.box_revision;
  requestRender((now) => {
    state.surfaceVersion++;
    state.surfaceRevision = revision;
    state.surfaceTriangles = a.triangles.length / 3;
    for (const [id, e] of state.edits) {
      if (e.done || e.revision === null || e.revision > revision) continue;
      e.done = true;
      const ms = now - e.t0;
      state.latencies.push({ edit_id: id, revision: e.revision, ms, superseded: e.revision < revision,
        to_ack_ms: e.acked - e.t0, to_mesh_ms: e.arrived - e.t0, mesh_to_drawn_ms: now - e.arrived });
      if (e.revision === revision && slicesAfterSurface && state.edits.size === 1) {
        slicesAfterSurface = false;
        requestSlicesAtBox();
      }
      if (e.revision === revision) $('latency').textContent = `box edit -> surface drawn: ${ms.toFixed(0)} ms (${state.surfaceTriangles} triangles, roi ${h.compute_ms.toFixed(0)} ms)`;
      state.edits.delete(id);
    }
  });
}

function setPoints(points, array) {
  points.geometry.dispose();
  points.geometry = new THREE.BufferGeometry();
  points.geometry.setAttribute('position', new THREE.BufferAttribute(array, 3));
}

function onPairs(h, a) {
  setPoints(upperPoints, a.upper);
  setPoints(lowerPoints, a.lower);
  state.pairsVersion++;
  state.pairsRevision = h.box_revision;
  requestRender();
}

// Colour by speed: slow blue, fast red (HSL hue 240 -> 0); retracts grey.
function onPath(h, a) {
  const n = a.speed.length;
  const colors = new Float32Array(3 * n);
  const c = new THREE.Color();
  const span = Math.max(h.v_max_mm_s - h.v_min_mm_s, 1e-9);
  for (let i = 0; i < n; ++i) {
    if (a.kind[i] === 2) c.setRGB(0.45, 0.45, 0.45);
    else c.setHSL((1 - THREE.MathUtils.clamp((a.speed[i] - h.v_min_mm_s) / span, 0, 1)) * 2 / 3, 1, 0.5);
    c.toArray(colors, 3 * i);
  }
  pathLine.geometry.dispose();
  pathLine.geometry = new THREE.BufferGeometry();
  pathLine.geometry.setAttribute('position', new THREE.BufferAttribute(a.positions, 3));
  pathLine.geometry.setAttribute('color', new THREE.BufferAttribute(colors, 3));
  pathPositions = a.positions;
  state.pathVersion++;
  state.plan = { plan_hash: h.plan_hash, verified: h.verified };
  $('plan').className = '';
  $('plan').innerHTML = `${h.verified ? '<span class="armed">verified</span>' : '<span class="notarmed">REFUSED</span>'} ` +
    `${h.plan_hash.slice(0, 18)}…<br>${h.waypoint_count} waypoints, ${h.layer_count} layers of ${h.layer_thickness_mm} mm, margin ${h.margin_mm} mm, C_m ${h.c_m}`;
  $('legend').innerHTML = `speed ${h.v_min_mm_s.toFixed(1)} <span></span> ${h.v_max_mm_s.toFixed(1)} mm/s`;
  updateExecute();
  requestRender();
}

// ---- registration, robot, safety ----------------------------------------------------------------
// Every stage of the chain at the target: image -> tracker (the block), tracker -> robot (probe
// touches, or given), the chain's TRE; the touch registration's age; or why it is not valid.
function onRegistration(m) {
  state.registration = m;
  const mm = (v) => (v >= 0 ? `${v.toFixed(3)} mm` : 'n/a');
  const method = m.tracker_robot_method || 'none';
  let robot = `tracker-robot: ${method}`;
  if (method === 'probe_touch') {
    const ageMin = (Date.now() * 1e6 - m.tracker_robot_stamp_ns) / 6e10;
    robot += `, ${m.tracker_robot_residuals_mm.length} stations, FRE ${mm(m.fre_tracker_robot_mm)}, TRE ${mm(m.tre_tracker_robot_mm)}, ${ageMin.toFixed(0)} min old`;
  }
  $('registration').className = '';
  $('registration').innerHTML = `${m.valid ? '<span class="armed">valid</span>' : '<span class="notarmed">not valid</span>'}` +
    `${m.valid ? '' : ': ' + (m.refusal || '')}<br>` +
    `image-tracker: FRE ${mm(m.fre_image_tracker_mm)}, TRE ${mm(m.tre_image_tracker_mm)}<br>${robot}<br>` +
    `chain TRE ${mm(m.predicted_tre_mm)} at ${m.tre_target ?? 'unknown'}` +
    (m.offset_correction_mm ? `<br>offset correction ${m.offset_correction_mm >= 0 ? '+' : ''}${m.offset_correction_mm.toFixed(3)} mm along N_d (by contact)` : '');
}

// The offset correction's approach: run it; the guarded move stops at contact and comes back.
function onApproach(m) {
  state.approach = m;
  $('run-approach').disabled = false;
  $('approach').className = '';
  $('approach').textContent = `approach: down the plan's start at ${m.speed_mm_s} mm/s until ${m.contact_force_n} N; run it, then the plan is made again under the correction`;
}

// The robot registration's tour: run it, then touch the burr at each stop.
function onTour(m) {
  state.tour = m;
  $('run-tour').disabled = false;
  $('tour').className = '';
  $('tour').textContent = `tour: ${m.stations_robot_mm.length} stations, ${m.speed_mm_s} mm/s, ${m.dwell_s} s at each; touch the burr with the probe at every stop`;
}

// The latest pivot calibration of each tool: its tip and residual, or why it was refused.
const calibrations = new Map();
function onCalibration(m) {
  calibrations.set(m.tool_id, m);
  $('calibration').className = '';
  $('calibration').innerHTML = [...calibrations.values()].map((c) => c.accepted
    ? `${c.tool_id} <span class="armed">calibrated</span>: ${(c.point || 'tip').replace('_', ' ')} (${c.t_tool_tip_mm.map((v) => v.toFixed(2)).join(', ')}) mm, ` +
      (c.method === 'probe_touch_joint'
        ? `from the robot registration's ${c.pose_count} tilted touches, FRE ${c.residual_rms_mm.toFixed(3)} mm`
        : `pivot residual ${c.residual_rms_mm.toFixed(3)} mm RMS, ${c.pose_count} of ${c.poses_seen} poses`) +
      (c.predicted_sd_mm > 0 ? `, 1 sd ${c.predicted_sd_mm.toFixed(3)} mm` : '')
    : `${c.tool_id} <span class="notarmed">refused</span>: ${c.refusal}`).join('<br>');
}

function onRobot(m) {
  state.robot = m;
  $('robot').className = '';
  $('robot').innerHTML = `${m.connected ? 'connected' : '<span class="notarmed">not connected</span>'}, ` +
    `${m.program_running ? 'program running' : 'idle'}<br>waypoint ${m.current_waypoint}` +
    `${state.motion ? ' / ' + state.motion.waypoint_count + ' (' + state.motion.state + ')' : ''}<br>` +
    `force ${m.force_n.toFixed(1)} N, speed ${m.speed_mm_s.toFixed(1)} mm/s, safety mode ${m.safety_mode}<br>` +
    `speed override ${(100 * m.speed_override).toFixed(0)} % (controller scaling ${(100 * m.speed_scaling).toFixed(0)} %)`;
  // The slider follows what the controller applies, unless the surgeon is moving it.
  if (document.activeElement !== $('speed-override')) {
    $('speed-override').value = Math.round(100 * m.speed_override);
    $('speed-override-value').textContent = `${Math.round(100 * m.speed_override)} %`;
  }
  $('force-bar').style.width = `${Math.min(100, m.force_n)}%`;
  if (m.tip_image_mm) {
    toolMarker.position.fromArray(m.tip_image_mm);
    toolMarker.visible = true;
  }
  if (pathPositions && m.program_running && 3 * m.current_waypoint + 2 < pathPositions.length) {
    waypointMarker.position.fromArray(pathPositions, 3 * m.current_waypoint);
    waypointMarker.visible = true;
  }
  requestRender();
}

function onMotion(m) {
  state.motion = m;
  if (pathPositions && 3 * m.current_waypoint + 2 < pathPositions.length) {
    waypointMarker.position.fromArray(pathPositions, 3 * m.current_waypoint);
    waypointMarker.visible = m.state === 'running';
    requestRender();
  }
}

function onTools(m) {
  $('tools').className = '';
  $('tools').innerHTML = m.tools.map((t) =>
    `${t.tool_id}: <span class="${t.status === 'valid' ? 'armed' : 'notarmed'}">${t.status}</span> rms ${t.rms_error_mm.toFixed(2)} mm`).join('<br>');
}

const monitors = new Map();
function onSafetyStatus(m) {
  monitors.set(m.monitor_name, m);
  state.monitors = Object.fromEntries(monitors);
  $('monitors').className = '';
  $('monitors').innerHTML = [...monitors.values()].map((s) =>
    `${s.monitor_name} (${s.channel}, ${s.ownership_strength}): ` +
    (s.armed ? '<span class="armed">ARMED</span>' : `<span class="notarmed">NOT ARMED</span> ${s.reason ? '— ' + s.reason : ''}`)).join('<br>');
  updateExecute();
}

function onSafetyEvent(m) {
  addEvent(m);
}

function addEvent(m) {
  state.events.push(m);
  const li = document.createElement('li');
  li.className = m.severity;
  const t = m.stamp_ns ? new Date(m.stamp_ns / 1e6).toLocaleTimeString() : new Date().toLocaleTimeString();
  li.textContent = `${t} [${m.rule}] ${m.message}${m.source ? ' (' + m.source + ')' : ''}`;
  $('events').prepend(li);
}

const components = new Map();
function onHeartbeat(m) {
  components.set(m.component, m);
  $('components').innerHTML = [...components.values()].map((c) =>
    `<span class="${c.state === 'running' ? '' : 'notarmed'}">${c.component}</span>`).join(', ');
}

// ---- buttons: stop, re-arm, execute ---------------------------------------------------------------
$('stop').onclick = () => send({ type: 'stop' });

// Re-arm and execute take a second press within 3 s: explicit, never by accident.
function twoStep(button, label, action) {
  let armedUntil = 0;
  button.onclick = () => {
    const now = performance.now();
    if (now < armedUntil) {
      armedUntil = 0;
      button.classList.remove('confirm');
      button.textContent = label;
      action();
      return;
    }
    armedUntil = now + 3000;
    button.classList.add('confirm');
    button.textContent = `${label}: press again`;
    setTimeout(() => { if (performance.now() >= armedUntil) { button.classList.remove('confirm'); button.textContent = label; } }, 3100);
  };
}
twoStep($('rearm'), 're-arm monitors', () => send({ type: 'rearm' }));
$('speed-override').oninput = () => {
  $('speed-override-value').textContent = `${$('speed-override').value} %`;
};
$('speed-override').onchange = () => {
  send({ type: 'speed_override', fraction: Number($('speed-override').value) / 100 });
};
$('register-robot').onclick = () => {
  send({ type: 'register_robot', duration_s: 120 });
  $('tour').className = '';
  $('tour').textContent = 'planning the tour...';
};
$('run-tour').onclick = () => {
  if (state.tour) send({ type: 'execute', plan_hash: state.tour.plan_hash });
};
$('correct-offset').onclick = () => {
  send({ type: 'correct_offset' });
  $('approach').className = '';
  $('approach').textContent = 'planning the approach...';
};
$('run-approach').onclick = () => {
  if (state.approach) send({ type: 'execute', plan_hash: state.approach.plan_hash });
};
$('calibrate-probe').onclick = () => {
  send({ type: 'calibrate', tool_id: 'M_P', duration_s: 15 });
  $('calibration').className = '';
  $('calibration').textContent = 'M_P: pivot the probe in its divot for 15 s (lean it 20-30 degrees and turn it round)';
};
twoStep($('execute'), 'execute plan', () => state.plan && send({ type: 'execute', plan_hash: state.plan.plan_hash }));
function updateExecute() {
  const armed = monitors.size > 0 && [...monitors.values()].every((m) => m.armed);
  $('execute').disabled = !(state.plan && state.plan.verified && armed);
}

// ---- slices ----------------------------------------------------------------------------------------
const AXES = ['axial', 'coronal', 'sagittal'];
const slices = {};
function onVolume(m) {
  state.volume = m;
  const n = { axial: m.dims[2], coronal: m.dims[1], sagittal: m.dims[0] };
  for (const axis of AXES) {
    const input = $(`idx-${axis}`);
    input.max = n[axis] - 1;
    input.value = Math.floor(n[axis] / 2);
  }
  if (state.boxReceived && $('follow-box').checked) requestSlicesAtBox();
  else for (const axis of AXES) requestSlice(axis);
}
function requestSlice(axis) {
  if (!state.volume) return;
  send({ type: 'slice', axis, index: Number($(`idx-${axis}`).value) });
}
function requestSlicesAtBox() {
  if (!state.volume || !boxObject.visible) return;
  const T = new THREE.Matrix4().set(...state.volume.T_voxel_image);
  const ijk = boxObject.position.clone().applyMatrix4(T);
  const idx = { sagittal: ijk.x, coronal: ijk.y, axial: ijk.z };
  for (const axis of AXES) {
    const input = $(`idx-${axis}`);
    input.value = THREE.MathUtils.clamp(Math.round(idx[axis]), 0, Number(input.max));
    requestSlice(axis);
  }
}
for (const axis of AXES) $(`idx-${axis}`).addEventListener('input', () => requestSlice(axis));
for (const id of ['wl-level', 'wl-width']) $(id).addEventListener('input', () => AXES.forEach(drawSlice));

function onSlice(h, a) {
  slices[h.axis] = { h, voxels: a.voxels };
  drawSlice(h.axis);
}
function drawSlice(axis) {
  const s = slices[axis];
  if (!s) return;
  const { width, height, spacing_u_mm, spacing_v_mm, index } = s.h;
  const canvas = $(`slice-${axis}`);
  canvas.width = width;
  canvas.height = height;
  canvas.style.aspectRatio = `${width * spacing_u_mm} / ${height * spacing_v_mm}`;
  const level = Number($('wl-level').value), w = Math.max(Number($('wl-width').value), 1);
  const lo = level - w / 2;
  const ctx = canvas.getContext('2d');
  const img = ctx.createImageData(width, height);
  // Axial rows as stored (j down); coronal and sagittal with k up (superior at the top).
  const flip = axis !== 'axial';
  for (let v = 0; v < height; ++v) {
    const row = flip ? height - 1 - v : v;
    for (let u = 0; u < width; ++u) {
      const g = Math.max(0, Math.min(255, ((s.voxels[v * width + u] - lo) / w) * 255));
      const o = 4 * (row * width + u);
      img.data[o] = img.data[o + 1] = img.data[o + 2] = g;
      img.data[o + 3] = 255;
    }
  }
  ctx.putImageData(img, 0, 0);
  $(`lbl-${axis}`).textContent = ` ${index}`;
  state.slicesDrawn[axis]++;
}

if (!THREE.REVISION) showError('three.js did not load');
connect();
