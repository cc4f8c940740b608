// Reading the figures and tables as a control engineer: sixteen runs compared at 1400x900 and
// on a phone (one legend per figure with the values under the cursor, a palette that keeps 20
// runs apart for colour-blind readers too, each desired path in its run's colour, tables with
// sticky first columns and wrapped descriptions), runs that ended early or cover other
// horizons, deleted runs, the double-stage controller's Assumption 2, timings, settling
// tolerances, a single run, loading indicators and a run of a single sample.
import assert from 'node:assert/strict';
import { before, describe, test } from 'node:test';
import {
  PHONE,
  assertNoHorizontalOverflow,
  figuresReady,
  paperChecked,
  screenshot,
  screenshotOf,
  browserSuite,
  divergingScenario,
} from './harness.mjs';

const WIDE = { width: 1400, height: 900 };
const LONG_DESCRIPTION =
  'Gain sweep of the proposed controller around the paper values, with the circle radius ' +
  'changed as well, so that every pair of runs follows a desired path of its own';

// Colour vision deficiencies, simulated as Machado, Oliveira and Fernandes (2009) do at
// severity 1 on linear RGB; distances are CIE76 differences in CIELAB.
const VISION = {
  normal: [
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1],
  ],
  protanopia: [
    [0.152286, 1.052583, -0.204868],
    [0.114503, 0.786281, 0.099216],
    [-0.003882, -0.048116, 1.051998],
  ],
  deuteranopia: [
    [0.367322, 0.860646, -0.227968],
    [0.280085, 0.672501, 0.047413],
    [-0.01182, 0.04294, 0.968881],
  ],
  tritanopia: [
    [1.255528, -0.076749, -0.178779],
    [-0.078411, 0.930809, 0.147602],
    [0.004733, 0.691367, 0.3039],
  ],
};

function labAs(hex, vision) {
  const lin = [1, 3, 5].map((i) => {
    const c = parseInt(hex.slice(i, i + 2), 16) / 255;
    return c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4;
  });
  const [r, g, b] = VISION[vision].map((row) =>
    Math.min(
      1,
      Math.max(
        0,
        row.reduce((s, m, k) => s + m * lin[k], 0),
      ),
    ),
  );
  const f = (t) => (t > 0.008856 ? Math.cbrt(t) : 7.787 * t + 16 / 116);
  const x = f((0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047);
  const y = f(0.2126 * r + 0.7152 * g + 0.0722 * b);
  const z = f((0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883);
  return [116 * y - 16, 500 * (x - y), 200 * (y - z)];
}

const deltaE = (a, b) => Math.hypot(...a.map((v, i) => v - b[i]));

describe('reading figures and tables', () => {
  let server;
  let page;
  let watcher;
  let preset;
  let paper; // [single, double], the paper preset as it is
  let failed; // RK4 at h = 2e-3: diverges at about 0.09 s of 4 s
  let sweep; // 16 runs of 1 s, 8 jobs of both controllers, each job with its own circle
  let single; // a run that recorded one sample

  const suite = browserSuite({}, (p, w) => {
    page = p;
    watcher = w;
  });
  before(async () => {
    ({ server } = suite);
    preset = await server.get('/api/presets/paper-cdc2022');
    paper = await server.runJob(preset);
    [failed] = await server.runJob(divergingScenario(preset));
    assert.equal(failed.status, 'failed');
    sweep = [];
    for (let j = 0; j < 8; j++) {
      const [ss, ds] = preset.controllers;
      sweep.push(
        ...(await server.runJob({
          ...preset,
          name: `sweep-${j}`,
          description: `${LONG_DESCRIPTION} (${j}).`,
          reference: { ...preset.reference, radius: 2 + 0.25 * j },
          controllers: [
            { ...ss, K: [14.5 + j, 145] },
            { ...ds, k: [0.4 + 0.05 * j, 0.2, 2] },
          ],
          simulation: { ...preset.simulation, duration: 1, record_rate: 200, metrics_rate: 1000 },
        })),
      );
    }
    [single] = await server.runJob({
      ...preset,
      name: 'one-sample',
      controllers: [preset.controllers[0]],
      simulation: { ...preset.simulation, duration: 0.0005 },
    });
    assert.equal(single.series.rows, 1);
  });

  const compare = async (runs) => {
    await page.goto(`${server.base}/compare?runs=${runs.map((r) => r.id).join(',')}`);
    await figuresReady(page);
    await page.locator('table.metrics').waitFor();
  };

  test('20 runs get distinct styles whose colours stay apart for colour-blind readers', async () => {
    await page.goto(`${server.base}/`);
    const styles = await page.evaluate(async () => {
      const { runStyle } = await import('/js/colors.js');
      return Array.from({ length: 20 }, (_, i) => runStyle(i));
    });
    const keys = styles.map((s) => `${s.color} ${s.dash.join(',')}`);
    assert.equal(new Set(keys).size, 20, keys.join(' | '));
    // Lines with the same dash pattern are told apart by colour alone: under every kind of
    // colour vision their colours differ clearly, and each stands out from the white page.
    const byDash = new Map();
    for (const s of styles) byDash.set(s.dash.join(), [...(byDash.get(s.dash.join()) ?? []), s]);
    for (const vision of Object.keys(VISION)) {
      for (const group of byDash.values()) {
        for (const [i, a] of group.entries()) {
          assert.ok(deltaE(labAs(a.color, vision), labAs('#ffffff', vision)) > 30, a.color);
          for (const b of group.slice(i + 1)) {
            const d = deltaE(labAs(a.color, vision), labAs(b.color, vision));
            assert.ok(d > 15, `${a.color} and ${b.color} under ${vision}: ΔE ${d.toFixed(1)}`);
          }
        }
      }
    }
  });

  test('16 runs at 1400x900: one legend per figure, with the values under the cursor', async () => {
    await page.setViewportSize(WIDE);
    await compare(sweep);
    const legends = page.locator('.figures [data-legend]');
    assert.equal(await legends.count(), 6, 'five time figures and the path');
    const fig2 = page.locator('[data-figure="fig2"]');
    assert.equal(await fig2.locator('[data-legend]').count(), 1);
    assert.equal(await fig2.locator('.legend tbody tr').count(), 16);
    // Beside each other where there is room: the legend of 16 runs is lower than its charts.
    const [legendBox, chartBox] = [
      await fig2.locator('[data-legend]').boundingBox(),
      await fig2.locator('.chart').first().boundingBox(),
    ];
    assert.ok(legendBox.height < chartBox.height, `legend ${legendBox.height} px high`);
    assert.equal(await page.locator('.u-legend').count(), 0, 'no legend per chart');
    // Each legend row draws its run's style: 16 different ones.
    const swatches = await fig2.locator('.legend tbody .swatch').evaluateAll((svgs) =>
      svgs.map((s) => {
        const line = s.querySelector('line');
        return `${line.getAttribute('stroke')} ${line.getAttribute('stroke-dasharray') ?? ''}`;
      }),
    );
    assert.equal(new Set(swatches).size, 16, swatches.join(' | '));

    const over = fig2.locator('.u-over').first();
    const box = await over.boundingBox();
    await page.mouse.move(box.x + 0.37 * box.width, box.y + box.height / 2);
    const cursor = fig2.locator('.legend-cursor').first();
    await page.waitForFunction((el) => /^t = /.test(el.textContent), await cursor.elementHandle());
    const t = Number((await cursor.innerText()).match(/t = ([\d.]+) s/)[1]);
    assert.ok(t > 0.3 && t < 0.45, `cursor at t = ${t}`);
    const values = await fig2
      .locator('.legend tbody tr')
      .evaluateAll((rows) =>
        rows.map((r) => [...r.querySelectorAll('td')].map((td) => td.textContent)),
      );
    for (const row of values) for (const v of row) assert.match(v, /^-?\d/, JSON.stringify(values));
    // The values are the runs' own samples at that time, formatted as everywhere else.
    for (const [k, run] of [sweep[0], sweep[9]].map((r) => [sweep.indexOf(r), r])) {
      const s = await server.get(`/api/runs/${run.id}/series?channels=e_q&t0=${t}&t1=${t}`);
      const expected = await page.evaluate(
        async (xs) => {
          const { num } = await import('/js/format.js');
          return xs.map((x) => num(x));
        },
        s.data.slice(1).map((column) => column[0]),
      );
      assert.deepEqual(values[k], expected, `run #${run.id} at t = ${t}`);
    }
    // The other figures follow the same cursor.
    assert.match(
      await page.locator('[data-figure="fig4"] .legend-cursor').first().innerText(),
      /^t = /,
    );
    await screenshot(page, 'compare-16');

    // Pressing a name hides that run in the figure's charts (and says so).
    const name = fig2.locator('.legend tbody tr').first().locator('button');
    await name.click();
    assert.equal(await name.getAttribute('aria-pressed'), 'false');
    await name.click();
    assert.equal(await name.getAttribute('aria-pressed'), 'true');
  });

  test('each desired path is drawn in the colour of its first run', async () => {
    await page.setViewportSize(WIDE);
    await compare(sweep);
    const fig5 = page.locator('[data-figure="fig5"]');
    const rows = await fig5.locator('.legend li').evaluateAll((items) =>
      items.map((li) => ({
        text: li.innerText,
        color: li.querySelector('line').getAttribute('stroke'),
      })),
    );
    const references = rows.filter((r) => r.text.startsWith('desired path'));
    assert.equal(references.length, 8, 'one per job');
    const styles = await page.evaluate(async () => {
      const { runStyle } = await import('/js/colors.js');
      return Array.from({ length: 16 }, (_, i) => runStyle(i));
    });
    references.forEach((r, j) => {
      const [a, b] = [sweep[2 * j], sweep[2 * j + 1]];
      assert.equal(r.text, `desired path of #${a.id}, #${b.id}`);
      assert.equal(r.color, styles[2 * j].light, 'the lighter colour of its first run');
    });
    // And drawn in it: pixels of each reference colour on the canvas.
    const counts = await fig5.locator('canvas').evaluate(
      (c, colors) => {
        const { data } = c.getContext('2d').getImageData(0, 0, c.width, c.height);
        const rgb = colors.map((hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16)));
        const n = colors.map(() => 0);
        for (let p = 0; p < data.length; p += 4) {
          rgb.forEach(([r, g, b], k) => {
            if (Math.abs(data[p] - r) + Math.abs(data[p + 1] - g) + Math.abs(data[p + 2] - b) < 12)
              n[k]++;
          });
        }
        return n;
      },
      [...new Set(references.map((r) => r.color))],
    );
    for (const n of counts) assert.ok(n > 200, `reference pixels: ${counts}`);
    await screenshotOf(fig5, 'compare-16-path');
  });

  test('the tables keep their first column in view and wrap long values', async () => {
    await page.setViewportSize(WIDE);
    // Five runs with long descriptions fit 1400 px: no sideways scrolling.
    await compare(sweep.slice(0, 5));
    await page.check('input[name="all-parameters"]');
    for (const table of ['metrics', 'parameters']) {
      const { scroll, client } = await page
        .locator(`table[data-table="${table}"]`)
        .locator('xpath=..')
        .evaluate((el) => ({ scroll: el.scrollWidth, client: el.clientWidth }));
      assert.ok(scroll <= client, `${table} of 5 runs: ${scroll} px in ${client} px`);
    }
    await screenshotOf(page.locator('table.parameters'), 'compare-5-parameters');
    // Sixteen do not: the first column stays in view.
    await compare(sweep);
    await page.check('input[name="all-parameters"]');
    for (const table of ['metrics', 'parameters']) {
      const wrap = page.locator(`table[data-table="${table}"]`).locator('xpath=..');
      const scrolled = await wrap.evaluate((el) => {
        el.scrollLeft = el.scrollWidth;
        return el.scrollLeft;
      });
      assert.ok(scrolled > 0, `${table} scrolls sideways at 16 runs`);
      const wrapBox = await wrap.boundingBox();
      const first = await page
        .locator(`table[data-table="${table}"] tbody th`)
        .first()
        .boundingBox();
      assert.ok(
        Math.abs(first.x - wrapBox.x) < 2,
        `${table}: first column at ${first.x}, not ${wrapBox.x}`,
      );
    }
    const description = page.locator('table.parameters tr[data-pointer="/description"] td').first();
    const { width, height, line } = await description.evaluate((td) => ({
      width: td.getBoundingClientRect().width,
      height: td.getBoundingClientRect().height,
      line: parseFloat(getComputedStyle(td).lineHeight) || 16,
    }));
    assert.ok(width < 300, `description cell ${width} px wide`);
    assert.ok(height > 3 * line, `description wrapped (${height} px high)`);
    await screenshotOf(page.locator('table.parameters'), 'compare-16-parameters');
  });

  test('on a phone: 16 runs fit the width, and the paper comparison needs no sideways scroll', async () => {
    await page.setViewportSize(PHONE);
    await compare(sweep);
    await assertNoHorizontalOverflow(page);
    await screenshot(page, 'compare-16-phone');
    // Each row's name stays in view while its values scroll sideways.
    const wrap = page.locator('table.metrics').locator('xpath=..');
    await wrap.evaluate((el) => {
      el.scrollLeft = el.scrollWidth;
    });
    const wrapBox = await wrap.boundingBox();
    for (const th of await page.locator('table.metrics tbody th').all()) {
      const box = await th.boundingBox();
      assert.ok(
        box.x >= wrapBox.x - 1 && box.x < wrapBox.x + 20,
        `${await th.innerText()} at ${box.x}`,
      );
    }
    await screenshotOf(page.locator('table.metrics'), 'compare-16-phone-metrics-scrolled');
    await compare(paper);
    await paperChecked(page);
    assert.equal(await page.locator('th.paper').count(), 2);
    for (const sel of ['table.metrics', 'table.parameters', '[data-figure="fig2"] table.legend']) {
      const { scroll, client } = await page
        .locator(sel)
        .locator('xpath=..')
        .evaluate((el) => ({ scroll: el.scrollWidth, client: el.clientWidth }));
      assert.ok(scroll <= client, `${sel}: ${scroll} px in ${client} px`);
    }
    // Every number of the assumption report is inside its card.
    for (const dd of await page.locator('.assumptions dd').all()) {
      const { right, cardRight, scroll, client } = await dd.evaluate((el) => ({
        right: el.getBoundingClientRect().right,
        cardRight: el.closest('.card').getBoundingClientRect().right,
        scroll: el.scrollWidth,
        client: el.clientWidth,
      }));
      assert.ok(right <= cardRight && scroll <= client, await dd.innerText());
    }
    await screenshot(page, 'compare-paper-phone-tables');
  });

  test('runs that ended early are marked with the time they cover; horizons are shown', async () => {
    await page.setViewportSize(WIDE);
    await compare([paper[0], failed, sweep[0]]);
    const t = Number(failed.error.t_reached.toPrecision(4));
    assert.equal(
      await page.locator(`[data-coverage="${failed.id}"]`).innerText(),
      `0–${t} s of 4 s`,
    );
    assert.equal(await page.locator(`[data-coverage="${sweep[0].id}"]`).innerText(), '0–1 s');
    const cell = (id, metric) =>
      page.locator(`table.metrics td[data-run="${id}"][data-metric="${metric}"]`);
    assert.equal(await cell(failed.id, 'horizon').innerText(), `0–${t} s of 4 s`);
    assert.equal(await cell(paper[0].id, 'horizon').innerText(), '0–4 s');
    for (const metric of ['table1.tau', 'tau.max', 'effort']) {
      assert.match(await cell(failed.id, metric).getAttribute('class'), /partial/);
      assert.equal(await cell(paper[0].id, metric).getAttribute('class'), null);
    }
    assert.match(
      await page.locator(`table.metrics th[data-run="${failed.id}"] .partial-badge`).innerText(),
      new RegExp(`failed: covers 0–${t} s of 4 s`),
    );
    assert.match(
      await page.locator('[data-note="partial"]').innerText(),
      new RegExp(`#${failed.id} ended early`),
    );
    assert.match(
      await page.locator('[data-note="horizons"]').innerText(),
      /different horizons \(4 s, 1 s\)/,
    );
    await screenshotOf(
      page.locator('section.card', { hasText: 'Metrics' }).first(),
      'compare-partial-metrics',
    );
    await screenshot(page, 'compare-partial');
  });

  test('a run deleted while its page is open, and compare links naming deleted runs', async () => {
    watcher.allow(/HTTP 404 GET .*\/api\/(runs\/\d+|compare\?.*)$|status of 404/);
    const job = await server.api('/api/runs', {
      method: 'POST',
      body: {
        ...preset,
        name: 'deleted-while-open',
        controllers: [preset.controllers[0]],
        // RK4 at h = 2 us: 10 million steps, several seconds of running however fast the
        // engine, so that the page opens while the run runs (it is deleted before it ends).
        simulation: { ...preset.simulation, duration: 20, integrator: 'rk4', dt: 2e-6 },
      },
    });
    const [id] = job.body.run_ids;
    await page.goto(`${server.base}/runs/${id}`);
    await page.locator('.subtitle [data-status="running"]').waitFor({ timeout: 60000 });
    assert.equal((await server.api(`/api/runs/${id}`, { method: 'DELETE' })).status, 204);
    await page.locator('h1', { hasText: `Run #${id} does not exist` }).waitFor();
    assert.equal(await page.getByRole('button', { name: 'Cancel' }).count(), 0);
    assert.equal(await page.getByRole('button', { name: 'Delete' }).count(), 0);
    assert.equal(await page.locator('progress, .badge').count(), 0, 'no status left');
    await screenshot(page, 'run-deleted');

    await page.goto(`${server.base}/compare?runs=${paper[0].id},${id},${paper[1].id}`);
    await figuresReady(page);
    assert.match(
      await page.locator(`[data-gone="${id}"]`).innerText(),
      new RegExp(`Run #${id} does not exist`),
    );
    assert.deepEqual(
      await page.$$eval('.run-list li', (lis) => lis.map((li) => Number(li.dataset.run))),
      paper.map((r) => r.id),
    );
    assert.equal(await page.locator('h1').innerText(), 'Compare 2 runs');
    await screenshot(page, 'compare-with-deleted');

    await page.goto(`${server.base}/compare?runs=${id}`);
    await page.locator('.empty', { hasText: 'None of these runs exist' }).waitFor();
  });

  test('the run view: Assumption 2 of the double-stage, timings, settling tolerances', async () => {
    await page.setViewportSize(WIDE);
    await page.goto(`${server.base}/runs/${paper[1].id}`);
    await figuresReady(page);
    const facts = async (sel) =>
      Object.fromEntries(
        await page.$$eval(`${sel} dt`, (dts) =>
          dts.map((dt) => [dt.innerText, dt.nextElementSibling.innerText]),
        ),
      );
    const assumptions = await facts('.assumptions');
    assert.equal(assumptions['Assumption 2 (|T| ≤ T̄ < 1)'], 'not applicable (no T̄)');
    assert.match(assumptions['T̄ (the controller’s bound)'], /none/);

    const timings = await facts('[data-facts="timings"]');
    assert.match(timings.created, /\d:\d\d:\d\d/, 'to the second');
    assert.match(timings.started, /\d:\d\d:\d\d\.\d{3}/, 'a short run: to the millisecond');
    assert.match(timings.finished, /\d:\d\d:\d\d\.\d{3}/);
    assert.match(timings['time running (wall clock)'], /^\d+ ms$/);
    assert.equal(timings['simulated time'], '0–4 s');

    const rows = await page.$$eval('table.metrics tbody th[scope="row"]', (ths) =>
      ths.map((th) => th.innerText),
    );
    assert.equal(
      rows.filter((r) => r === 'settling time into |·| ≤ 0.05 (s)').length,
      2,
      rows.join(),
    );
    assert.equal(await page.locator('[data-metric="tau.settling_time"]').count(), 0, 'none for τ');
    assert.equal(await page.locator('[data-metric="e_q.settling_time"]').count(), 1);
    await screenshot(page, 'run-double-stage');

    await page.setViewportSize(PHONE);
    await assertNoHorizontalOverflow(page);
    await screenshotOf(page.locator('.columns'), 'run-facts-phone');
  });

  test('a single run: its compare view says so and lists its parameters', async () => {
    await compare([paper[0]]);
    assert.equal(await page.locator('h1').innerText(), 'One run');
    const text = await page.locator('main').innerText();
    assert.doesNotMatch(text, /Compare 1 runs|These runs have the same parameters/);
    assert.ok((await page.locator('table.parameters tbody tr[data-pointer]').count()) > 30);
    assert.equal(await page.locator('input[name="all-parameters"]').count(), 0);
  });

  test('every chart shows that it is loading until its data arrives', async () => {
    const held = [];
    let released = false;
    await page.route(/\/api\/runs\/\d+\/series\?/, (route) =>
      released ? route.continue() : held.push(route),
    );
    await page.goto(`${server.base}/runs/${paper[0].id}`);
    await page.waitForFunction(() => {
      const charts = document.querySelectorAll('.figures .chart');
      return charts.length > 0 && [...charts].every((c) => c.querySelector('.loading'));
    });
    const figures = await page.$$eval('.figures [data-figure]', (fs) =>
      fs.map((f) => [f.dataset.figure, f.querySelectorAll('.chart > .loading').length]),
    );
    assert.deepEqual(
      figures.map(([f]) => f),
      ['fig2', 'fig3', 'fig4', 'fig5', 'gains', 'xi'],
    );
    for (const [f, n] of figures) assert.ok(n > 0, `${f} shows it is loading`);
    await screenshot(page, 'run-loading');
    released = true;
    await Promise.all(held.map((route) => route.continue()));
    await figuresReady(page);
    assert.equal(await page.locator('.loading').count(), 0);
  });

  test('a run of a single sample gets a time axis of its own scale', async () => {
    await page.goto(`${server.base}/runs/${single.id}`);
    await figuresReady(page);
    const ranges = await page.$$eval('.figures .chart[data-x-range]', (cs) =>
      cs.map((c) => c.dataset.xRange.split(',').map(Number)),
    );
    assert.equal(ranges.length, 12, 'every time chart');
    for (const [t0, t1] of ranges) {
      assert.ok(t0 === 0 && t1 > 0 && t1 <= 0.01, `time axis [${t0}, ${t1}] s`);
    }
    await screenshotOf(page.locator('[data-figure="fig2"]'), 'run-one-sample');
  });
});
