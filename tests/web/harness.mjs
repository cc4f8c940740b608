// Shared set-up of the browser tests: a real `nonholo serve` on a free port with a temporary
// database, Debian's Chromium driven by playwright-core with a fresh profile, a watcher that
// collects console errors and failed requests, and screenshots under tests/web/screenshots/.
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { once } from 'node:events';
import { mkdirSync, mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { after, afterEach, before, beforeEach } from 'node:test';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const SCREENSHOTS = path.join(ROOT, 'tests/web/screenshots');
const CHROMIUM = process.env.CHROMIUM_PATH || '/usr/bin/chromium';
const DESKTOP = { width: 1280, height: 800 };
export const PHONE = { width: 390, height: 844 };

export const sleep = (ms) =>
  new Promise((resolve) => {
    setTimeout(resolve, ms);
  });

/** Polls study `id` of `server` until it has ended; returns it (fails after `timeoutMs`). */
export async function waitForStudy(server, id, timeoutMs = 240000) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const study = await server.get(`/api/studies/${id}`);
    if (!['queued', 'running'].includes(study.status)) return study;
    assert.ok(Date.now() < end, `study ${id} still ${study.status}`);
    await sleep(250);
  }
}

/**
 * Starts `nonholo serve` ($NONHOLO_BIN) with the dashboard of web/ ($NONHOLO_WEB instead when
 * set) and resolves once /api/health answers. `token`: the server's --token, which `api` sends.
 */
export async function startServer({ token } = {}) {
  const bin = process.env.NONHOLO_BIN;
  assert.ok(bin, 'set NONHOLO_BIN to the nonholo executable');
  const dir = mkdtempSync(path.join(tmpdir(), 'nonholo-web-'));
  const child = spawn(
    bin,
    [
      'serve',
      '--port',
      '0',
      '--study-presets',
      path.join(ROOT, 'data/studies'),
      '--db',
      path.join(dir, 'test.db'),
      '--web',
      process.env.NONHOLO_WEB || path.join(ROOT, 'web'),
      '--presets',
      path.join(ROOT, 'data/presets'),
      '--plants',
      path.join(ROOT, 'data/plants'),
      '--quiet',
      ...(token ? ['--token', token] : []),
    ],
    { stdio: ['ignore', 'pipe', 'pipe'] },
  );
  let output = '';
  child.stderr.on('data', (d) => {
    output += d;
  });
  const base = await new Promise((resolve, reject) => {
    const timer = setTimeout(
      () => reject(new Error(`nonholo serve did not start:\n${output}`)),
      30000,
    );
    child.stdout.on('data', (d) => {
      output += d;
      const m = output.match(/serving (http:\/\/[^\s/]+)\//);
      if (m) {
        clearTimeout(timer);
        resolve(m[1]);
      }
    });
    child.on('exit', (code) => reject(new Error(`nonholo serve exited with ${code}:\n${output}`)));
  });
  for (let i = 0; ; i++) {
    try {
      if ((await fetch(`${base}/api/health`)).ok) break;
    } catch (err) {
      if (i > 100) throw err;
    }
    await sleep(100);
  }

  async function api(route, { method = 'GET', body } = {}) {
    const headers = body ? { 'Content-Type': 'application/json' } : {};
    if (token) headers.Authorization = `Bearer ${token}`;
    const res = await fetch(base + route, {
      method,
      headers,
      body: body ? JSON.stringify(body) : undefined,
    });
    const text = await res.text();
    return { status: res.status, body: text ? JSON.parse(text) : null };
  }

  return {
    base,
    api,
    /** The body of a GET that must succeed. */
    async get(route) {
      const res = await api(route);
      assert.equal(res.status, 200, `GET ${route}: ${JSON.stringify(res.body)}`);
      return res.body;
    },
    /** Submits a scenario and waits for its runs to end; returns them, in controller order. */
    async runJob(scenario) {
      const job = await api('/api/runs?wait=true', { method: 'POST', body: scenario });
      assert.equal(job.status, 200, JSON.stringify(job.body));
      return Promise.all(job.body.run_ids.map((id) => this.get(`/api/runs/${id}`)));
    },
    /** Polls a run until it has ended; returns it. */
    async waitForRun(id, timeoutMs = 180000) {
      const end = Date.now() + timeoutMs;
      for (;;) {
        const run = (await api(`/api/runs/${id}`)).body;
        if (!['queued', 'running'].includes(run.status)) return run;
        assert.ok(Date.now() < end, `run ${id} still ${run.status}`);
        await sleep(250);
      }
    },
    async stop() {
      if (child.exitCode === null) {
        child.kill('SIGTERM');
        const exited = once(child, 'exit');
        const timer = setTimeout(() => child.kill('SIGKILL'), 10000);
        await exited;
        clearTimeout(timer);
      }
      rmSync(dir, { recursive: true, force: true });
    },
  };
}

/**
 * The paper preset's single-stage controller under RK4 at h = 2e-3: it diverges at about
 * t = 0.09 s of the 4 s horizon, a failed run with what it recorded until then.
 */
export function divergingScenario(preset) {
  return {
    ...preset,
    name: 'rk4-diverges',
    controllers: [preset.controllers[0]],
    simulation: { ...preset.simulation, integrator: 'rk4', dt: 0.002 },
  };
}

/** Chromium with a fresh user data directory. */
export async function launchBrowser() {
  const profile = mkdtempSync(path.join(tmpdir(), 'nonholo-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: DESKTOP,
    args: [
      '--no-sandbox',
      '--disable-gpu',
      '--disable-background-networking',
      '--disable-component-update',
      '--disable-sync',
      '--no-first-run',
      '--disable-quic',
    ],
  });
  return {
    context,
    async close() {
      await context.close();
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

/**
 * Collects what a person would call errors on a page: console errors, uncaught exceptions,
 * failed requests and HTTP error statuses. `allow` lists patterns a test expects (the 422 of an
 * invalid scenario). Fetches the dashboard aborts itself when a page is left are not failures.
 */
export function watch(page) {
  const problems = [];
  const allowed = [];
  page.on('console', (m) => {
    if (m.type() === 'error') problems.push(`console error: ${m.text()}`);
  });
  page.on('pageerror', (e) => problems.push(`uncaught: ${e.message}`));
  page.on('requestfailed', (r) => {
    const reason = r.failure()?.errorText ?? '';
    if (reason !== 'net::ERR_ABORTED') problems.push(`request failed: ${r.url()} ${reason}`);
  });
  page.on('response', (r) => {
    if (r.status() >= 400) problems.push(`HTTP ${r.status()} ${r.request().method()} ${r.url()}`);
  });
  return {
    allow(pattern) {
      allowed.push(pattern);
    },
    assertClean() {
      const left = problems.filter((p) => !allowed.some((a) => a.test(p)));
      assert.deepEqual(left, [], 'no console errors or failed requests');
    },
  };
}

/**
 * Registers hooks in the current suite that give every test a fresh page of `getBrowser()`,
 * watched (see watch): `use(page, watcher)` hands both to the test file, and a test fails when it
 * leaves console errors or failed requests behind.
 */
export function watchedPagePerTest(getBrowser, use) {
  let page;
  let watcher;
  beforeEach(async () => {
    page = await getBrowser().context.newPage();
    watcher = watch(page);
    use(page, watcher);
  });
  afterEach(async () => {
    await page.close();
    watcher.assertClean();
  });
}

/**
 * Registers the hooks of a suite of browser tests: a server (startServer's `options`) and
 * Chromium for the suite, a fresh watched page per test handed to `use(page, watcher)` (see
 * watchedPagePerTest). Returns {server, browser}, filled in before the suite's own hooks run.
 */
export function browserSuite(options, use) {
  const suite = {};
  before(async () => {
    suite.server = await startServer(options);
    suite.browser = await launchBrowser();
  });
  after(async () => {
    await suite.browser?.close();
    await suite.server?.stop();
  });
  watchedPagePerTest(() => suite.browser, use);
  return suite;
}

/** Saves a full-page screenshot as tests/web/screenshots/NAME.png. */
export async function screenshot(page, name) {
  mkdirSync(SCREENSHOTS, { recursive: true });
  await page.screenshot({ path: path.join(SCREENSHOTS, `${name}.png`), fullPage: true });
}

/** Saves a screenshot of one element (a locator) as tests/web/screenshots/NAME.png. */
export async function screenshotOf(locator, name) {
  mkdirSync(SCREENSHOTS, { recursive: true });
  await locator.screenshot({ path: path.join(SCREENSHOTS, `${name}.png`) });
}

/** Waits until every chart of the page's figures has drawn its data. */
export async function figuresReady(page, timeout = 30000) {
  await page.waitForSelector('.figures[data-ready="true"]', { timeout });
}

/** Waits until the metrics table knows which runs get the paper's Table I beside them. */
export async function paperChecked(page, timeout = 30000) {
  await page.waitForSelector('[data-paper-checked] table.metrics', { timeout });
}

/**
 * For each canvas of a figure, the number of saturated pixels: series lines and markers are
 * coloured while axes, grid and background are grey or white, so zero means a blank chart.
 */
function drawnPixels(page, figure) {
  return page.$$eval(`[data-figure="${figure}"] canvas`, (canvases) =>
    canvases.map((c) => {
      const { data } = c.getContext('2d').getImageData(0, 0, c.width, c.height);
      let n = 0;
      for (let i = 0; i < data.length; i += 4) {
        const hi = Math.max(data[i], data[i + 1], data[i + 2]);
        const lo = Math.min(data[i], data[i + 1], data[i + 2]);
        if (data[i + 3] > 128 && hi - lo > 60) n++;
      }
      return n;
    }),
  );
}

/** Asserts that every chart of each figure has drawn something. */
export async function assertFiguresDrawn(page, figures) {
  for (const figure of figures) {
    const pixels = await drawnPixels(page, figure);
    assert.ok(pixels.length > 0, `figure ${figure} has charts`);
    for (const [i, n] of pixels.entries()) {
      assert.ok(n > 100, `figure ${figure}, chart ${i + 1} has drawn data (${n} coloured pixels)`);
    }
  }
}

/**
 * Checks that nothing sticks out sideways: the page is no wider than the viewport, once the
 * charts have followed a change of the window's size (they resize on the next frames; up to 5 s
 * on a loaded machine).
 */
export async function assertNoHorizontalOverflow(page) {
  const fits = () => document.documentElement.scrollWidth <= window.innerWidth;
  await page.waitForFunction(fits, null, { timeout: 5000 }).catch(() => {});
  const { scroll, width } = await page.evaluate(() => ({
    scroll: document.documentElement.scrollWidth,
    width: window.innerWidth,
  }));
  assert.ok(scroll <= width, `page is ${scroll} px wide in a ${width} px window`);
}

/**
 * How long after a page's last download the next is asked for. Chromium drops, now and then, a
 * download a page begins within a few milliseconds of its previous one: back to back, 14 of 180
 * downloads never began; 100 ms apart, none of 180 (a page of two buttons, measured here).
 */
const DOWNLOAD_SPACING_MS = 250;
/** When each page's last download began (Date.now()). */
const lastDownload = new WeakMap();

/**
 * Presses `button` (a locator) and resolves to the file it downloads: {name, body} with body a
 * Buffer. Downloads of one page are spaced by DOWNLOAD_SPACING_MS, as a person's clicks are.
 */
export async function downloadOf(page, button) {
  const wait = (lastDownload.get(page) ?? 0) + DOWNLOAD_SPACING_MS - Date.now();
  if (wait > 0) await sleep(wait);
  const [download] = await Promise.all([page.waitForEvent('download'), button.click()]);
  lastDownload.set(page, Date.now());
  const chunks = [];
  for await (const chunk of await download.createReadStream()) chunks.push(chunk);
  return { name: download.suggestedFilename(), body: Buffer.concat(chunks) };
}

/** Saves `body` as tests/web/screenshots/NAME (an exported figure, to be looked at). */
export function saveFile(name, body) {
  mkdirSync(SCREENSHOTS, { recursive: true });
  writeFileSync(path.join(SCREENSHOTS, name), body);
}

/**
 * Checks the PNG, SVG and CSV a chart (`chart`, a locator of its holder) exports: each named
 * `${name}.ext`, the PNG a picture with its title drawn dark above the chart and coloured data,
 * the SVG vector paths and text (no picture inside) with the title and both axis labels, the
 * CSV a header row of `columns` and at least `minRows` rows. Returns {png, svg, csv} (the CSV
 * as text) and saves the PNG and SVG under tests/web/screenshots/.
 */
export async function assertExports(page, chart, { name, title, xLabel, yLabel, columns, minRows = 1 }) {
  const files = {};
  for (const kind of ['png', 'svg', 'csv']) {
    files[kind] = await downloadOf(page, chart.locator(`[data-export="${kind}"]`));
    assert.equal(files[kind].name, `${name}.${kind}`);
  }
  const png = files.png.body;
  assert.equal(png.subarray(1, 4).toString(), 'PNG', 'a PNG file');
  const look = await page.evaluate(async (b64) => {
    const img = new Image();
    img.src = `data:image/png;base64,${b64}`;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width;
    c.height = img.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(img, 0, 0);
    const count = (y0, y1, test) => {
      const { data } = ctx.getImageData(0, y0, c.width, y1 - y0);
      let n = 0;
      for (let i = 0; i < data.length; i += 4) if (test(data[i], data[i + 1], data[i + 2])) n++;
      return n;
    };
    // The title's band: the top 24 CSS pixels, at the page's pixel ratio.
    const titleRows = Math.round(24 * (window.devicePixelRatio || 1));
    return {
      width: img.width,
      height: img.height,
      titleInk: count(0, titleRows, (r, g, b) => r + g + b < 300),
      colour: count(0, c.height, (r, g, b) => Math.max(r, g, b) - Math.min(r, g, b) > 60),
    };
  }, png.toString('base64'));
  assert.ok(look.width > 200 && look.height > 150, `PNG ${look.width} x ${look.height}`);
  assert.ok(look.titleInk > 100, `the title is drawn in the PNG (${look.titleInk} dark pixels)`);
  assert.ok(look.colour > 100, `the PNG has coloured data (${look.colour} pixels)`);
  const svg = files.svg.body.toString();
  const read = await page.evaluate((text) => {
    const doc = new DOMParser().parseFromString(text, 'image/svg+xml');
    const all = (sel) => [...doc.querySelectorAll(sel)];
    return {
      error: all('parsererror').length,
      root: doc.documentElement.localName,
      texts: all('text').map((t) => t.textContent),
      xLabel: doc.querySelector('text.x-label')?.textContent,
      yLabel: doc.querySelector('text.y-label')?.textContent,
      shapes: all('path, circle, rect, polygon, line').length,
      images: all('image').length,
    };
  }, svg);
  assert.equal(read.error, 0, 'the SVG parses');
  assert.equal(read.root, 'svg');
  assert.equal(read.images, 0, 'vector output, no picture inside');
  assert.ok(read.shapes > 10, `${read.shapes} vector shapes`);
  assert.ok(read.texts.includes(title), `the SVG's title: ${read.texts[0]}`);
  assert.equal(read.xLabel, xLabel);
  assert.equal(read.yLabel, yLabel);
  const csv = files.csv.body.toString();
  const lines = csv.trim().split(/\r?\n/);
  assert.equal(lines[0], columns.map((c) => (/[",]/.test(c) ? `"${c}"` : c)).join(','));
  assert.ok(lines.length - 1 >= minRows, `${lines.length - 1} CSV rows`);
  saveFile(`export-${name}.png`, png);
  saveFile(`export-${name}.svg`, files.svg.body);
  return { png, svg, csv };
}
