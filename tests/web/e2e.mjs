// End-to-end test of the web client in a real browser against a real `bodhi serve`.
//   node tests/web/e2e.mjs [path/to/bodhi]        (or BODHI_BIN=...)
// Needs Debian's chromium (/usr/bin/chromium, or CHROMIUM=...) and web-client's npm packages
// (playwright-core); builds web-client/dist first if it is missing. Writes docs/images/client.png
// (BODHI_SCREENSHOT=path to write elsewhere, =0 for none). Prints one line per check and a summary.
import { spawn, execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readdirSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const webDir = join(root, 'web-client');
const dist = join(webDir, 'dist');
const bodhi = process.argv[2] ?? process.env.BODHI_BIN ?? join(root, 'build/app/bodhi');
const chromium = process.env.CHROMIUM ?? '/usr/bin/chromium';
const shotPath = process.env.BODHI_SCREENSHOT ?? join(root, 'docs/images/client.png');
// Screenshots of the states checked, kept as test artefacts.
const artefacts = process.env.BODHI_E2E_ARTEFACTS ?? join(root, 'build/web-e2e');
const TOTAL_MS = Number(process.env.BODHI_E2E_TIMEOUT_MS ?? 150000);
const t0 = Date.now();
const results = [];
let server = null;
const spawned = new Set(); // every server started, killed on every way out (one that never
                           // printed its port included)
let browser = null;
let userDir = null;

const log = (...a) => console.log(`[${((Date.now() - t0) / 1000).toFixed(1)}s]`, ...a);
function check(name, ok, detail = '') {
  results.push({ name, ok, detail });
  log(`${ok ? 'PASS' : 'FAIL'} ${name}${detail ? ` — ${detail}` : ''}`);
  if (!ok) throw new Error(`check failed: ${name}`);
}

function killServer() {
  for (const p of spawned) {
    if (p.exitCode === null && p.signalCode === null) {
      try { p.kill('SIGKILL'); } catch { /* gone */ }
    }
  }
}
function cleanup() {
  killServer();
  if (userDir) try { rmSync(userDir, { recursive: true, force: true }); } catch { /* ignore */ }
}
process.on('exit', cleanup);
for (const sig of ['SIGINT', 'SIGTERM', 'SIGHUP']) process.on(sig, () => { cleanup(); process.exit(1); });

/** Starts `bodhi serve` on an ephemeral (or given) port; resolves with {proc, port}. */
function startServer(port = 0, extra = [], timeoutMs = 30000) {
  return new Promise((resolveP, reject) => {
    const proc = spawn(bodhi, ['serve', '--port', String(port), '--web-root', dist, '--session-idle', '30', ...extra],
      { stdio: ['ignore', 'pipe', 'pipe'] });
    spawned.add(proc);
    let out = '';
    const timer = setTimeout(() => reject(new Error(`server did not start in ${timeoutMs / 1000} s:\n${out}`)), timeoutMs);
    const onData = (d) => {
      out += d;
      const m = out.match(/listening on http:\/\/[^:]+:(\d+)/);
      if (m) { clearTimeout(timer); resolveP({ proc, port: Number(m[1]) }); }
    };
    proc.stdout.on('data', onData);
    proc.stderr.on('data', onData);
    proc.on('exit', (code) => { clearTimeout(timer); reject(new Error(`server exited (${code}):\n${out}`)); });
    proc.on('error', (e) => { clearTimeout(timer); reject(e); });
  });
}

async function waitFor(page, fn, arg, timeout, what) {
  try {
    await page.waitForFunction(fn, arg, { timeout, polling: 50 });
    return true;
  } catch {
    log(`timed out (${timeout} ms) waiting for ${what}`);
    return false;
  }
}

/** True when two DOMRect-likes share any area. */
const overlaps = (a, b) => a.x < b.x + b.width && b.x < a.x + a.width && a.y < b.y + b.height && b.y < a.y + a.height;
/** Rects of the stats overlay and of every visible image (the view or the grid cells). */
const statsAndViews = (page) => page.evaluate(() => {
  const box = (e) => { const r = e.getBoundingClientRect(); return { x: r.x, y: r.y, width: r.width, height: r.height }; };
  const shown = (e) => getComputedStyle(e).display !== 'none' && e.getBoundingClientRect().width > 0;
  const views = [document.querySelector('#canvas'), ...document.querySelectorAll('#grid:not([hidden]) figure')].filter(shown);
  return { stats: box(document.querySelector('#stats')), views: views.map(box) };
});

/** A 48×27 RGB thumbnail of a canvas (the single view, or one grid cell). */
const thumb = (page, sel) => page.evaluate((s) => {
  const c = document.querySelector(s);
  const t = document.createElement('canvas');
  t.width = 48; t.height = 27;
  const g = t.getContext('2d');
  g.drawImage(c, 0, 0, 48, 27);
  return Array.from(g.getImageData(0, 0, 48, 27).data).filter((_, i) => i % 4 !== 3);
}, sel);
const meanAbsDiff = (a, b) => a.reduce((s, v, i) => s + Math.abs(v - b[i]), 0) / a.length;
const greyness = (a) => { // mean |r-g| + |g-b| over pixels
  let s = 0;
  for (let i = 0; i < a.length; i += 3) s += Math.abs(a[i] - a[i + 1]) + Math.abs(a[i + 1] - a[i + 2]);
  return s / (a.length / 3);
};
const spread = (a) => Math.max(...a) - Math.min(...a);

async function main() {
  if (!existsSync(bodhi)) throw new Error(`no bodhi binary at ${bodhi} (pass it as the first argument or BODHI_BIN)`);
  if (!existsSync(chromium)) throw new Error(`no chromium at ${chromium} (apt-get install chromium)`);
  if (!existsSync(join(webDir, 'node_modules/playwright-core'))) {
    log('web-client: npm ci');
    execFileSync('npm', ['ci', '--no-audit', '--no-fund'], { cwd: webDir, stdio: 'inherit' });
  }
  const mtime = (p) => (existsSync(p) ? statSync(p).mtimeMs : 0);
  const built = Math.min(mtime(join(dist, 'index.html')), mtime(join(dist, 'app.js')));
  const sources = [join(webDir, 'index.html'), join(webDir, 'build.mjs'), join(webDir, 'package-lock.json'),
    ...readdirSync(join(webDir, 'src')).map((f) => join(webDir, 'src', f))];
  if (!built || sources.some((p) => mtime(p) > built)) {
    log('web-client: dist missing or older than its sources: npm run build');
    execFileSync('npm', ['run', 'build'], { cwd: webDir, stdio: 'inherit' });
  }
  const { chromium: pw } = createRequire(join(webDir, 'package.json'))('playwright-core');

  userDir = mkdtempSync(join(tmpdir(), 'bodhi-e2e-'));
  let port;
  ({ proc: server, port } = await startServer());
  log(`bodhi serve on port ${port} (pid ${server.pid})`);
  // The token server starts now and is used at the end, so its start-up overlaps the checks.
  const goodToken = 'e2e-good-token-0123456789';
  writeFileSync(join(userDir, 'tokens'), `${goodToken}\n`);
  const tokenServerUp = startServer(0, ['--token-file', join(userDir, 'tokens')], 90000)
    .then((r) => r.port);
  tokenServerUp.catch(() => {}); // awaited (and reported) by its check
  // A fresh profile every run (playwright wants it as launchPersistentContext's argument).
  browser = await pw.launchPersistentContext(userDir, {
    executablePath: chromium,
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
    viewport: { width: 1280, height: 720 },
    deviceScaleFactor: 1,
  });
  // Records whether "rendering…" was on screen before the first frame (it may be brief).
  await browser.addInitScript(() => {
    window.__e2e = { pendingBeforeFirst: false };
    const poll = setInterval(() => {
      const el = document.getElementById('pending');
      if (!el || !window.bodhi) return;
      if (window.bodhi.drawn.count > 0) { clearInterval(poll); return; }
      const spin = el.querySelector('.spinner');
      if (!el.hidden && /rendering/i.test(el.textContent) && el.getBoundingClientRect().height > 0
        && spin && getComputedStyle(spin).animationName === 'spin') window.__e2e.pendingBeforeFirst = true;
    }, 20);
  });
  const page = browser.pages()[0] ?? await browser.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  let metricsPolls = 0;
  page.on('request', (r) => { if (new URL(r.url()).pathname === '/metrics') metricsPolls++; });
  // Every text message the page sends on its stream, parsed (the cut check reads their types).
  const wsSent = [];
  page.on('websocket', (ws) => ws.on('framesent', ({ payload }) => {
    if (typeof payload === 'string') try { wsSent.push(JSON.parse(payload)); } catch { /* not JSON */ }
  }));

  // Small images and a small shadow map: llvmpipe renders on the CPU. Still refinement off until
  // its own check (a refined frame would replace the frames the checks before it look at).
  const patch = encodeURIComponent(JSON.stringify({ quality: { shadow_map_size: 512, ssao_samples: 8 } }));
  // JPEG frames here (?video=0): several checks read the JPEG bytes on screen; videoChecks()
  // looks at the H.264 stream the client asks for by default.
  const url = `http://127.0.0.1:${port}/?max=320&stats=1&refine=0&video=0&patch=${patch}`;
  let t = Date.now();
  await page.goto(url, { waitUntil: 'load' });
  check('page loads', (await page.title()).includes('Bodhi'), `${Date.now() - t} ms`);

  const firstOk = await waitFor(page, () => window.bodhi?.drawn.count >= 1, null, 20000, 'a first frame');
  const firstMs = Date.now() - t;
  check('first frame shown', firstOk, `${firstMs} ms after navigation`);
  check('"rendering…" (with a spinner) shows before the first frame', await page.evaluate(() => window.__e2e.pendingBeforeFirst));
  // The first frame is a small one; the full size (longer side 320: ?max=320) follows by itself.
  const fullOk = await waitFor(page, () => Math.max(window.bodhi.drawn.width, window.bodhi.drawn.height) === 320, null, 15000, 'the full-size frame');
  const firstSize = await page.evaluate(() => window.bodhi.drawn.firstSize);
  check('a low-resolution first frame, then the full one', fullOk && Math.max(firstSize.width, firstSize.height) < 200, JSON.stringify(firstSize));
  const before = await thumb(page, '#canvas');
  check('frame is not blank', spread(before) > 40, `value spread ${spread(before)}`);

  // Drag: orbit the camera; a new frame must differ from the old one.
  const box = await page.locator('#canvas').boundingBox();
  const cx = box.x + box.width / 2;
  const cy = box.y + box.height / 2;
  const idBefore = await page.evaluate(() => window.bodhi.drawn.frameId);
  const seqBefore = await page.evaluate(() => window.bodhi.conn.seq);
  t = Date.now();
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  for (let i = 1; i <= 12; i++) {
    await page.mouse.move(cx + i * 15, cy + i * 3);
    await page.waitForTimeout(60);
  }
  await page.mouse.up();
  const dragDuration = Date.now() - t;
  await page.waitForTimeout(100); // the last camera message leaves within 1/30 s
  const lastSeq = await page.evaluate(() => window.bodhi.conn.seq);
  // 12 pointer moves (plus adaptive resize/quality messages) at most 30 messages/s.
  check('input is rate-bounded and sequenced', lastSeq > seqBefore && lastSeq - seqBefore <= Math.ceil(((dragDuration + 100) / 1000) * 30) + 1,
    `${lastSeq - seqBefore} messages in ${dragDuration + 100} ms`);
  const dragFrame = await waitFor(page, ([id, seq]) => window.bodhi.drawn.frameId > id && window.bodhi.drawn.inputSeq >= seq,
    [idBefore, lastSeq], 15000, 'the frame of the whole drag');
  const dragMs = Date.now() - t;
  await waitFor(page, () => parseFloat(document.querySelector('#stat-fps td')?.textContent) > 0, null, 2000, 'fps > 0');
  const fpsText = await page.locator('#stat-fps td').textContent();
  const after = await thumb(page, '#canvas');
  const diff = meanAbsDiff(before, after);
  check('drag changes the image', dragFrame && diff > 8, `mean abs diff ${diff.toFixed(1)}/255, ${dragMs} ms`);
  const fps = parseFloat(fpsText);
  check('stats show non-zero fps', fps > 0, `fps "${fpsText}", latency "${await page.locator('#stat-latency td').textContent()}"`);

  // The drag moved the view: camera messages, never a cut. Reset camera jumps it: one cut, with
  // the scene's camera, so temporal accumulation starts its history afresh; its frame follows.
  const dragTypes = wsSent.map((m) => m.type);
  const sentBeforeReset = wsSent.length;
  await page.click('#reset-camera');
  const cutSent = await waitFor(page, () => window.bodhi.conn.seq > 0 && !window.bodhi.sender.pending(), null, 2000, 'the reset to be sent');
  await page.waitForTimeout(100);
  const resetMsgs = wsSent.slice(sentBeforeReset);
  const cut = resetMsgs.find((m) => m.type === 'cut');
  const home = await page.evaluate(() => window.bodhi.camera.toDesc());
  const cutFrame = cut ? await waitFor(page, (seq) => window.bodhi.drawn.inputSeq >= seq, cut.seq, 15000, 'the frame of the cut') : false;
  check('a drag sends camera messages, a camera reset one cut', cutSent && dragTypes.includes('camera') && !dragTypes.includes('cut')
    && resetMsgs.filter((m) => m.type === 'cut').length === 1 && !resetMsgs.some((m) => m.type === 'camera')
    && JSON.stringify(cut.camera) === JSON.stringify(home) && cutFrame,
  `drag: ${[...new Set(dragTypes)].join(', ')}; reset: ${resetMsgs.map((m) => m.type).join(', ')}`);

  // Stats overlay toggles with S; every control has a label and can take keyboard focus.
  await page.focus('#canvas');
  await page.keyboard.press('s');
  const hiddenAfterS = await page.evaluate(() => document.querySelector('#stats').hidden);
  const pollsBefore = metricsPolls;
  await page.waitForTimeout(1500); // polled once a second while shown
  const pollsHidden = metricsPolls - pollsBefore;
  await page.keyboard.press('s');
  const shownAgain = await page.evaluate(() => !document.querySelector('#stats').hidden);
  check('S toggles the stats overlay', hiddenAfterS && shownAgain);
  check('/metrics is not polled while the stats are hidden', pollsHidden === 0 && pollsBefore > 0,
    `${pollsBefore} polls while shown, ${pollsHidden} in 1.5 s hidden`);
  const unlabelled = await page.evaluate(() => [...document.querySelectorAll('#panel input, #panel select, #panel button')]
    .filter((el) => !(el.closest('label') || el.labels?.length || el.getAttribute('aria-label') || (el.tagName === 'BUTTON' && el.textContent.trim()))
      || el.tabIndex < 0 || el.disabled).map((el) => el.id || el.outerHTML.slice(0, 60)));
  check('controls are labelled and keyboard-reachable', unlabelled.length === 0, unlabelled.join(', '));
  // The accessibility tree as a screen reader gets it: every control named, no two alike.
  const cdp = await browser.newCDPSession(page);
  const { nodes } = await cdp.send('Accessibility.getFullAXTree');
  const roles = new Set(['slider', 'combobox', 'checkbox', 'button', 'spinbutton', 'textbox', 'ColorWell', 'radio', 'switch']);
  const ctrls = nodes.filter((n) => !n.ignored && roles.has(n.role?.value));
  const nameOf = (n) => (n.name?.value ?? '').trim();
  const nameless = ctrls.filter((n) => !nameOf(n)).map((n) => n.role.value);
  const seen = new Map();
  for (const n of ctrls.filter((c) => ['slider', 'combobox'].includes(c.role.value))) {
    const k = nameOf(n).replace(/\s*[-\d.,]+$/, ''); // a slider's name ends with its value
    seen.set(k, (seen.get(k) ?? 0) + 1);
  }
  const dupes = [...seen].filter(([, c]) => c > 1).map(([k]) => k);
  check('every control has a distinct accessible name (accessibility tree)', ctrls.length >= 20 && !nameless.length && !dupes.length,
    `${ctrls.length} controls; nameless: ${nameless.join(', ') || 'none'}; repeated: ${dupes.join(', ') || 'none'}`);
  // Every operable control has a role and a value a screen reader can read: sliders their value
  // (the light gizmo its azimuth and a text with both angles), checkboxes their state, pickers
  // their choice; every <output> live region is named.
  const valueless = ctrls.filter((n) => {
    const r = n.role.value;
    const prop = (k) => n.properties?.find((p) => p.name === k)?.value?.value;
    if (r === 'slider') return n.value?.value == null || n.value.value === '';
    if (r === 'checkbox') return prop('checked') == null;
    if (r === 'combobox') return !n.value?.value;
    return false;
  }).map((n) => `${n.role.value} "${nameOf(n)}"`);
  const gizmo = nodes.find((n) => !n.ignored && nameOf(n) === 'Light direction');
  // Chromium's tree gives a slider's value as the number; its value text is the attribute.
  const gizmoText = await page.evaluate(() => document.querySelector('#gizmo').getAttribute('aria-valuetext') ?? '');
  const outputs = await page.evaluate(() => [...document.querySelectorAll('output')].filter((o) => !o.getAttribute('aria-label')).map((o) => o.id));
  check('every operable control has a role and a value; outputs are named', !valueless.length && gizmo?.role?.value === 'slider'
    && gizmo?.value?.value != null && /azimuth -?\d+°, elevation \d+°/.test(gizmoText) && !outputs.length,
  `no value: ${valueless.join(', ') || 'none'}; gizmo ${gizmo?.role?.value} ${gizmo?.value?.value} "${gizmoText}"; unnamed outputs: ${outputs.join(', ') || 'none'}`);
  await cdp.detach();
  // The canvas's focus ring is an outline (painted over the bitmap), and grid stage names keep to
  // one line beside their box.
  await page.focus('#canvas');
  const ring = await page.evaluate(() => {
    const c = getComputedStyle(document.querySelector('#canvas'));
    return { style: c.outlineStyle, width: c.outlineWidth, offset: c.outlineOffset, visible: document.querySelector('#canvas').matches(':focus-visible') };
  });
  const wraps = await page.evaluate(() => [...document.querySelectorAll('#grid-stages label')].filter((l) => {
    const box = l.querySelector('input').getBoundingClientRect();
    return l.getBoundingClientRect().height > box.height + 8;
  }).map((l) => l.textContent.trim()));
  check('the view shows a focus ring; no grid stage label wraps', ring.style === 'solid' && parseFloat(ring.width) >= 2
    && parseFloat(ring.offset) < 0 && !wraps.length, `${JSON.stringify(ring)}; wrapped: ${wraps.join(', ') || 'none'}`);

  // Help and fullscreen by keyboard: Tab from the view reaches the toolbar; ? opens the help too.
  await page.focus('#canvas');
  const tabTo = async (id, max = 6) => {
    for (let i = 0; i < max; i++) {
      await page.keyboard.press('Tab');
      if (await page.evaluate((x) => document.activeElement?.id === x, id)) return true;
    }
    return false;
  };
  const helpTab = await tabTo('help-open');
  await page.keyboard.press('Enter');
  const helpOpen = await page.evaluate(() => document.querySelector('#help').open
    && /Pan/.test(document.querySelector('#help').textContent) && /pinch/.test(document.querySelector('#help').textContent));
  await shot(page, 'help');
  await page.keyboard.press('Escape');
  const helpClosed = await page.evaluate(() => !document.querySelector('#help').open && document.activeElement?.id === 'help-open');
  await page.focus('#canvas');
  await page.keyboard.press('?');
  const helpKey = await page.evaluate(() => document.querySelector('#help').open);
  await page.keyboard.press('Escape');
  const fsTab = await tabTo('fullscreen', 3);
  await page.keyboard.press('Enter');
  const fsOn = await waitFor(page, () => document.fullscreenElement?.id === 'view'
    && document.querySelector('#fullscreen').getAttribute('aria-pressed') === 'true', null, 3000, 'fullscreen');
  await page.keyboard.press('Enter');
  const fsOff = await waitFor(page, () => !document.fullscreenElement, null, 3000, 'fullscreen to end');
  check('help and fullscreen are reachable by keyboard', helpTab && helpOpen && helpClosed && helpKey && fsTab && fsOn && fsOff,
    JSON.stringify({ helpTab, helpOpen, helpClosed, helpKey, fsTab, fsOn, fsOff }));
  // The panel hides (H) and the view takes its room; the quality line is always on the view.
  const wideBefore = (await page.locator('#canvas').boundingBox()).width;
  await page.focus('#canvas');
  await page.keyboard.press('h');
  await page.waitForTimeout(100);
  const wideHidden = (await page.locator('#canvas').boundingBox()).width;
  await page.keyboard.press('h');
  const lq = await page.locator('#link-quality').textContent();
  check('the panel hides and shows; the connection-quality line is on the view', wideHidden > wideBefore + 200
    && await page.evaluate(() => !document.querySelector('#panel').hidden) && /^[\d.]+ fps · (\d+|–) ms · [\d.]+ Mbit\/s$/.test(lq),
  `view ${wideBefore} -> ${wideHidden} px wide; "${lq}"`);

  // The stats overlay sits beside the view, never over it, wide or narrow.
  let sv = await statsAndViews(page);
  const wideOk = sv.views.length > 0 && sv.views.every((v) => !overlaps(sv.stats, v));
  await page.setViewportSize({ width: 600, height: 900 });
  await page.waitForTimeout(300);
  sv = await statsAndViews(page);
  const narrowOk = sv.views.length > 0 && sv.views.every((v) => !overlaps(sv.stats, v) && v.width > 100 && v.height > 100);
  await page.setViewportSize({ width: 1280, height: 720 });
  check('the stats overlay never covers the view', wideOk && narrowOk, JSON.stringify(sv));



  // Let the still (full quality) frame arrive, then pick the depth stage.
  await page.waitForTimeout(500);
  t = Date.now();
  await page.selectOption('#stage', 'depth');
  // The change shows "rendering…" until the frame that has it arrives.
  const pendingOn = await waitFor(page, () => !document.querySelector('#pending').hidden
    && /rendering/i.test(document.querySelector('#pending').textContent), null, 1000, '"rendering…" after a change');
  const depthOk = await waitFor(page, () => document.querySelector('#canvas').dataset.stage === 'depth', null, 15000, 'the depth stage');
  const pendingOff = await waitFor(page, () => document.querySelector('#pending').hidden
    && window.bodhi.drawn.inputSeq >= window.bodhi.conn.seq, null, 15000, 'every input drawn');
  check('a change shows "rendering…" until its frame arrives', pendingOn && pendingOff);
  const depth = depthOk ? await thumb(page, '#canvas') : after;
  check('depth stage shown', depthOk && greyness(depth) < 6 && spread(depth) > 20,
    `${Date.now() - t} ms, grey deviation ${greyness(depth).toFixed(1)}, spread ${spread(depth)}`);

  // Stage grid: several stages of one frame id side by side.
  t = Date.now();
  await page.check('#grid-on');
  const gridOk = await waitFor(page, () => {
    const figs = [...document.querySelectorAll('#grid figure')];
    const ids = new Set(figs.map((f) => f.dataset.frameId));
    return figs.length >= 4 && !ids.has(undefined) && ids.size === 1;
  }, null, 20000, 'a full stage grid');
  const cells = await page.evaluate(() => [...document.querySelectorAll('#grid figure')].map((f) => `${f.dataset.stage}#${f.dataset.frameId}`));
  const thumbs = [];
  for (let i = 1; i <= Math.min(cells.length, 8); i++) thumbs.push(await thumb(page, `#grid figure:nth-child(${i}) canvas`));
  const distinct = thumbs.filter((a, i) => thumbs.every((b, j) => j >= i || meanAbsDiff(a, b) > 2)).length;
  check('grid shows several stages of one frame', gridOk && distinct >= 4,
    `${Date.now() - t} ms, ${cells.join(' ')}, ${distinct} distinct images`);

  sv = await statsAndViews(page);
  check('the stats overlay covers no grid cell', sv.views.length >= 4 && sv.views.every((v) => !overlaps(sv.stats, v)), `${sv.views.length} cells`);

  // Screenshot for the README: grid + stats overlay with a few chart points.
  await waitFor(page, () => (window.bodhi.stats.series?.[0]?.length ?? 0) >= 2, null, 8000, 'chart points');
  const chart = await page.evaluate(() => ({
    labels: [...document.querySelectorAll('#stats .u-legend .u-series')]
      .filter((e) => getComputedStyle(e).display !== 'none').map((e) => e.querySelector('.u-label')?.textContent ?? ''),
    passes: window.bodhi.stats.passNames,
    ticks: window.bodhi.stats.plot.axes.map((a) => a._values ?? []),
  }));
  check('chart legend names the passes, axis ticks are distinct',
    chart.passes.length > 0 && JSON.stringify(chart.labels) === JSON.stringify(chart.passes)
      && chart.ticks.every((t) => t.length > 0 && new Set(t).size === t.length), JSON.stringify(chart));
  const legendValues = await page.evaluate(() => [...document.querySelectorAll('#stats .u-legend .u-series')]
    .filter((e) => getComputedStyle(e).display !== 'none').map((e) => e.querySelector('.u-value')?.textContent ?? ''));
  const serverRow = await page.locator('#stat-server td').textContent();
  const encMs = /encode ([\d.]+) ms/.exec(serverRow);
  check('the legend shows a value per pass; encode time is real or said to be on the GPU',
    // A pass not timed yet (one frame in --pass-timing-every is) shows a dash, never a blank.
    legendValues.some((v) => /^[\d.]+ ms$/.test(v)) && legendValues.every((v) => /^([\d.]+ ms|–)$/.test(v))
      && (encMs ? +encMs[1] > 0 : /encode on the GPU/.test(serverRow)), `${legendValues.join(', ')}; "${serverRow}"`);
  // A little more motion so the chart and fps have something to show.
  const gbox = await page.locator('#grid').boundingBox();
  await page.mouse.move(gbox.x + gbox.width / 2, gbox.y + gbox.height / 2);
  await page.mouse.down();
  for (let i = 1; i <= 6; i++) { await page.mouse.move(gbox.x + gbox.width / 2 - i * 12, gbox.y + gbox.height / 2); await page.waitForTimeout(80); }
  await page.mouse.up();
  // The still (full-quality) frame that reflects every message sent, and the overlay updated.
  await waitFor(page, () => window.bodhi.stats.extra.quality?.startsWith('still') && window.bodhi.drawn.inputSeq >= window.bodhi.conn.seq,
    null, 10000, 'the still frame');
  await page.waitForTimeout(1200);
  if (shotPath !== '0') {
    mkdirSync(dirname(shotPath), { recursive: true });
    await page.screenshot({ path: shotPath });
    log(`screenshot ${shotPath}`);
  }
  // Save: the view as PNG and a stage as EXR, both through POST /api/v1/render.
  for (const [button, stage, magic, name] of [['#save-png', null, '89504e47', 'PNG'], ['#save-exr', 'ssao', '762f3101', 'EXR']]) {
    if (stage) await page.selectOption('#exr-stage', stage);
    t = Date.now();
    const [dl] = await Promise.all([page.waitForEvent('download', { timeout: 20000 }), page.click(button)]);
    const file = join(userDir, dl.suggestedFilename());
    await dl.saveAs(file);
    const head = readFileSync(file).subarray(0, 4).toString('hex');
    check(`save ${name}`, head === magic, `${dl.suggestedFilename()}, ${statSync(file).size} bytes, ${Date.now() - t} ms`);
  }
  // Grid off: the grid disappears and the single view is back with a new frame.
  const gridFrame = await page.evaluate(() => window.bodhi.drawn.frameId);
  await page.uncheck('#grid-on');
  const gridGone = await page.evaluate(() => getComputedStyle(document.querySelector('#grid')).display === 'none');
  const singleBack = await waitFor(page, (id) => Number(document.querySelector('#canvas').dataset.frameId) > id
    && getComputedStyle(document.querySelector('#canvas')).display !== 'none', gridFrame, 15000, 'the single view again');
  check('turning the grid off hides it and shows the view', gridGone && singleBack);

  // quality=auto for still frames (off here: ?patch= set knobs): on, the next still frame is an
  // auto one and the overlay says so; a knob edited by hand turns auto off and the knobs win.
  t = Date.now();
  await page.check('#auto-quality');
  const autoOk = await waitFor(page, () => window.bodhi.drawn.qualityMode === 'auto' && window.bodhi.drawn.inputSeq >= window.bodhi.conn.seq
    && document.querySelector('#stat-last-frame td')?.textContent.startsWith('quality=auto'), null, 20000, 'a quality=auto frame');
  check('still frame uses quality=auto', autoOk, `${Date.now() - t} ms`);
  t = Date.now();
  await page.evaluate(() => {
    const el = document.querySelector('#q-ssao_samples');
    el.value = '6';
    el.dispatchEvent(new Event('input', { bubbles: true }));
  });
  const offOk = await waitFor(page, () => !document.querySelector('#auto-quality').checked && window.bodhi.drawn.qualityMode === 'knobs'
    && window.bodhi.drawn.inputSeq >= window.bodhi.conn.seq, null, 20000, 'a knobs frame after a hand edit');
  check('a hand-edited knob turns auto off', offOk, `${Date.now() - t} ms`);
  // Sky occlusion and supersample are knobs of the panel too: unchecking the one and raising the
  // other reach the frame description, and a frame comes back at the size asked for.
  await page.evaluate(() => {  // the Quality panel is folded: set them as the controls would
    const box = document.querySelector('#q-sky_occlusion');
    box.checked = false;
    box.dispatchEvent(new Event('change', { bubbles: true }));
    const el = document.querySelector('#q-supersample');
    el.value = '2';
    el.dispatchEvent(new Event('input', { bubbles: true }));
  });
  const knobsOk = await waitFor(page, () => window.bodhi.state.desc.quality.sky_occlusion === false
    && window.bodhi.state.desc.quality.supersample === 2 && window.bodhi.drawn.inputSeq >= window.bodhi.conn.seq,
  null, 20000, 'a frame with sky occlusion off at supersample 2');
  check('sky occlusion and supersample controls reach the frame', knobsOk);
  // Full-resolution colour: the checkbox sends jpeg_chroma and the next frame's JPEG header says
  // 4:4:4 (SOF0's luma sampling factors 0x11 instead of 4:2:0's 0x22).
  const sampling = () => {
    const b = new Uint8Array(window.bodhi.shownPayloads()[0] ?? []);
    for (let i = 2; i + 11 < b.length; i++) if (b[i] === 0xff && b[i + 1] === 0xc0) return b[i + 11];
    return -1;
  };
  const before444 = await page.evaluate(sampling);
  await page.check('#chroma444');
  const chromaOk = await waitFor(page, `(${sampling.toString()})() === 0x11 && window.bodhi.drawn.inputSeq >= window.bodhi.conn.seq`,
    null, 20000, 'a 4:4:4 frame');
  check('the 4:4:4 control reaches the frames', before444 === 0x22 && chromaOk, `sampling before 0x${before444.toString(16)}`);
  // Still refinement: with 4:2:0 asked for, turning it on brings the view at rest once more as a
  // 4:4:4 frame of the same input (supersampled, JPEG 95), labelled so in the stats.
  await page.uncheck('#chroma444');
  const back420 = await waitFor(page, `(${sampling.toString()})() === 0x22 && window.bodhi.drawn.inputSeq >= window.bodhi.conn.seq`,
    null, 20000, 'a 4:2:0 frame again');
  const restSeq = await page.evaluate(() => window.bodhi.drawn.inputSeq);
  await page.check('#refine-still');
  const refineOk = await waitFor(page, `(${sampling.toString()})() === 0x11 && window.bodhi.drawn.refined`,
    null, 20000, 'a refined frame at rest');
  const refinedSeq = await page.evaluate(() => window.bodhi.drawn.inputSeq);
  const label = await page.evaluate(() => window.bodhi.stats.extra['last frame']);
  check('a view at rest is refined', back420 && refineOk && refinedSeq === restSeq && /refined/.test(label),
    `seq ${restSeq} -> ${refinedSeq}, "${label}"`);
  // Input when a refinement would be due: its frame comes in the time a normal input's does (the
  // server lets a refinement start only after a rest of twice the frame's cost, and drops one
  // that new input made out of date). At supersample 1 a refinement costs several frames.
  await page.evaluate(() => {
    const el = document.querySelector('#q-supersample');
    el.value = '1';
    el.dispatchEvent(new Event('input', { bubbles: true }));
  });
  await waitFor(page, () => window.bodhi.state.desc.quality.supersample === 1 && window.bodhi.drawn.inputSeq >= window.bodhi.conn.seq,
    null, 20000, 'a frame at supersample 1');
  const keyFrame = async () => { // one arrow key on the view: ms until its frame is drawn
    await page.focus('#canvas');
    const t0 = Date.now();
    await page.keyboard.press('ArrowLeft');
    await page.waitForTimeout(80); // the pump sends within 1/30 s
    const seq = await page.evaluate(() => window.bodhi.conn.seq);
    const ok = await waitFor(page, (sq) => window.bodhi.drawn.inputSeq >= sq, seq, 20000, "the key's frame");
    return ok ? Date.now() - t0 : Infinity;
  };
  const refinedCount = () => page.evaluate(async () => {
    const r = await fetch(`/api/v1/sessions/${encodeURIComponent(window.bodhi.conn.sessionId)}`);
    return (await r.json()).frames_refined;
  });
  const normalMs = await keyFrame();
  const refinedBefore = await refinedCount();
  await page.waitForTimeout(350); // past refine_ms (250 ms) after that frame
  const duringMs = await keyFrame();
  const refinedBetween = (await refinedCount()) - refinedBefore;
  // A refinement may have started in the wait (the rest before one is max(refine_ms, 2 x the
  // frame's render cost), and an input's latency here does not tell that cost: on a loaded
  // machine it is mostly not rendering); its input then waits for it, which the timing bound has
  // to cover. The rest rule itself is StreamRefinement's (tests/server/StreamTest.cpp).
  check('input when a refinement is due gets its frame in normal interactive time',
    duringMs <= 1.5 * normalMs + 400,
    `normal input ${normalMs} ms, input 350 ms after its frame ${duringMs} ms, ${refinedBetween} refinements started between`);
  check('no script errors', errors.length === 0, errors.slice(0, 3).join(' | '));
  await videoChecks(port);

  // Server gone: the page must say so.
  t = Date.now();
  server.removeAllListeners('exit');
  const downErrors = errors.length;
  const downAttempts = await page.evaluate(() => window.bodhi.conn.attempts);
  server.kill('SIGTERM');
  const discOk = await waitFor(page, () => document.body.dataset.conn === 'disconnected'
    && getComputedStyle(document.querySelector('#conn-banner')).display !== 'none', null, 10000, 'the disconnected state');
  const banner = await page.locator('#conn-text').textContent();
  check('server stop shows the disconnected state', discOk && /disconnected/i.test(banner), `${Date.now() - t} ms: "${banner}"`);
  // A toast while the banner is up (narrow, where they could collide): stacked, not overlapped.
  await page.setViewportSize({ width: 600, height: 900 });
  await page.evaluate(() => window.bodhi.toast('session ended by the server'));
  const boxes = await page.evaluate(() => ['#conn-banner', '#toast'].map((s) => {
    const e = document.querySelector(s);
    const r = e.getBoundingClientRect();
    return { x: r.x, y: r.y, width: r.width, height: r.height, shown: getComputedStyle(e).display !== 'none' && r.width > 0 };
  }));
  check('toast and disconnect banner are stacked', boxes.every((b) => b.shown) && !overlaps(boxes[0], boxes[1]), JSON.stringify(boxes));
  await page.setViewportSize({ width: 1280, height: 720 });

  // And it comes back by itself when a server listens again on that port.
  if (process.env.BODHI_E2E_RECONNECT !== '0') {
    await new Promise((r) => (server.exitCode !== null || server.signalCode !== null ? r() : server.once('exit', r)));
    // While it is down, only the backed-off reconnect attempts reach the network (one console
    // error each, plus at most one request that was on its way when the server went): nothing
    // is polled a second.
    await page.waitForTimeout(Math.max(0, 3000 - (Date.now() - t)));
    const attempts = await page.evaluate(() => window.bodhi.conn.attempts) - downAttempts;
    const spam = errors.length - downErrors;
    check('no console error spam while the server is down', spam <= attempts + 1 && attempts <= 3,
      `${spam} console errors, ${attempts} reconnect attempts in ${Date.now() - t} ms`);
    t = Date.now();
    ({ proc: server } = await startServer(port));
    const countBefore = await page.evaluate(() => window.bodhi.drawn.count);
    const back = await waitFor(page, (n) => document.body.dataset.conn === 'live' && window.bodhi.drawn.count > n,
      countBefore, 25000, 'reconnect and a new frame');
    check('reconnects after a restart', back, `${Date.now() - t} ms including server start`);
    // The new session echoes its own seqs (from 0): nothing is pending, "Rendering…" goes.
    const cleared = await waitFor(page, () => document.querySelector('#pending').hidden, null, 1500, '"rendering…" to clear');
    await shot(page, 'reconnected');
    check('the notice clears after a reconnect', cleared,
      `seq ${await page.evaluate(() => `${window.bodhi.conn.seq}, frame echoes ${window.bodhi.drawn.inputSeq}`)}`);
  }
  const tport = await tokenServerUp;
  await tokenChecks(tport, goodToken);
  await phoneChecks(tport, goodToken);
}

/**
 * The token form against a server with --token-file: without a token it says one is required
 * (no browser dialog, no retry loop), a wrong one is said to be refused, the right one gets a
 * frame; a #token= link connects without the form and leaves the address bar.
 */
/** The default stream: H.264 decoded by WebCodecs, named in the stats, following a drag. */
async function videoChecks(port) {
  const page = await browser.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  const patch = encodeURIComponent(JSON.stringify({ quality: { shadow_map_size: 512, ssao_samples: 8 } }));
  await page.goto(`http://127.0.0.1:${port}/?max=320&stats=1&refine=0&patch=${patch}`, { waitUntil: 'load' });
  // One frame at the page's size is enough: the first one is at it already when the client's
  // size reached the server before its first render (a loaded machine), else the second is.
  const on = await waitFor(page, () => /^H\.264/.test(window.bodhi?.stats.extra.codec ?? '')
    && window.bodhi.drawn.count >= 1 && Math.max(window.bodhi.drawn.width, window.bodhi.drawn.height) === 320,
  null, 30000, 'an H.264 frame on screen');
  const before = await thumb(page, '#canvas');
  // The overlay's text is redrawn on its own tick, a moment after the frame that set the codec.
  const named = on && await waitFor(page, () => /H\.264/.test(document.querySelector('#stats')?.textContent ?? ''),
    null, 3000, 'the overlay to name the codec');
  check('video: the client decodes the H.264 stream and the overlay names the codec', on && named && spread(before) > 40,
    `${await page.evaluate(() => `${window.bodhi.stats.extra.codec}; ${window.bodhi.drawn.count} drawn, `
      + `${window.bodhi.drawn.width}x${window.bodhi.drawn.height}`)}, value spread ${spread(before)}`);
  const box = await page.locator('#canvas').boundingBox();
  const seq0 = await page.evaluate(() => window.bodhi.conn.seq);
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  for (let i = 1; i <= 10; i++) {
    await page.mouse.move(box.x + box.width / 2 + i * 15, box.y + box.height / 2);
    await page.waitForTimeout(60);
  }
  await page.mouse.up();
  await page.waitForTimeout(100);
  const seq1 = await page.evaluate(() => window.bodhi.conn.seq);
  const moved = await waitFor(page, (s) => window.bodhi.drawn.inputSeq >= s, seq1, 20000, 'the drag\'s video frame');
  const after = await thumb(page, '#canvas');
  check('video: a drag changes the decoded picture', seq1 > seq0 && moved && meanAbsDiff(before, after) > 8 && !errors.length,
    `mean abs diff ${meanAbsDiff(before, after).toFixed(1)}/255${errors.length ? `; ${errors[0]}` : ''}`);
  await page.close();
}

async function tokenChecks(tport, goodToken) {
  const base = `http://127.0.0.1:${tport}/?max=160&refine=0&patch=${encodeURIComponent(JSON.stringify({ quality: { shadow_map_size: 256, ssao_samples: 4 } }))}`;
  const page = await browser.newPage();
  let dialogs = 0;
  let sessionPosts = 0;
  page.on('dialog', (d) => { dialogs++; d.dismiss().catch(() => {}); });
  let apiRequests = 0;
  page.on('request', (r) => {
    if (r.url().includes('/api/')) apiRequests++;
    if (r.method() === 'POST' && r.url().endsWith('/api/v1/sessions')) sessionPosts++;
  });
  await page.goto(base, { waitUntil: 'load' });
  const required = await waitFor(page, () => !document.querySelector('#token-form').hidden
    && /required/i.test(document.querySelector('#token-state').textContent), null, 5000, 'the token form');
  await page.waitForTimeout(1500); // a retry loop would post again within this
  const postsIdle = sessionPosts;
  // No contact with the server yet: the controls are disabled and show no value.
  const blank = await page.evaluate(() => ({
    disabled: document.querySelector('#controls').disabled,
    values: [...document.querySelectorAll('#panel output')].map((o) => o.textContent).filter(Boolean),
    visible: [...document.querySelectorAll('#controls input, #controls select')].filter((e) => getComputedStyle(e).visibility !== 'hidden').length,
  }));
  check('controls are disabled and blank before the first contact', blank.disabled && !blank.values.length && !blank.visible,
    JSON.stringify(blank));
  const focused = await page.evaluate(() => document.activeElement?.id);
  check('a token server shows the token form, no dialog, no retry loop', required && dialogs === 0 && postsIdle === 1
    && focused === 'token-input', `${dialogs} dialogs, ${postsIdle} session requests in 1.5 s, focus on ${focused}`);
  await shot(page, 'token-required');
  const apiBefore = apiRequests;
  await page.fill('#token-input', 'e2e-wrong-token-0123456789');
  await page.keyboard.press('Enter');
  const refused = await waitFor(page, () => !document.querySelector('#token-form').hidden && document.body.dataset.auth === 'refused'
    && /refused/i.test(document.querySelector('#token-state').textContent), null, 5000, 'the refused state');
  await page.waitForTimeout(1000);
  await shot(page, 'token-refused');
  // One try: the four lists (refused), no session request after them, nothing more while waiting.
  check('a wrong token is said to be refused, and not retried', refused && dialogs === 0 && apiRequests - apiBefore <= 5,
    `${apiRequests - apiBefore} API requests for one submit`);
  await page.fill('#token-input', goodToken);
  await page.click('#token-submit');
  const framed = await waitFor(page, () => window.bodhi.drawn.count >= 1 && document.querySelector('#token-form').hidden, null, 20000, 'a frame with the token');
  check('the right token gets a frame and is kept for the tab', framed
    && await page.evaluate((t) => sessionStorage.getItem('bodhi.token') === t, goodToken));
  await page.close();
  // A link with the token in the fragment: no form; the fragment leaves the address bar.
  const linked = await browser.newPage();
  await linked.goto(`${base}#token=${goodToken}`, { waitUntil: 'load' });
  const linkOk = await waitFor(linked, () => window.bodhi.drawn.count >= 1, null, 20000, 'a frame through a #token= link');
  const addr = await linked.evaluate(() => ({ hash: location.hash, form: !document.querySelector('#token-form').hidden }));
  check('a #token= link connects and is cleared from the address bar', linkOk && addr.hash === '' && !addr.form, JSON.stringify(addr));
  await linked.close();
}

/**
 * An emulated phone (390×844 CSS px at DPR 3, touch): the ratio asked for is capped at 2, the
 * panel starts folded, tap targets are 44 px, and the stats do not take the view's height.
 */
async function phoneChecks(port, goodToken) {
  const page = await browser.newPage();
  const cdp = await browser.newCDPSession(page);
  await cdp.send('Emulation.setDeviceMetricsOverride', { width: 390, height: 844, deviceScaleFactor: 3, mobile: true });
  await cdp.send('Emulation.setTouchEmulationEnabled', { enabled: true, maxTouchPoints: 5 });
  // A quarter of the size (?scale=0.25) keeps the renders cheap; the cap shows in the ratio.
  const patch = encodeURIComponent(JSON.stringify({ quality: { shadow_map_size: 256, ssao_samples: 4 } }));
  await page.goto(`http://127.0.0.1:${port}/?scale=0.25&refine=0&stats=1&patch=${patch}#token=${goodToken}`, { waitUntil: 'load' });
  const framed = await waitFor(page, () => window.bodhi.drawn.count >= 2, null, 20000, 'frames on the phone');
  const m = await page.evaluate(() => {
    const c = document.querySelector('#canvas').getBoundingClientRect();
    return { dpr: devicePixelRatio, asked: window.bodhi.viewDpr(), css: [c.width, c.height],
      frame: [window.bodhi.drawn.width, window.bodhi.drawn.height], backing: document.querySelector('#canvas').width,
      panelHidden: document.querySelector('#panel').hidden, view: document.querySelector('#view').getBoundingClientRect().height,
      stats: document.querySelector('#stats').getBoundingClientRect(), chart: document.querySelector('#stats .uplot')?.getBoundingClientRect().width ?? 0,
      cut: document.querySelector('#stats').scrollWidth - document.querySelector('#stats').clientWidth };
  });
  check('on a DPR 3 phone the client asks for DPR 2 at most', framed && m.dpr === 3 && m.asked <= 2
    && m.frame[0] <= Math.ceil(m.css[0] * 2 * 0.25) + 1 && m.backing <= Math.ceil(m.css[0] * 2) + 1, JSON.stringify(m));
  // Stats shown: the view keeps most of the screen, the stats go below it (the page scrolls).
  check('phone: the stats do not shrink the view', m.view >= 0.6 * 844 && m.stats.top >= m.view - 1 && m.chart <= m.stats.width && m.cut <= 1,
    `view ${m.view} px high, stats at ${m.stats.top}, chart ${m.chart} of ${m.stats.width} px, ${m.cut} px cut off`);
  // The panel starts folded; a tap on the toolbar button shows it; its targets are finger-sized.
  const tb = await page.locator('#panel-toggle').boundingBox();
  const touch = [{ x: tb.x + tb.width / 2, y: tb.y + tb.height / 2 }];
  await cdp.send('Input.dispatchTouchEvent', { type: 'touchStart', touchPoints: touch });
  await cdp.send('Input.dispatchTouchEvent', { type: 'touchEnd', touchPoints: [] });
  await waitFor(page, () => !document.querySelector('#panel').hidden, null, 2000, 'the panel after a tap');
  const targets = await page.evaluate(() => {
    const small = [];
    for (const el of document.querySelectorAll('#panel label.row, #panel button, #panel select, #toolbar button, #grid-stages label')) {
      const r = el.getBoundingClientRect();
      if (r.width > 0 && r.height < 44) small.push(`${el.id || el.textContent.trim().slice(0, 20)} ${r.height.toFixed(0)}px`);
    }
    const box = document.querySelector('#grid-on').getBoundingClientRect();
    return { shown: !document.querySelector('#panel').hidden, small, box: [box.width, box.height] };
  });
  if (artefacts !== '0') { // through CDP: playwright's own screenshot would drop the emulation
    mkdirSync(artefacts, { recursive: true });
    const { data } = await cdp.send('Page.captureScreenshot', { format: 'png' });
    writeFileSync(join(artefacts, 'phone.png'), Buffer.from(data, 'base64'));
  }
  check('phone: the panel folds, and tap targets are 44 px', m.panelHidden && targets.shown && !targets.small.length
    && targets.box[0] >= 24, JSON.stringify(targets));
  await cdp.detach();
  await page.close();
}

/** Keeps a screenshot of a checked state as a test artefact. */
async function shot(page, name) {
  if (artefacts === '0') return;
  mkdirSync(artefacts, { recursive: true });
  await page.screenshot({ path: join(artefacts, `${name}.png`) });
}

const watchdog = setTimeout(() => {
  log(`FAIL: the whole test ran over ${TOTAL_MS} ms`);
  cleanup();
  process.exit(1);
}, TOTAL_MS);

let failed = false;
try {
  await main();
} catch (e) {
  failed = true;
  log(`ERROR ${e.message}`);
} finally {
  try { await browser?.close(); } catch { /* ignore */ }
  killServer();
  clearTimeout(watchdog);
}
const passed = results.filter((r) => r.ok).length;
failed ||= results.some((r) => !r.ok);
console.log(`\nweb_client_e2e: ${failed ? 'FAILED' : 'PASSED'} — ${passed}/${results.length} checks passed in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
cleanup();
process.exit(failed ? 1 : 0);
