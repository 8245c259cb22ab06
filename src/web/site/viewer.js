// vdtm web viewer: view-dependent texture mapping of a `vdtm export-web` site in WebGL2
// (blend.frag.glsl holds the blend). Cameras follow COLMAP: cam_from_world rotation R and
// translation t, x right, y down, z forward, upper-left pixel centre at (0.5, 0.5); positions are
// kept in the site's local frame (world minus scene.json's origin).
//
// URL fragment: #pos=X,Y,Z&q=QW,QX,QY,QZ&fov=DEG  camera centre (world), COLMAP's cam_from_world
// quaternion, vertical field of view; written back as the camera moves. Also: ui=0 (no panel),
// mode=0..2 (colour, top photo, photo count), hole=R,G,B (0..255), size=WxH (canvas size in CSS
// pixels), bench=N (time N frames of a scripted orbit; results in #report).
'use strict';

const errors = [];
function reportError(message) {
  errors.push(String(message));
  console.error('vdtm: ' + message);
  document.getElementById('errors').textContent = errors.join('\n');
  document.title = 'vdtm error: ' + errors[0];
  writeReport();
}
window.addEventListener('error', (e) => reportError(e.message + ' (' + e.filename + ':' + e.lineno + ')'));
window.addEventListener('unhandledrejection', (e) => reportError('unhandled: ' + e.reason));

const state = { ready: false, frames: 0, frameMs: null, bench: null, contributors: [] };
function writeReport() {
  document.getElementById('report').textContent = JSON.stringify({
    ready: state.ready, errors, frame_ms: state.frameMs, bench: state.bench,
    camera: state.camera ? fragmentOf(state.camera) : null, contributors: state.contributors,
  });
}

// Files are read synchronously while the page loads, and the photos as images of the document,
// so that the page's load event (and with it a headless browser's --dump-dom or --screenshot)
// waits until the first frame is drawn.
function load(url, type) {
  const request = new XMLHttpRequest();
  request.open('GET', url, false);
  if (type === 'arraybuffer') request.overrideMimeType('text/plain; charset=x-user-defined');
  try {
    request.send();
  } catch (e) {
    throw new Error('cannot load ' + url + ' (from disk, start Chromium with --allow-file-access-from-files, or serve the folder)');
  }
  if (!(request.status === 0 || request.status === 200) || !request.responseText) throw new Error('cannot load ' + url + ' (' + request.status + ')');
  if (type === 'json') return JSON.parse(request.responseText);
  if (type !== 'arraybuffer') return request.responseText;
  const text = request.responseText, bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i) & 0xff;
  return bytes.buffer;
}
const imageHolder = document.createElement('div');
imageHolder.style.display = 'none';
document.body.appendChild(imageHolder);
function loadImage(url) {
  return new Promise((resolve, reject) => {
    const image = new Image();
    image.onload = () => resolve(image);
    image.onerror = () => reject(new Error('cannot load ' + url));
    image.src = url;
    imageHolder.appendChild(image);
  });
}

// --- small linear algebra (row-major 3x3 as arrays of 9) ---
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const normalize = (a) => scale(a, 1 / Math.hypot(a[0], a[1], a[2]));
const row = (R, i) => [R[3 * i], R[3 * i + 1], R[3 * i + 2]];
const fromRows = (a, b, c) => [...a, ...b, ...c];
function mulRT(R, v) { return [R[0] * v[0] + R[3] * v[1] + R[6] * v[2], R[1] * v[0] + R[4] * v[1] + R[7] * v[2], R[2] * v[0] + R[5] * v[1] + R[8] * v[2]]; }
function rotate(v, axis, angle) {  // Rodrigues
  const c = Math.cos(angle), s = Math.sin(angle), k = normalize(axis);
  return add(add(scale(v, c), scale(cross(k, v), s)), scale(k, dot(k, v) * (1 - c)));
}
// Rows of cam_from_world R are the camera axes in world coordinates.
function rotateCamera(R, axis, angle) { return fromRows(rotate(row(R, 0), axis, angle), rotate(row(R, 1), axis, angle), rotate(row(R, 2), axis, angle)); }
function quatToR(w, x, y, z) {
  const n = Math.hypot(w, x, y, z); w /= n; x /= n; y /= n; z /= n;
  return [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
          2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)];
}
function RToQuat(R) {
  const t = R[0] + R[4] + R[8];
  let w, x, y, z;
  if (t > 0) { const s = 0.5 / Math.sqrt(t + 1); w = 0.25 / s; x = (R[7] - R[5]) * s; y = (R[2] - R[6]) * s; z = (R[3] - R[1]) * s; }
  else if (R[0] > R[4] && R[0] > R[8]) { const s = 2 * Math.sqrt(1 + R[0] - R[4] - R[8]); w = (R[7] - R[5]) / s; x = 0.25 * s; y = (R[1] + R[3]) / s; z = (R[2] + R[6]) / s; }
  else if (R[4] > R[8]) { const s = 2 * Math.sqrt(1 + R[4] - R[0] - R[8]); w = (R[2] - R[6]) / s; x = (R[1] + R[3]) / s; y = 0.25 * s; z = (R[5] + R[7]) / s; }
  else { const s = 2 * Math.sqrt(1 + R[8] - R[0] - R[4]); w = (R[3] - R[1]) / s; x = (R[2] + R[6]) / s; y = (R[5] + R[7]) / s; z = 0.25 * s; }
  return w < 0 ? [-w, -x, -y, -z] : [w, x, y, z];
}

// --- the camera: centre (local), cam_from_local rotation R, vertical fov (degrees), orbit target ---
let scene, origin;
function fragmentOf(cam) {
  const c = add(cam.center, origin), q = RToQuat(cam.R), f = (v) => v.toPrecision(10).replace(/\.?0+$/, '');
  return 'pos=' + c.map(f).join(',') + '&q=' + q.map(f).join(',') + '&fov=' + f(cam.fov);
}
function parseFragment() {
  const params = {};
  for (const part of location.hash.replace(/^#/, '').split('&')) {
    const [key, value] = part.split('=');
    if (key) params[key] = value === undefined ? '' : decodeURIComponent(value);
  }
  return params;
}
function numbers(text, count, what) {
  const values = text.split(',').map(Number);
  if (values.length !== count || values.some((v) => !Number.isFinite(v))) throw new Error('URL fragment: ' + what + ' needs ' + count + ' numbers');
  return values;
}
function photoCamera(i) {
  const p = scene.photos[i];
  return { center: p.center.slice(), R: p.cam_from_local_rotation.slice(), fov: 2 * Math.atan(p.height / 2 / p.fy) * 180 / Math.PI };
}

const canvas = document.getElementById('view');
const gl = canvas.getContext('webgl2', { antialias: false, preserveDrawingBuffer: true, alpha: false });
let programs, geometry, textures, up, target, initialCamera, mode = 0, hole = [0, 0, 0, 1];

function compile(vertex, fragment) {
  const program = gl.createProgram();
  for (const [type, source] of [[gl.VERTEX_SHADER, vertex], [gl.FRAGMENT_SHADER, fragment]]) {
    const shader = gl.createShader(type);
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error('shader: ' + gl.getShaderInfoLog(shader));
    gl.attachShader(program, shader);
  }
  gl.bindAttribLocation(program, 0, 'aPosition');
  gl.bindAttribLocation(program, 1, 'aNormal');
  gl.linkProgram(program);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error('link: ' + gl.getProgramInfoLog(program));
  const uniforms = {};
  for (let i = 0; i < gl.getProgramParameter(program, gl.ACTIVE_UNIFORMS); ++i) {
    const name = gl.getActiveUniform(program, i).name.replace(/\[0\]$/, '');
    uniforms[name] = gl.getUniformLocation(program, name);
  }
  return { program, uniforms };
}

function buildGeometry(buffer) {
  const magic = new TextDecoder().decode(new Uint8Array(buffer, 0, 8));
  if (magic !== 'VDTMPRX1') throw new Error('proxy.bin: not a vdtm proxy');
  const [vertices, faces] = new Uint32Array(buffer, 8, 2);
  const positions = new Float32Array(buffer, 16, 3 * vertices);
  const indices = new Uint32Array(buffer, 16 + 12 * vertices, 3 * faces);
  // Flat faces: each triangle its own vertices with the face normal, as the renderer shades.
  const soup = new Float32Array(faces * 18);
  for (let f = 0; f < faces; ++f) {
    const v = [0, 1, 2].map((k) => Array.from(positions.subarray(3 * indices[3 * f + k], 3 * indices[3 * f + k] + 3)));
    const n = cross(sub(v[1], v[0]), sub(v[2], v[0]));
    const len = Math.hypot(...n) || 1;
    for (let k = 0; k < 3; ++k) soup.set([...v[k], n[0] / len, n[1] / len, n[2] / len], 18 * f + 6 * k);
  }
  const vao = gl.createVertexArray();
  gl.bindVertexArray(vao);
  gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
  gl.bufferData(gl.ARRAY_BUFFER, soup, gl.STATIC_DRAW);
  gl.enableVertexAttribArray(0);
  gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 24, 0);
  gl.enableVertexAttribArray(1);
  gl.vertexAttribPointer(1, 3, gl.FLOAT, false, 24, 12);
  return { vao, count: 3 * faces };
}

function rowsOf(cam, fx, fy, cx, cy) {  // P = K [R | t], t = -R c
  const R = cam.R, t = scale(mulRT(fromRows([R[0], R[3], R[6]], [R[1], R[4], R[7]], [R[2], R[5], R[8]]), cam.center), -1);
  const r = [row(R, 0), row(R, 1), row(R, 2)];
  return new Float32Array([
    ...add(scale(r[0], fx), scale(r[2], cx)), fx * t[0] + cx * t[2],
    ...add(scale(r[1], fy), scale(r[2], cy)), fy * t[1] + cy * t[2],
    ...r[2], t[2]]);
}
function farOf(center) {  // beyond the proxy's farthest corner
  const { min, max } = scene.bounds;
  let far = 0;
  for (let i = 0; i < 8; ++i) far = Math.max(far, Math.hypot(...sub([i & 1 ? max[0] : min[0], i & 2 ? max[1] : min[1], i & 4 ? max[2] : min[2]], center)));
  return far * 1.05 + 1e-6;
}

function drawProxy(program, rows, width, height, flip, far) {
  gl.useProgram(program.program);
  gl.uniform4fv(program.uniforms.uRows, rows);
  gl.uniform2f(program.uniforms.uSize, width, height);
  gl.uniform1f(program.uniforms.uFlipY, flip ? 1 : 0);
  gl.uniform1f(program.uniforms.uFar, far);
  gl.bindVertexArray(geometry.vao);
  gl.drawArrays(gl.TRIANGLES, 0, geometry.count);
}

function buildTextures(colors, feathers) {
  const n = scene.photos.length;
  const w = Math.max(...scene.photos.map((p) => p.width)), h = Math.max(...scene.photos.map((p) => p.height));
  gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
  gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
  const array = (internal, format, images) => {
    const texture = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, texture);
    gl.texStorage3D(gl.TEXTURE_2D_ARRAY, 1, internal, w, h, n);
    for (const filter of [gl.TEXTURE_MIN_FILTER, gl.TEXTURE_MAG_FILTER]) gl.texParameteri(gl.TEXTURE_2D_ARRAY, filter, gl.NEAREST);
    if (images) images.forEach((image, i) => gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, i, image.width, image.height, 1, format, gl.UNSIGNED_BYTE, image));
    return texture;
  };
  const color = array(gl.SRGB8, gl.RGB, colors);
  const feather = array(gl.R8, gl.RED, feathers);
  const depth = array(gl.DEPTH_COMPONENT32F, null, null);
  // Cameras: 5 vectors per photo in a uniform block (P rows, centre + far, size + focal + bias
  // per depth).
  const data = new Float32Array(n * 20);
  scene.photos.forEach((p, i) => {
    const cam = { center: p.center, R: p.cam_from_local_rotation };
    data.set(rowsOf(cam, p.fx, p.fy, p.cx, p.cy), 20 * i);
    data.set([...p.center, farOf(p.center), p.width, p.height, Math.sqrt(p.fx * p.fy),
              scene.blend.depth_bias_pixels / Math.min(p.fx, p.fy)], 20 * i + 12);
  });
  const cameras = gl.createBuffer();
  gl.bindBuffer(gl.UNIFORM_BUFFER, cameras);
  gl.bufferData(gl.UNIFORM_BUFFER, data, gl.STATIC_DRAW);
  gl.uniformBlockBinding(programs.blend.program, gl.getUniformBlockIndex(programs.blend.program, 'Cameras'), 0);
  // Depth maps, rendered here from the proxy: one layer per photo at the photo's size.
  const framebuffer = gl.createFramebuffer();
  gl.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
  gl.enable(gl.DEPTH_TEST);
  gl.depthFunc(gl.LESS);
  scene.photos.forEach((p, i) => {
    gl.framebufferTextureLayer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, depth, 0, i);
    gl.drawBuffers([gl.NONE]);
    gl.viewport(0, 0, p.width, p.height);
    gl.clearDepth(1);
    gl.clear(gl.DEPTH_BUFFER_BIT);
    const cam = { center: p.center, R: p.cam_from_local_rotation };
    drawProxy(programs.depth, rowsOf(cam, p.fx, p.fy, p.cx, p.cy), p.width, p.height, false, farOf(p.center));
  });
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  return { color, feather, depth, cameras };
}

// One frame of `cam` at width x height into the bound framebuffer.
function render(cam, width, height, frameMode) {
  const fy = height / 2 / Math.tan(cam.fov * Math.PI / 360);
  const far = farOf(cam.center);
  gl.viewport(0, 0, width, height);
  gl.enable(gl.DEPTH_TEST);
  gl.clearColor(hole[0], hole[1], hole[2], 1);
  gl.clearDepth(1);
  gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
  const b = programs.blend;
  gl.useProgram(b.program);
  gl.bindBufferBase(gl.UNIFORM_BUFFER, 0, textures.cameras);
  const units = [[gl.TEXTURE_2D_ARRAY, textures.color, 'uColor'], [gl.TEXTURE_2D_ARRAY, textures.feather, 'uFeather'],
                 [gl.TEXTURE_2D_ARRAY, textures.depth, 'uDepth']];
  units.forEach(([kind, texture, name], unit) => {
    gl.activeTexture(gl.TEXTURE0 + unit);
    gl.bindTexture(kind, texture);
    gl.uniform1i(b.uniforms[name], unit);
  });
  gl.uniform1i(b.uniforms.uCount, scene.photos.length);
  gl.uniform1i(b.uniforms.uK, scene.blend.k);
  gl.uniform1f(b.uniforms.uEpsilon, scene.blend.epsilon);
  gl.uniform1f(b.uniforms.uFullSlot, scene.blend.full_slot_feather);
  gl.uniform1i(b.uniforms.uThesis, scene.blend.fitness === 'thesis' ? 1 : 0);
  gl.uniform3fv(b.uniforms.uEye, cam.center);
  gl.uniform1i(b.uniforms.uMode, frameMode);
  gl.uniform4fv(b.uniforms.uHole, hole);
  drawProxy(b, rowsOf(cam, fy, fy, width / 2, height / 2), width, height, true, far);
}

// The photos contributing most to the view: top photo per pixel of a small frame, read back.
let idTarget;
function contributors(cam) {
  const w = 96, h = Math.max(1, Math.round(96 * canvas.height / canvas.width));
  if (!idTarget || idTarget.h !== h) {
    const texture = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, texture);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA8, w, h);
    const depth = gl.createRenderbuffer();
    gl.bindRenderbuffer(gl.RENDERBUFFER, depth);
    gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT32F, w, h);
    const fb = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, texture, 0);
    gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, depth);
    idTarget = { fb, h };
  }
  gl.bindFramebuffer(gl.FRAMEBUFFER, idTarget.fb);
  const saved = hole;
  hole = [0, 0, 0, 1];
  render(cam, w, h, 3);
  hole = saved;
  const pixels = new Uint8Array(4 * w * h);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  const counts = new Map();
  let covered = 0;
  for (let i = 0; i < pixels.length; i += 4) {
    if (pixels[i] === 0) continue;
    ++covered;
    counts.set(pixels[i] - 1, (counts.get(pixels[i] - 1) || 0) + 1);
  }
  return [...counts.entries()].sort((a, b) => b[1] - a[1]).slice(0, 6)
    .map(([i, c]) => ({ photo: scene.photos[i].name, share: +(c / covered).toFixed(3) }));
}

// --- interaction ---
let dirty = true, lastFrame = 0, frameEma = null, lastUrl = 0, lastContributors = 0;
function setCamera(cam) { state.camera = cam; dirty = true; schedule(); }
function setTargetAhead() {  // orbit target: the point ahead at the proxy centre's depth
  const mid = scale(add(scene.bounds.min, scene.bounds.max), 0.5);
  const forward = row(state.camera.R, 2);
  target = add(state.camera.center, scale(forward, Math.max(1e-3, dot(sub(mid, state.camera.center), forward))));
}
function orbit(dx, dy) {
  const cam = state.camera, speed = 0.005;
  let R = rotateCamera(cam.R, up, -dx * speed);
  let c = add(target, rotate(sub(cam.center, target), up, -dx * speed));
  const right = row(R, 0);
  R = rotateCamera(R, right, dy * speed);
  c = add(target, rotate(sub(c, target), right, dy * speed));
  setCamera({ ...cam, R, center: c });
}
function pan(dx, dy) {
  const cam = state.camera, distance = Math.hypot(...sub(target, cam.center));
  const s = distance * 2 * Math.tan(cam.fov * Math.PI / 360) / canvas.clientHeight;
  const move = add(scale(row(cam.R, 0), -dx * s), scale(row(cam.R, 1), -dy * s));
  target = add(target, move);
  setCamera({ ...cam, center: add(cam.center, move) });
}
function zoom(factor) {
  const cam = state.camera;
  setCamera({ ...cam, center: add(target, scale(sub(cam.center, target), factor)) });
}
function showPhoto(i) {
  i = (i + scene.photos.length) % scene.photos.length;
  document.getElementById('photo').value = i;
  document.getElementById('photo-name').textContent = scene.photos[i].name;
  setCamera(photoCamera(i));
  setTargetAhead();
}
function nearestPhoto() {
  let best = 0;
  scene.photos.forEach((p, i) => { if (Math.hypot(...sub(p.center, state.camera.center)) < Math.hypot(...sub(scene.photos[best].center, state.camera.center))) best = i; });
  return best;
}
function installControls() {
  const pointers = new Map();
  let pinch = null;
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => { canvas.setPointerCapture(e.pointerId); pointers.set(e.pointerId, { x: e.clientX, y: e.clientY, button: e.button, shift: e.shiftKey }); pinch = null; });
  canvas.addEventListener('pointerup', (e) => { pointers.delete(e.pointerId); pinch = null; });
  canvas.addEventListener('pointercancel', (e) => { pointers.delete(e.pointerId); pinch = null; });
  canvas.addEventListener('pointermove', (e) => {
    const p = pointers.get(e.pointerId);
    if (!p) return;
    const dx = e.clientX - p.x, dy = e.clientY - p.y;
    p.x = e.clientX; p.y = e.clientY;
    if (pointers.size === 2) {  // two fingers: pinch zooms, the midpoint pans
      const [a, b] = [...pointers.values()];
      const spread = Math.hypot(a.x - b.x, a.y - b.y), mid = [(a.x + b.x) / 2, (a.y + b.y) / 2];
      if (pinch) { zoom(pinch.spread / Math.max(spread, 1)); pan(mid[0] - pinch.mid[0], mid[1] - pinch.mid[1]); }
      pinch = { spread, mid };
    } else if (p.button === 2 || p.button === 1 || p.shift) {
      pan(dx, dy);
    } else {
      orbit(dx, dy);
    }
  });
  canvas.addEventListener('wheel', (e) => { e.preventDefault(); zoom(Math.exp(e.deltaY * 0.001)); }, { passive: false });
  const held = new Set();
  window.addEventListener('keyup', (e) => held.delete(e.key.toLowerCase()));
  window.addEventListener('keydown', (e) => {
    const key = e.key.toLowerCase();
    if ('wasdqe'.includes(key) && key.length === 1) { held.add(key); schedule(); }
    else if (key === '[' || key === 'arrowleft') showPhoto(+document.getElementById('photo').value - 1);
    else if (key === ']' || key === 'arrowright') showPhoto(+document.getElementById('photo').value + 1);
    else if (key === 'n') showPhoto(nearestPhoto());
    else if (key === 'r') { setCamera(initialCamera); setTargetAhead(); }
    else if (key === 'g') { mode = (mode + 1) % 3; dirty = true; schedule(); }
    else if (key === 'h') document.getElementById('panel').classList.toggle('hidden');
  });
  state.fly = (seconds) => {  // WASD QE: move along the camera's axes, a tenth of the scene per second
    if (!held.size) return false;
    const { min, max } = scene.bounds, speed = 0.3 * Math.hypot(...sub(max, min)) * seconds, cam = state.camera;
    let move = [0, 0, 0];
    const axes = { w: [2, 1], s: [2, -1], d: [0, 1], a: [0, -1], e: [1, -1], q: [1, 1] };
    for (const key of held) move = add(move, scale(row(cam.R, axes[key][0]), axes[key][1] * speed));
    target = add(target, move);
    setCamera({ ...cam, center: add(cam.center, move) });
    return true;
  };
  const slider = document.getElementById('photo');
  slider.max = scene.photos.length - 1;
  slider.addEventListener('input', () => showPhoto(+slider.value));
  const fov = document.getElementById('fov');
  fov.addEventListener('input', () => setCamera({ ...state.camera, fov: +fov.value }));
  document.getElementById('snap').onclick = () => showPhoto(nearestPhoto());
  document.getElementById('reset').onclick = () => { setCamera(initialCamera); setTargetAhead(); };
  document.getElementById('diag').onclick = () => { mode = (mode + 1) % 3; dirty = true; schedule(); };
  window.addEventListener('resize', () => { dirty = true; schedule(); });
  window.addEventListener('hashchange', () => { if (location.hash.slice(1) !== fragmentOf(state.camera)) applyFragment(); });
}

let scheduled = false;
function schedule() {
  if (scheduled || !state.ready) return;
  scheduled = true;
  requestAnimationFrame(frame);
}
function frame(now) {
  scheduled = false;
  const seconds = lastFrame ? Math.min(0.1, (now - lastFrame) / 1000) : 1 / 60;
  const flying = state.fly(seconds);
  if (!dirty) { lastFrame = 0; return; }
  dirty = false;
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(canvas.clientWidth * dpr)), h = Math.max(1, Math.round(canvas.clientHeight * dpr));
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  render(state.camera, w, h, mode);
  if (lastFrame) frameEma = frameEma === null ? now - lastFrame : 0.9 * frameEma + 0.1 * (now - lastFrame);
  lastFrame = now;
  document.getElementById('fps').textContent = frameEma ? (1000 / frameEma).toFixed(1) + ' fps, ' + frameEma.toFixed(1) + ' ms' : '';
  document.getElementById('fov').value = state.camera.fov;
  document.getElementById('fov-value').textContent = state.camera.fov.toFixed(1);
  if (now - lastContributors > 500) {
    lastContributors = now;
    state.contributors = contributors(state.camera);
    document.getElementById('contributors').textContent = state.contributors.map((c) => (100 * c.share).toFixed(0) + '%  ' + c.photo).join('\n');
  }
  if (now - lastUrl > 200) { lastUrl = now; history.replaceState(null, '', '#' + fragmentOf(state.camera) + extraFragment()); }
  const error = gl.getError();
  if (error !== gl.NO_ERROR) reportError('WebGL error 0x' + error.toString(16));
  writeReport();
  if (flying) schedule();
}

let extras = '';
function extraFragment() { return extras; }
function applyFragment() {
  const params = parseFragment();
  let cam = photoCamera(0);
  if (params.pos) cam.center = sub(numbers(params.pos, 3, 'pos'), origin);
  if (params.q) cam.R = quatToR(...numbers(params.q, 4, 'q'));
  if (params.fov) cam.fov = numbers(params.fov, 1, 'fov')[0];
  if (params.mode) mode = Math.max(0, Math.min(2, +params.mode));
  if (params.hole) hole = [...numbers(params.hole, 3, 'hole').map((v) => v / 255), 1];
  if (params.size) {  // a fixed canvas size in CSS pixels, e.g. a photo's, for comparisons
    const [w, h] = params.size.split('x').map(Number);
    if (!(w > 0 && h > 0)) throw new Error('URL fragment: size needs WxH');
    canvas.style.width = w + 'px';
    canvas.style.height = h + 'px';
  }
  if (params.ui === '0') document.getElementById('panel').classList.add('hidden');
  extras = ['mode', 'hole', 'ui', 'size'].filter((k) => params[k] !== undefined).map((k) => '&' + k + '=' + params[k]).join('');
  setCamera(cam);
  setTargetAhead();
  return params;
}

// A scripted orbit of `frames` frames (a quarter turn about the target, through the mouse
// handler's orbit and the interactive frame function), each finished (readPixels) before the
// next, timed by performance.now: the time per frame without waiting for the display. Then the
// keys N (snap to the nearest photo) and R (reset) as a user presses them. It runs before the
// page's load event, so headless --dump-dom reports it (headless Chromium gives no animation
// frames).
function bench(frames) {
  const pixel = new Uint8Array(4), times = [];
  const step = 0.25 * 2 * Math.PI / 0.005 / frames;  // orbit() turns 0.005 rad per pixel
  for (let i = 0; i < frames; ++i) {
    const t0 = performance.now();
    orbit(step, 0);
    frame(t0);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
    times.push(performance.now() - t0);
  }
  times.sort((a, b) => a - b);
  state.bench = { frames, median_ms: +times[frames >> 1].toFixed(2), mean_ms: +(times.reduce((a, b) => a + b, 0) / frames).toFixed(2),
                  width: canvas.width, height: canvas.height };
  window.dispatchEvent(new KeyboardEvent('keydown', { key: 'n' }));
  frame(performance.now());
  state.bench.snapped = document.getElementById('photo-name').textContent;
  window.dispatchEvent(new KeyboardEvent('keydown', { key: 'r' }));
  frame(performance.now());
}

async function main() {
  if (!gl) throw new Error('this browser has no WebGL2');
  scene = load('scene.json', 'json');
  const proxy = load('proxy.bin', 'arraybuffer');
  const [vertex, depthFragment, blendFragment] = ['mesh.vert.glsl', 'depth.frag.glsl', 'blend.frag.glsl'].map((f) => load(f, 'text'));
  origin = scene.origin;
  const [colors, feathers] = await Promise.all([
    Promise.all(scene.photos.map((p) => loadImage(p.color))), Promise.all(scene.photos.map((p) => loadImage(p.feather)))]);
  const photos = scene.photos.length, blockLimit = Math.floor(gl.getParameter(gl.MAX_UNIFORM_BLOCK_SIZE) / 80);
  if (photos > blockLimit) throw new Error(photos + ' photos: this GPU\'s uniform blocks hold the cameras of ' + blockLimit + '; export fewer');
  const blendSource = blendFragment.replace('#version 300 es\n', '#version 300 es\n#define kMaxPhotos ' + photos + '\n');
  programs = { depth: compile(vertex, depthFragment), blend: compile(vertex, blendSource) };
  geometry = buildGeometry(proxy);
  textures = buildTextures(colors, feathers);
  // Up: the photos' mean "up" (-y in COLMAP's camera frame).
  up = normalize(scene.photos.reduce((sum, p) => add(sum, scale(row(p.cam_from_local_rotation, 1), -1)), [0, 0, 0]));
  const params = applyFragment();
  initialCamera = state.camera;
  installControls();
  state.ready = true;
  // The first frame at once (not on an animation frame) so that a headless screenshot has it.
  const dpr = window.devicePixelRatio || 1;
  canvas.width = Math.max(1, Math.round(canvas.clientWidth * dpr));
  canvas.height = Math.max(1, Math.round(canvas.clientHeight * dpr));
  render(state.camera, canvas.width, canvas.height, mode);
  state.contributors = contributors(state.camera);
  render(state.camera, canvas.width, canvas.height, mode);
  const error = gl.getError();
  if (error !== gl.NO_ERROR) reportError('WebGL error 0x' + error.toString(16));
  dirty = false;
  history.replaceState(null, '', '#' + fragmentOf(state.camera) + extraFragment());
  if (params.bench) bench(Math.max(1, +params.bench));
  if (!errors.length) document.title = 'vdtm ready';
  writeReport();
}
main().catch((e) => reportError(e.message || e));
