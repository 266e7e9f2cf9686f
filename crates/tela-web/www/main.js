// The page: DOM, controls, the live panel and `window.tela`; the engine
// (solver, metrics, renderer) is tela-web's `Page`, in WebAssembly.
//
// URL: ?scene=NAME (a preset, or a .toml file next to the page) &frames=N (run N
// frames, then set document.title to `tela: done` or `tela: error: ...`)
// &path=auto|per-stage|fused (the GPU kernels) &response=NAME (every collider)
// &integrator=NAME|scene (default xpbd; `scene` keeps the scene's own).
import init, { Page, presets, integrators } from './tela_web.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const PLOT_SECONDS = 10;
// The page is interactive: XPBD steps a 1/60 s frame in a few substeps, where
// the paper's RK4 needs hundreds of steps for the same simulated time.
const DEFAULT_INTEGRATOR = 'xpbd';

const NO_WEBGPU = `<h2>This page needs WebGPU, and this browser does not offer it.</h2>
<p>WebGPU is in Chrome and Edge 113 or later on Windows, macOS and ChromeOS, and on Android 12 or later;
in Safari 26 (macOS Tahoe, iOS 26); in Firefox 141 or later on Windows (elsewhere Firefox Nightly with
<code>dom.webgpu.enabled</code> in <code>about:config</code>).</p>
<p>On Linux, start Chrome or Chromium with <code>--enable-unsafe-webgpu --enable-features=Vulkan</code>
(or enable <code>chrome://flags/#enable-unsafe-webgpu</code>); without a GPU, add
<code>--use-vulkan=swiftshader --use-angle=swiftshader</code> to run it on the CPU.</p>`;

let page = null;
let info = null;
let adapterText = '';
let last = null; // the last frame's metrics
let paused = params.has('frames');
let stepping = false; // a frame of the animation is being stepped
let dirty = true; // the picture is out of date (on SwiftShader a picture costs as much as a frame)
let queue = Promise.resolve(); // one engine operation at a time
const rate = []; // [wall ms, frame] of recent frames
const history = []; // [wall ms, point depth, face depth]

function enqueue(fn) {
  const p = queue.then(fn);
  queue = p.catch(() => {});
  return p;
}

function fmt(x, digits = 3) {
  return Number.isFinite(x) ? x.toExponential(digits) : String(x);
}

function rates() {
  if (rate.length < 2) return { fps: 0, steps_per_s: 0 };
  const [t0, f0] = rate[0];
  const [t1, f1] = rate[rate.length - 1];
  const fps = t1 > t0 ? ((f1 - f0) * 1000) / (t1 - t0) : 0;
  return { fps, steps_per_s: fps * (info ? info.substeps : 0) };
}

function stats() {
  const m = last || {};
  const r = rates();
  return {
    frame: m.frame ?? 0,
    fps: r.fps,
    steps_per_s: r.steps_per_s,
    max_point_depth_m: m.max_point_depth_m ?? 0,
    max_face_depth_m: m.max_face_depth_m ?? 0,
    points_inside: m.points_inside ?? 0,
    kinetic_j: m.kinetic_j ?? 0,
    potential_j: m.potential_j ?? 0,
    time_s: m.time_s ?? 0,
    colliders: m.colliders ?? [],
    backend: info ? `${info.backend} (${info.kernel_path}, WebGPU)` : '',
    adapter: adapterText || (info ? info.adapter : ''),
    scene: info ? info.scene : '',
    integrator: info ? info.integrator : '',
  };
}

// One frame: the engine steps it and reads the GPU's metrics.
async function stepFrames(n) {
  last = await page.step(n);
  dirty = true;
  const now = performance.now();
  rate.push([now, last.frame]);
  while (rate.length > 2 && now - rate[0][0] > 2000) rate.shift();
  history.push([now, last.max_point_depth_m, last.max_face_depth_m]);
  while (history.length && now - history[0][0] > PLOT_SECONDS * 1000) history.shift();
}

function restarted() {
  dirty = true;
  rate.length = 0;
  history.length = 0;
  info = page.info();
  showControls();
  return enqueue(() => page.step(0).then((m) => { last = m; }));
}

function showControls() {
  $('integrator').value = info.integrator;
  const t = $('colliders');
  t.replaceChildren();
  info.colliders.forEach((c, k) => {
    const row = t.insertRow();
    row.insertCell().textContent = `${c.name} (${c.kind})`;
    const sel = document.createElement('select');
    for (const r of c.responses) sel.add(new Option(r, r, false, r === c.response));
    sel.onchange = () => act(() => page.setResponse(k, sel.value));
    row.insertCell().append(sel);
  });
  if (!info.colliders.length) t.insertRow().insertCell().textContent = 'no colliders';
  $('device').textContent = `${info.points} points (${info.nx} x ${info.ny}), ${info.substeps} steps of ${info.dt_s} s a frame, ${info.integrator}; GPU: ${stats().adapter}, ${info.kernel_path} kernels`;
}

function showError(e) {
  const box = $('error');
  box.hidden = e == null;
  box.textContent = e == null ? '' : String(e.message ?? e);
}

function act(fn) {
  try {
    fn();
    showError(null);
  } catch (e) {
    showError(e);
  }
}

function updatePanel() {
  const s = stats();
  $('s-frame').textContent = `${s.frame} (t = ${s.time_s.toFixed(3)} s)`;
  $('s-fps').textContent = s.fps.toFixed(1);
  $('s-steps').textContent = s.steps_per_s.toFixed(0);
  $('s-point').textContent = fmt(s.max_point_depth_m);
  $('s-face').textContent = fmt(s.max_face_depth_m);
  $('s-inside').textContent = String(s.points_inside);
  $('s-kinetic').textContent = `${fmt(s.kinetic_j)} J`;
  $('s-potential').textContent = `${fmt(s.potential_j)} J`;
  drawPlot();
}

function drawPlot() {
  const c = $('plot');
  const g = c.getContext('2d');
  g.clearRect(0, 0, c.width, c.height);
  const top = Math.max(1e-6, ...history.map((h) => Math.max(h[1], h[2])));
  const now = performance.now();
  const x = (t) => c.width * (1 - (now - t) / (PLOT_SECONDS * 1000));
  const y = (d) => c.height - 14 - (c.height - 20) * (d / top);
  for (const [k, colour] of [[1, '#f94'], [2, '#6af']]) {
    g.strokeStyle = colour;
    g.beginPath();
    history.forEach((h, i) => (i ? g.lineTo(x(h[0]), y(h[k])) : g.moveTo(x(h[0]), y(h[k]))));
    g.stroke();
  }
  g.fillStyle = '#aaa';
  g.font = '11px sans-serif';
  g.fillText(`max ${top.toExponential(2)} m`, 4, 11);
  g.fillText('0', 4, c.height - 3);
}

async function sceneText(name) {
  const preset = presets().find(([n]) => n === name);
  if (preset) return preset[1];
  if (name.endsWith('.toml')) {
    const r = await fetch(name);
    if (!r.ok) throw new Error(`cannot fetch scene file ${name}: HTTP ${r.status}`);
    return r.text();
  }
  throw new Error(`no preset named \`${name}\`\n  fix: use one of ${presets().map(([n]) => n).join(', ')}, or a .toml file next to the page`);
}

// Loads scene text; with `integrator` (a name, not 'scene') it runs with that integrator.
async function loadScene(text, integrator) {
  await enqueue(() => page.loadScene(text));
  await useIntegrator(integrator);
  await restarted();
}

async function useIntegrator(name) {
  if (name && name !== 'scene' && name !== page.info().integrator) await enqueue(() => page.setIntegrator(name));
}

async function run(frames) {
  for (let i = 0; i < frames; i++) await enqueue(() => stepFrames(1));
  updatePanel();
  return stats();
}

function setResponse(name) {
  page.setResponse(-1, name);
  info = page.info();
  showControls();
}

async function positions() {
  return enqueue(() => page.positions());
}

// Animation: unless paused, one simulation frame per picture (the paper's frame).
function animate() {
  if (!paused && !stepping) {
    stepping = true;
    enqueue(() => stepFrames(1))
      .catch((e) => {
        paused = true;
        showError(e);
        $('pause').textContent = 'run';
      })
      .finally(() => (stepping = false));
  }
  if (dirty) {
    dirty = false;
    try {
      page.draw();
    } catch (e) {
      showError(e);
    }
    updatePanel();
  }
  requestAnimationFrame(animate);
}

function wire() {
  for (const [name] of presets()) $('preset').add(new Option(name, name));
  for (const name of integrators()) $('integrator').add(new Option(name, name));
  // A preset keeps the integrator the picker shows; a file runs with its own.
  $('preset').onchange = () =>
    sceneText($('preset').value)
      .then((text) => loadScene(text, $('integrator').value))
      .then(() => showError(null), showError);
  $('file').onchange = async () => {
    const f = $('file').files[0];
    if (f) await loadScene(await f.text()).then(() => showError(null), showError);
  };
  $('integrator').onchange = () =>
    enqueue(() => page.setIntegrator($('integrator').value)).then(restarted).then(() => showError(null), showError);
  $('pause').onclick = () => {
    paused = !paused;
    $('pause').textContent = paused ? 'run' : 'pause';
  };
  $('step').onclick = () => {
    paused = true;
    $('pause').textContent = 'run';
    enqueue(() => stepFrames(1)).catch(showError);
  };
  $('reset').onclick = () => enqueue(() => page.reset()).then(restarted).then(() => showError(null), showError);
  $('view-reset').onclick = () => {
    page.resetView();
    dirty = true;
  };
  const canvas = $('canvas');
  const px = (e) => {
    const r = canvas.getBoundingClientRect();
    return [((e.clientX - r.left) * canvas.width) / r.width, ((e.clientY - r.top) * canvas.height) / r.height];
  };
  canvas.onpointerdown = (e) => {
    if (e.button !== 0) return;
    canvas.setPointerCapture(e.pointerId);
    page.pointerDown(...px(e));
  };
  canvas.onpointermove = (e) => {
    if (e.buttons) {
      page.pointerMove(...px(e));
      dirty = true;
    }
  };
  canvas.onpointerup = () => page.pointerUp();
  canvas.onwheel = (e) => {
    e.preventDefault();
    page.zoom(-e.deltaY / 100);
    dirty = true;
  };
  new ResizeObserver(() => {
    const r = canvas.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    const [w, h] = [Math.round(r.width * dpr), Math.round(r.height * dpr)];
    if (w > 0 && h > 0 && (w !== canvas.width || h !== canvas.height)) {
      canvas.width = w;
      canvas.height = h;
      page.resize(w, h);
      dirty = true;
    }
  }).observe(canvas);
  $('pause').textContent = paused ? 'run' : 'pause';
}

async function start() {
  if (!navigator.gpu) throw new Error('WebGPU is missing: navigator.gpu is undefined');
  const adapter = await navigator.gpu.requestAdapter();
  if (!adapter) throw new Error('WebGPU is missing: navigator.gpu.requestAdapter() gave no adapter');
  const a = adapter.info || {};
  adapterText = [a.vendor, a.architecture, a.device, a.description].filter(Boolean).join(' ');
  await init();
  const name = params.get('scene') || 'paper-moving';
  const text = await sceneText(name);
  page = await Page.create($('canvas'), text, params.get('path') || 'auto');
  await useIntegrator(params.get('integrator') || DEFAULT_INTEGRATOR);
  if (params.get('response')) page.setResponse(-1, params.get('response'));
  $('preset').value = presets().some(([n]) => n === name) ? name : '';
  await restarted();
}

const ready = (async () => {
  try {
    await start();
  } catch (e) {
    const message = String(e.message ?? e);
    if (message.startsWith('WebGPU is missing')) {
      $('nogpu').innerHTML = NO_WEBGPU + `<p><small>${message}</small></p>`;
      $('nogpu').hidden = false;
    }
    showError(e);
    document.title = `tela: error: ${message}`;
    throw e;
  }
  wire();
  requestAnimationFrame(animate);
})();

// The contract for tests; info() adds the scene, the device and the colliders.
window.tela = { ready, stats, loadScene, setResponse, run, positions, info: () => page.info() };

ready.then(async () => {
  if (!params.has('frames')) return;
  try {
    await run(Number(params.get('frames')));
    document.title = 'tela: done';
  } catch (e) {
    document.title = `tela: error: ${e.message ?? e}`;
  }
}, () => {});
