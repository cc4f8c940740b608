// Shared set-up of the browser tests: a real `nonholo serve` on a free port with a temporary
// database, Debian's Chromium driven by playwright-core with a fresh profile, a watcher that
// collects console errors and failed requests, and screenshots under tests/web/screenshots/.
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { once } from 'node:events';
import { mkdirSync, mkdtempSync, rmSync } from 'node:fs';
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
