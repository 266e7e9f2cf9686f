// The page in headless Chromium (WebGPU on SwiftShader, a CPU Vulkan device):
// it must run a scene with contact, report it through window.tela, agree with
// the native GPU solver (with the scene's integrator, and with XPBD, the page's
// default), reject a bad scene by its key, and draw the cloth.
// It fails, never skips, when the browser or the adapter is missing.
//
//   node crates/tela-web/tests/page.test.js      (after bash scripts/web.sh; run by scripts/web.sh test)
//
// Environment: TELA_CHROMIUM (default /usr/lib/chromium/chromium), TELA_BIN
// (default target/release/tela), TELA_WEB_OUT (where the screenshot and
// figures go, default target/web-test), TELA_WEB_BENCH=1 to also print the
// page's rates on the full paper-moving preset.
'use strict';
const assert = require('assert');
const fs = require('fs');
const os = require('os');
const path = require('path');
const { execFileSync } = require('child_process');
const { chromium } = require('playwright-core');
const { serve } = require('./serve.js');

const root = path.resolve(__dirname, '../../..');
const web = path.join(root, 'target/web');
const browserPath = process.env.TELA_CHROMIUM || '/usr/lib/chromium/chromium';
const telaBin = process.env.TELA_BIN || path.join(root, 'target/release/tela');
const out = path.resolve(root, process.env.TELA_WEB_OUT || 'target/web-test');
const SCENE = 'paper-moving-contact';
const FRAMES = 16;
// XPBD frames of 1/60 s (20 substeps each) for the default-integrator check.
const XPBD_FRAMES = 6;
// backends_agree's TOL_M: about 3 f32 ulps at 1 m; both sides are f32 GPU
// solvers of the same kernels (here SwiftShader against lavapipe).
const TOL_M = 2e-7;

const FLAGS = [
  '--headless=new',
  '--enable-unsafe-webgpu',
  '--enable-features=Vulkan',
  '--use-vulkan=swiftshader',
  '--use-angle=swiftshader',
  '--no-sandbox',
  '--window-size=1280,800',
];

// The headless image test's colour classes (crates/tela-render/tests/common), by hue.
function classify(r, g, b) {
  [r, g, b] = [r / 255, g / 255, b / 255];
  const max = Math.max(r, g, b);
  const min = Math.min(r, g, b);
  const sat = max > 0 ? (max - min) / max : 0;
  if (sat < 0.3 || max < 0.08) return 'other';
  const d = max - min;
  let h;
  if (max === r) h = 60 * ((((g - b) / d) % 6) + 6) % 360;
  else if (max === g) h = 60 * ((b - r) / d + 2);
  else h = 60 * ((r - g) / d + 4);
  if (h >= 5 && h < 50) return 'front';
  if (h >= 195 && h < 240) return 'back';
  if (h >= 110 && h < 170) return 'sphere';
  return 'other';
}

/// The native GPU solver's positions after `frames` frames (final.obj, 1e-9 m), `extra` flags added.
function nativePositions(scenePath, frames, extra = []) {
  if (!fs.existsSync(telaBin)) throw new Error(`${telaBin} is missing\n  fix: cargo build --release -p tela-cli`);
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'tela-web-native-'));
  execFileSync(telaBin, ['run', scenePath, '--backend', 'gpu', '--frames', String(frames), '--out', dir, ...extra], {
    stdio: ['ignore', 'ignore', 'inherit'],
  });
  const obj = fs.readFileSync(path.join(dir, 'final.obj'), 'utf8');
  fs.rmSync(dir, { recursive: true, force: true });
  return obj.split('\n').filter((l) => l.startsWith('v ')).map((l) => l.split(/\s+/).slice(1, 4).map(Number));
}

async function main() {
  if (!fs.existsSync(path.join(web, 'index.html'))) throw new Error(`${web}/index.html is missing\n  fix: bash scripts/web.sh`);
  if (!fs.existsSync(browserPath)) throw new Error(`no Chromium at ${browserPath}\n  fix: apt-get install chromium (scripts/setup.sh does)`);
  fs.mkdirSync(out, { recursive: true });
  const scenePath = path.join(__dirname, 'scenes', `${SCENE}.toml`);
  const native = nativePositions(scenePath, FRAMES);
  const nativeXpbd = nativePositions(scenePath, XPBD_FRAMES, ['--integrator', 'xpbd']);

  const { server, url } = await serve({ '/': web, '/test-scenes/': path.join(__dirname, 'scenes') });
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'tela-chromium-'));
  const browser = await chromium.launchPersistentContext(profile, {
    executablePath: browserPath,
    headless: false, // --headless=new is in FLAGS; playwright's own headless flag is the old mode
    ignoreDefaultArgs: ['--headless'],
    args: FLAGS,
    viewport: { width: 1280, height: 800 },
  });
  const failures = [];
  try {
    const page = await browser.newPage();
    const console_ = [];
    page.on('console', (m) => console_.push(`${m.type()}: ${m.text()}`));
    page.on('pageerror', (e) => console_.push(`pageerror: ${e.message}`));
    const started = Date.now();
    const open = async (query) => {
      await page.goto(`${url}?${query}`);
      await page.waitForFunction(() => document.title.startsWith('tela: '), null, { timeout: 240000 }).catch(() => {});
      const title = await page.title();
      if (title !== 'tela: done') {
        throw new Error(`the page's title is \`${title}\`, not \`tela: done\`\n  console:\n    ${console_.join('\n    ')}`);
      }
    };
    const distance = (flat, ref) => {
      let d = 0;
      ref.forEach((q, i) => {
        const dist = Math.hypot(flat[3 * i] - Math.fround(q[0]), flat[3 * i + 1] - Math.fround(q[1]), flat[3 * i + 2] - Math.fround(q[2]));
        d = Math.max(d, Number.isNaN(dist) ? Infinity : dist);
      });
      return d;
    };
    const readPositions = async () => Array.from(await page.evaluate(async () => Array.from(await window.tela.positions())));
    await open(`scene=test-scenes/${SCENE}.toml&frames=${FRAMES}&path=per-stage&integrator=scene`);
    const wall_s = (Date.now() - started) / 1000;
    const stats = await page.evaluate(() => window.tela.stats());
    console.log(`web: ${SCENE}, ${FRAMES} frames in ${wall_s.toFixed(1)} s (load included) on ${stats.adapter}; ${stats.backend}`);
    const check = (ok, what) => {
      if (!ok) failures.push(what);
      console.log(`  ${ok ? 'ok  ' : 'FAIL'} ${what}`);
    };
    check(stats.frame === FRAMES, `stats().frame is ${stats.frame}, ran ${FRAMES}`);
    check(stats.max_point_depth_m === 0, `max_point_depth_m is ${stats.max_point_depth_m} with ray-sphere (0 wanted)`);
    check(/swiftshader/i.test(stats.adapter), `the adapter is SwiftShader (\`${stats.adapter}\`)`);

    check(stats.integrator === 'rk4', `integrator=scene keeps the scene's integrator (rk4): ${stats.integrator}`);
    const flat = await readPositions();
    check(flat.length === 3 * native.length, `positions() holds ${flat.length / 3} points, the native run ${native.length}`);
    const d = distance(flat, native);
    check(d < TOL_M, `positions() are ${d.toExponential(3)} m from the native GPU solver's (tolerance ${TOL_M} m)`);

    // Contact happened: some point within 1 mm of the sphere's collision surface (r + o).
    const c = await page.evaluate(() => window.tela.info());
    const sphere = c && c.colliders.find((k) => k.kind === 'sphere');
    check(sphere != null, 'the page lists the scene\'s sphere');
    if (sphere) {
      let gap = Infinity;
      for (let i = 0; i < flat.length; i += 3) {
        const r = Math.hypot(flat[i] - sphere.position_m[0], flat[i + 1] - sphere.position_m[1], flat[i + 2] - sphere.position_m[2]);
        gap = Math.min(gap, r - sphere.radius_m - sphere.offset_m);
      }
      check(gap < 1e-3, `the cloth came within ${gap.toExponential(2)} m of the collision surface (contact: under 1 mm)`);
    }

    const rejected = await page.evaluate(() =>
      window.tela.loadScene('[solver]\ndt_s = -1.0\n').then(() => 'accepted', (e) => String(e.message ?? e)));
    check(rejected.includes('solver.dt_s') && rejected.includes('fix:'), `loadScene rejects dt_s = -1 naming the key and the fix: ${JSON.stringify(rejected)}`);

    // The picture: the cloth's front (orange) and the sphere (green), as the headless image test classifies them.
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    const shotPath = path.join(out, 'screenshot.png');
    const png = await page.locator('#canvas').screenshot({ path: shotPath });
    await page.screenshot({ path: path.join(out, 'page.png') }); // the whole page, panel included, for the docs
    const counts = await classifyPng(browser, png);
    const share = (k) => (counts[k] || 0) / counts.total;
    check(share('front') > 0.01, `the cloth's front covers ${(100 * share('front')).toFixed(1)}% of the canvas (screenshot ${path.relative(root, shotPath)})`);
    check(share('sphere') > 0.002 || share('back') > 0.01, `a sphere or the cloth's back shows (${(100 * share('sphere')).toFixed(2)}%, ${(100 * share('back')).toFixed(2)}%)`);

    // The page's default integrator is XPBD: the same scene without `integrator=` runs it, as the native solver does.
    await open(`scene=test-scenes/${SCENE}.toml&frames=${XPBD_FRAMES}&path=per-stage`);
    const xs = await page.evaluate(() => window.tela.stats());
    check(xs.integrator === 'xpbd', `the page defaults to xpbd: ${xs.integrator}`);
    check(xs.frame === XPBD_FRAMES, `xpbd: stats().frame is ${xs.frame}, ran ${XPBD_FRAMES}`);
    const dx = distance(await readPositions(), nativeXpbd);
    check(dx < TOL_M, `xpbd: positions() are ${dx.toExponential(3)} m from the native GPU solver's (tolerance ${TOL_M} m)`);

    if (process.env.TELA_WEB_BENCH) await bench(page, url);
    fs.writeFileSync(path.join(out, 'stats.json'), JSON.stringify({ wall_s, stats, distance_m: d, xpbd_distance_m: dx }, null, 1));
  } finally {
    await browser.close();
    server.close();
    fs.rmSync(profile, { recursive: true, force: true });
  }
  if (failures.length) throw new Error(`${failures.length} check(s) failed:\n  ${failures.join('\n  ')}`);
  console.log('web: all checks passed');
}

/// Pixel classes of a PNG, decoded by the browser.
async function classifyPng(browser, png) {
  const p = await browser.newPage();
  const pixels = await p.evaluate(async (b64) => {
    const img = new Image();
    img.src = `data:image/png;base64,${b64}`;
    await img.decode();
    const c = document.createElement('canvas');
    [c.width, c.height] = [img.width, img.height];
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    return Array.from(g.getImageData(0, 0, c.width, c.height).data);
  }, png.toString('base64'));
  await p.close();
  const counts = { total: pixels.length / 4 };
  for (let i = 0; i < pixels.length; i += 4) {
    const k = classify(pixels[i], pixels[i + 1], pixels[i + 2]);
    counts[k] = (counts[k] || 0) + 1;
  }
  return counts;
}

/// The page's own rates on the full paper-moving preset (400 steps a frame), printed, not asserted.
async function bench(page, url) {
  for (const kernels of ['per-stage', 'fused']) {
    await page.goto(`${url}?scene=paper-moving&frames=4&path=${kernels}`);
    await page.waitForFunction(() => document.title.startsWith('tela: '), null, { timeout: 300000 });
    const s = await page.evaluate(() => window.tela.stats());
    console.log(`bench: paper-moving [${kernels}] ${await page.title()}: frame ${s.frame}, ${s.fps.toFixed(2)} frames/s, ${s.steps_per_s.toFixed(0)} steps/s on ${s.adapter}`);
  }
}

main().catch((e) => {
  console.error(`web test failed: ${e.message}`);
  process.exit(1);
});
