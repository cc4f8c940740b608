// Your own plant in the dashboard (issue 21): the path's time slider on the robot (its pose as
// an arrow at its heading and its reference, at the recorded sample nearest the time chosen),
// the plant picker, the description editor with a broken expression (the error at that
// expression), the trailer's compare view (th1 and "trailer axle" in the legends, its path, the
// slider joining the trailer to the tractor), a study over the trailer mass, and a phone's width.
// The described-plant tests need a server with the plants API (GET /api/plants); against one
// without, they are skipped and say why.
import assert from 'node:assert/strict';
import { before, describe, test } from 'node:test';
import {
  PHONE,
  assertFiguresDrawn,
  assertNoHorizontalOverflow,
  browserSuite,
  downloadOf,
  figuresReady,
  screenshot,
  screenshotOf,
  waitForStudy,
} from './harness.mjs';

/** Moves the path's time slider to `t` (s) as a reader's drag does; resolves to its marks. */
async function slideTo(page, t) {
  const slider = page.locator('[data-path-time]');
  await slider.evaluate((el, value) => {
    el.value = String(value);
    el.dispatchEvent(new Event('input', { bubbles: true }));
  }, t);
  const holder = page.locator('.path-time');
  return {
    t: Number(await holder.getAttribute('data-t')),
    marks: JSON.parse(await holder.getAttribute('data-marks')),
  };
}

/** The path canvas's pixels as one string, to tell whether a drawing changed. */
const pathPixels = (page) =>
  page.$eval('[data-figure="fig5"] canvas', (c) => c.toDataURL());

/** Values of `channels` of run `id` at the recorded sample nearest `t`, from the API. */
async function sampleAt(server, id, channels, t) {
  const res = await server.get(
    `/api/runs/${id}/series?channels=${channels.join(',')}&t0=${t - 0.01}&t1=${t + 0.01}`,
  );
  const ts = res.data[0];
  let k = 0;
  for (let i = 1; i < ts.length; i++) if (Math.abs(ts[i] - t) < Math.abs(ts[k] - t)) k = i;
  return Object.fromEntries(res.columns.map((c, i) => [c, res.data[i][k]]));
}

/** New run with the trailer picked, then "Your own": the editor holds the trailer's description. */
async function openOwnFromTrailer(page, server) {
  await page.goto(`${server.base}/new`);
  const picker = page.locator('[data-plant-picker]');
  await picker.locator('option[value="tractor-trailer"]').waitFor({ state: 'attached' });
  await picker.selectOption('tractor-trailer');
  await page.locator('table.parameter-table').waitFor();
  await picker.selectOption('#own');
}

describe('your own plant', () => {
  let server;
  let page;
  let watcher;
  let plants = null;

  const suite = browserSuite({}, (p, w) => {
    page = p;
    watcher = w;
  });
  before(async () => {
    ({ server } = suite);
    const res = await server.api('/api/plants');
    plants = res.status === 200 ? res.body.plants : null;
  });
  /** A test of described plants: skipped, saying why, on a server without the plants API. */
  const withPlants = (fn) => async (t) => {
    if (!plants) {
      t.skip('this server has no plants API (GET /api/plants answers 404)');
      return;
    }
    await fn();
  };

  test('the robot: the path slider marks the pose (an arrow at its heading) and its reference at the time chosen', async () => {
    const preset = await server.get('/api/presets/paper-cdc2022');
    const [run] = await server.runJob({ ...preset, controllers: [preset.controllers[0]] });
    assert.equal(run.status, 'succeeded', JSON.stringify(run.error));
    await page.goto(`${server.base}/runs/${run.id}`);
    await figuresReady(page);
    await assertFiguresDrawn(page, ['fig2', 'fig3', 'fig4', 'fig5', 'gains']);
    // The robot keeps the paper's titles and names.
    const fig4 = await page.locator('[data-figure="fig4"] h3').innerText();
    assert.equal(fig4, 'Fig. 4 — wheel torques τ');
    const slider = page.locator('[data-path-time]');
    // Over the time recorded: to the horizon, within one recording interval.
    const end = Number(await slider.getAttribute('max'));
    assert.ok(Math.abs(end - preset.simulation.duration) <= 1 / run.series.rate, `max ${end}`);
    // The actual path turns back to x < 0 (it ends at about (-1.3, 1.3)): the left part of the
    // plot holds much of its line, not only the end's diamond (a builder that merges points by
    // pixel column, assuming x sorted, drew x's running maximum and left it empty).
    const left = await page.$eval('[data-figure="fig5"] canvas', (c) => {
      const { data } = c.getContext('2d').getImageData(0, 0, Math.floor(c.width * 0.4), c.height);
      let n = 0;
      for (let i = 0; i < data.length; i += 4) {
        const [r, g, b] = [data[i], data[i + 1], data[i + 2]];
        if (b > 140 && r < 60 && g > 80 && g < 150) n++;
      }
      return n;
    });
    assert.ok(left > 250, `${left} pixels of the run's colour in the left 40 % of the path`);
    const before = await pathPixels(page);
    const { t, marks } = await slideTo(page, 1.5);
    assert.equal(t, 1.5);
    assert.notEqual(await pathPixels(page), before, 'moving the slider redraws the marks');
    const pose = marks.find((m) => m.kind === 'pose');
    const reference = marks.find((m) => m.kind === 'reference');
    assert.ok(pose && reference, JSON.stringify(marks));
    // The marks are the recorded samples nearest 1.5 s (the figure's data is decimated, so
    // within a recording interval of the run: the pose moves under 1 m/s).
    const channels = ['q.x', 'q.y', 'q.phi', 'q_d.x', 'q_d.y', 'q_d.phi'];
    const at = await sampleAt(server, run.id, channels, 1.5);
    const near = (a, b, tol, what) => assert.ok(Math.abs(a - b) <= tol, `${what}: ${a} vs ${b}`);
    near(pose.x, at['q.x'], 0.01, 'x');
    near(pose.y, at['q.y'], 0.01, 'y');
    near(pose.heading, at['q.phi'], 0.02, 'heading');
    near(reference.x, at['q_d.x'], 0.01, 'x_d');
    near(reference.heading, at['q_d.phi'], 0.02, 'heading_d');
    assert.deepEqual(pose.points, [], 'the robot declares no points');
    await screenshotOf(page.locator('[data-figure="fig5"]'), 'plants-robot-path-slider');
  });

  test('the plant picker lists the built-ins and your own; the trailer gives its parameter table and names', withPlants(async () => {
    await page.goto(`${server.base}/new`);
    const picker = page.locator('[data-plant-picker]');
    await picker.locator('option[value="tractor-trailer"]').waitFor({ state: 'attached' });
    const options = await picker.locator('option').evaluateAll((os) => os.map((o) => o.value));
    for (const p of plants) assert.ok(options.includes(p.name), `${p.name} in ${options}`);
    assert.ok(options.includes('#own'));
    await picker.selectOption('tractor-trailer');
    const table = page.locator('table.parameter-table[data-plant="tractor-trailer"]');
    await table.waitFor();
    const m1 = table.locator('tr[data-parameter="m1"]');
    assert.match(await m1.innerText(), /kg/);
    // The initial conditions are named after the trailer's coordinates.
    const q0 = await page.locator('[data-field="/initial/q"] .part span').allInnerTexts();
    assert.deepEqual(q0, ['x', 'y', 'th0', 'th1']);
    // An entry outside its range is marked, and blocks submitting.
    const mass = m1.locator('[data-pointer="/plant/parameters/m1"]');
    await mass.fill('-1');
    assert.equal(await mass.getAttribute('aria-invalid'), 'true');
    // The message is shown in the row (the nominal value has an error place of its own, empty).
    await m1.locator('.field-error', { hasText: /must be at least 0/ }).waitFor();
    assert.ok(await page.locator('button[type="submit"]').isDisabled());
    await screenshot(page, 'plants-picker-trailer');
  }));

  test('your own description: a broken expression is shown at that expression as you type', withPlants(async () => {
    await openOwnFromTrailer(page, server);
    const editor = page.locator('[data-plant-editor]');
    await editor.waitFor();
    await page.locator('[data-plant-report]').waitFor();
    watcher.allow(/HTTP 422 POST .*\/api\/plants\/check$|status of 422/);
    const text = await editor.inputValue();
    const doc = JSON.parse(text);
    doc.null_space[3][0] = 'sin(th0 - th1)/L1 + sinn(th0)';
    await editor.fill(JSON.stringify(doc, null, 2));
    const error = page.locator('.plant-error[data-pointer="/null_space/3/0"]');
    await error.waitFor();
    assert.match(await error.innerText(), /sinn/);
    // The excerpt is the line of that expression, with the caret under the unknown name.
    const excerpt = await error.locator('.plant-error-excerpt').innerText();
    const [line, caret] = excerpt.split('\n');
    assert.ok(line.includes('sinn(th0)'), line);
    assert.equal(caret.indexOf('^'), line.indexOf('sinn'), excerpt);
    await screenshot(page, 'plants-editor-error');
    // Mended, it passes again.
    doc.null_space[3][0] = 'sin(th0 - th1)/L1';
    await editor.fill(JSON.stringify(doc, null, 2));
    await page.locator('[data-plant-report]').waitFor();
    assert.equal(await page.locator('.plant-error').count(), 0);
  }));

  test("the trailer's compare view: th1 and the trailer axle in the legends, the trailer on the path and the slider", withPlants(async () => {
    const preset = await server.get('/api/presets/tractor-trailer');
    const runs = await server.runJob(preset);
    for (const run of runs) assert.equal(run.status, 'succeeded', JSON.stringify(run.error));
    await page.goto(`${server.base}/compare?runs=${runs.map((r) => r.id).join(',')}`);
    await figuresReady(page);
    await assertFiguresDrawn(page, ['fig2', 'fig3', 'fig4', 'fig5']);
    const fig2 = await page.locator('[data-figure="fig2"] [data-legend]').innerText();
    assert.match(fig2, /e_th1 \(rad\)/);
    const path = await page.locator('[data-figure="fig5"] [data-legend]').innerText();
    assert.match(path, /trailer axle/);
    const { marks } = await slideTo(page, 2);
    const poses = marks.filter((m) => m.kind === 'pose');
    assert.equal(poses.length, 2);
    for (const pose of poses) {
      assert.equal(pose.points.length, 1, 'the trailer axle joined to the tractor');
      // The drawbar: the axle L1 = 0.5 m behind the hitch (a = 0: on the tractor's axle).
      const [axle] = pose.points;
      assert.ok(Math.abs(Math.hypot(axle.x - pose.x, axle.y - pose.y) - 0.5) < 1e-6);
    }
    await screenshot(page, 'plants-trailer-compare');
  }));

  test('a robot run beside a trailer run: metrics side by side, the plants\' differences, channels overlaid where their names match; two versions of a description by what was edited', withPlants(async () => {
    const short = async (name, controllers = [0]) => {
      const preset = await server.get(`/api/presets/${name}`);
      return {
        ...preset,
        controllers: controllers.map((k) => preset.controllers[k]),
        simulation: { ...preset.simulation, duration: 1 },
      };
    };
    const [robot] = await server.runJob(await short('paper-cdc2022'));
    const [trailer] = await server.runJob(await short('tractor-trailer'));
    for (const run of [robot, trailer]) assert.equal(run.status, 'succeeded', JSON.stringify(run.error));
    const ids = `${robot.id},${trailer.id}`;
    // The server's table: the plant's type and model, each run's own parameters, "null" where
    // a run has no such field; the trailer's description is one row (its name), not its text.
    const { parameters } = await server.get(`/api/compare?runs=${ids}`);
    const row = (pointer) => parameters.find((p) => p.pointer === pointer)?.values;
    assert.deepEqual(row('/plant/type'), ['wmr', 'described']);
    assert.deepEqual(row('/plant/model'), [null, 'tractor-trailer']);
    assert.deepEqual(row('/plant/parameters/m1'), [null, 1.5]);
    assert.deepEqual(row('/plant/m'), [3, null]);
    assert.deepEqual(row('/initial/q/3'), [null, 0.5]);
    assert.deepEqual(parameters.filter((p) => p.pointer.startsWith('/plant/model/')), []);

    await page.goto(`${server.base}/compare?runs=${ids}`);
    await figuresReady(page);
    await assertFiguresDrawn(page, ['fig2', 'fig3', 'fig4', 'fig5']);
    // The metrics side by side: a column per run, each with its own number.
    const effort = await page.locator('table.metrics td[data-metric="effort"]').allInnerTexts();
    assert.equal(effort.length, 2);
    for (const text of effort) assert.ok(Number.isFinite(Number(text)), text);
    // The page's table shows the same rows, "—" where a run has no such field.
    const cells = (pointer) =>
      page.locator(`table.parameters tr[data-pointer="${pointer}"] td`).allInnerTexts();
    assert.deepEqual(await cells('/plant/type'), ['wmr', 'described']);
    assert.deepEqual(await cells('/plant/model'), ['—', 'tractor-trailer']);
    assert.deepEqual(await cells('/plant/parameters/m1'), ['—', '1.5']);
    assert.deepEqual(await cells('/plant/m'), ['3', '—']);
    // e_x is both plants' channel: one chart draws both runs, without a note. e_th1 is the
    // trailer's alone: its chart draws that run and says so, the robot's legend cell too.
    const fig2 = page.locator('[data-figure="fig2"]');
    assert.equal(await fig2.locator('.chart-note[data-only="e_q.x"]').count(), 0);
    assert.equal(
      await fig2.locator('.chart-note[data-only="e_q.th1"]').innerText(),
      `e_th1: only #${trailer.id} records it`,
    );
    assert.equal(
      await fig2.locator('.chart-note[data-only="e_q.phi"]').innerText(),
      `e_φ: only #${robot.id} records it`,
    );
    const legendRow = (id) => fig2.locator('[data-legend] tr[data-row]').nth(id === robot.id ? 0 : 1);
    const heads = await fig2.locator('[data-legend] thead th.value').allInnerTexts();
    const th1 = heads.indexOf('e_th1 (rad)');
    assert.ok(th1 >= 0, heads.join(' | '));
    const robotValues = await legendRow(robot.id).locator('td.value').allInnerTexts();
    assert.equal(robotValues[th1], 'not recorded');
    assert.equal(robotValues[heads.indexOf('e_x (m)')], '');
    // The exported data of the e_x chart holds both runs; that of e_th1 the trailer's alone.
    const series = async (column) => {
      const { body } = await downloadOf(
        page,
        fig2.locator(`.chart[data-column="${column}"] [data-export="csv"]`),
      );
      return new Set(body.toString().trim().split('\r\n').slice(1).map((l) => l.split(',')[0]));
    };
    assert.equal((await series('e_q.x')).size, 2);
    assert.deepEqual([...(await series('e_q.th1'))].map((t) => t.startsWith(`#${trailer.id} `)), [true]);
    await screenshot(page, 'plants-robot-trailer-compare');
    await page.setViewportSize(PHONE);
    await assertNoHorizontalOverflow(page);
    await screenshot(page, 'plants-robot-trailer-compare-phone');

    // Two versions of one description (your own trailer with the trailer's friction doubled):
    // the same name, and the one expression that differs as a row of its own.
    const scenario = await short('tractor-trailer');
    const description = await server.get('/api/plants/tractor-trailer');
    description.friction[3] = `2*${description.friction[3]}`;
    const [own] = await server.runJob({
      ...scenario,
      plant: { ...scenario.plant, model: description },
    });
    assert.equal(own.status, 'succeeded', JSON.stringify(own.error));
    const edited = await server.get(`/api/compare?runs=${trailer.id},${own.id}`);
    assert.deepEqual(
      edited.parameters.filter((p) => p.pointer.startsWith('/plant/model')),
      [{ pointer: '/plant/model/friction/3', values: ['ct*th1_dot', '2*ct*th1_dot'], differs: true }],
    );
    await page.goto(`${server.base}/compare?runs=${trailer.id},${own.id}`);
    await page.locator('table.parameters tr[data-pointer="/plant/model/friction/3"]').waitFor();
    assert.deepEqual(await cells('/plant/model/friction/3'), ['ct*th1_dot', '2*ct*th1_dot']);
  }));

  test("the assumption panel: M̄'s eigenvalue range and condition number, and the domain that ended a run", withPlants(async () => {
    const preset = await server.get('/api/presets/tractor-trailer');
    const [run] = await server.runJob({
      ...preset,
      controllers: [preset.controllers[0]],
      simulation: { ...preset.simulation, duration: 1 },
    });
    assert.equal(run.status, 'succeeded', JSON.stringify(run.error));
    const facts = async () => {
      const panel = page.locator('.assumptions');
      const keys = await panel.locator('dt').allInnerTexts();
      const values = await panel.locator('dd').allInnerTexts();
      return Object.fromEntries(keys.map((k, i) => [k, values[i]]));
    };
    /** `text` reads `x` as num() writes it: 4 significant digits. */
    const shows = (text, x) =>
      assert.ok(Math.abs(Number(text.replace('−', '-')) - x) <= 5e-4 * Math.abs(x), `${text} vs ${x}`);
    await page.goto(`${server.base}/runs/${run.id}`);
    await page.locator('.assumptions').waitFor();
    const a = run.assumptions;
    const shown = await facts();
    const [lo, hi] = shown['eigenvalues of M̄ seen (min … max)'].split(' … ');
    shows(lo, a.mbar_min_eigenvalue);
    shows(hi, a.mbar_max_eigenvalue);
    shows(shown['condition number of M̄ (max)'], a.mbar_condition);
    assert.ok(a.mbar_min_eigenvalue > 0 && a.mbar_condition >= 1, JSON.stringify(a));
    assert.equal(shown['domain that ended the run'], undefined);

    // A tight circle (radius 0.5 m = L1) with the trailer started 1.3 rad off the tractor's
    // heading: the double-stage controller does not feed the trailer back and the hitch angle
    // leaves the jack-knife domain |th0 - th1| <= 1.4 rad.
    const heading = Math.PI / 2;
    const [knife] = await server.runJob({
      ...preset,
      name: 'jack-knife',
      controllers: [preset.controllers[1]],
      reference: { ...preset.reference, radius: 0.5, initial: { th1: 0 } },
      initial: { ...preset.initial, q: [0.5, 0, heading, heading - 1.3] },
      simulation: { ...preset.simulation, duration: 2 },
    });
    assert.equal(knife.status, 'failed');
    assert.equal(knife.error.reason, 'domain', JSON.stringify(knife.error));
    await page.goto(`${server.base}/runs/${knife.id}`);
    await page.locator('.assumptions').waitFor();
    const ended = (await facts())['domain that ended the run'];
    assert.match(ended, /jack-knife/);
    const t = knife.error.t_reached;
    assert.ok(t > 0 && t < 2, String(t));
    const at = Number(ended.match(/at t = (\S+) s/)?.[1]);
    assert.ok(Math.abs(at - t) <= 1e-5 * t, `${ended} at ${t}`);
    await screenshotOf(page.locator('.assumptions'), 'plants-jack-knife-assumptions');
  }));

  test("the description editor names a check's sample point by the plant's coordinates", withPlants(async () => {
    await openOwnFromTrailer(page, server);
    await page.locator('[data-plant-report]').waitFor();
    const where = await page.locator('[data-report="checks"] td[data-key="at"]').allInnerTexts();
    const { checks } = await server.api('/api/plants/check', {
      method: 'POST',
      body: await server.get('/api/plants/tractor-trailer'),
    }).then((r) => r.body);
    assert.equal(where.length, checks.length);
    where.forEach((text, i) => {
      assert.match(
        text,
        /^point \d+: x = \S+, y = \S+, th0 = \S+, th1 = \S+; x_dot = \S+, y_dot = \S+, th0_dot = \S+, th1_dot = \S+$/,
      );
      assert.ok(text.startsWith(`point ${checks[i].at.point}: x = `), text);
    });
    assert.doesNotMatch(where.join('\n'), /[{}[\]]|object Object/);
    await screenshotOf(page.locator('[data-plant-report]'), 'plants-editor-report');
    // A check that fails names its point the same way: M is not positive definite for -T.
    watcher.allow(/HTTP 422 POST .*\/api\/plants\/check$|status of 422/);
    const editor = page.locator('[data-plant-editor]');
    const doc = JSON.parse(await editor.inputValue());
    doc.kinetic_energy = `-(${doc.kinetic_energy})`;
    await editor.fill(JSON.stringify(doc, null, 2));
    const error = page.locator('.plant-error[data-pointer="/kinetic_energy"]');
    await error.waitFor();
    assert.match(
      await error.innerText(),
      /M positive definite fails .* at x = 0, y = 0, th0 = 0, th1 = 0; x_dot = \S+, y_dot = 0, th0_dot = \S+, th1_dot = 0/,
    );
    await screenshotOf(page.locator('[data-plant-own]'), 'plants-editor-point-failure');
  }));

  test('a study over the trailer mass labels its axis with the name, unit and doc', withPlants(async () => {
    const study = await server.api('/api/studies', {
      method: 'POST',
      body: {
        name: 'trailer-mass',
        base: { preset: 'tractor-trailer' },
        design: { type: 'grid' },
        parameters: [{ pointer: '/plant/parameters/m1', values: [1, 1.5, 2] }],
      },
    });
    assert.equal(study.status, 202, JSON.stringify(study.body));
    const done = await waitForStudy(server, study.body.id);
    assert.equal(done.status, 'succeeded', JSON.stringify(done.error));
    await page.goto(`${server.base}/studies/${done.id}`);
    await page.locator('.study-view[data-ready="true"]').waitFor();
    const scatter = page.locator('.scatter[data-parameter="/plant/parameters/m1"]').first();
    await scatter.scrollIntoViewIfNeeded();
    await page.locator('.scatter[data-loaded="true"]').first().waitFor();
    // The axis is drawn on the canvas: its exported SVG carries the same label as text.
    const svg = await downloadOf(page, scatter.locator('[data-export="svg"]'));
    assert.match(svg.body.toString(), /m1 \(kg\), trailer mass/);
    await screenshot(page, 'plants-trailer-study');
  }));

  test('a phone (390 px): the run view with its slider and the New run page clip nothing', async () => {
    await page.setViewportSize(PHONE);
    const preset = await server.get('/api/presets/paper-cdc2022');
    const [run] = await server.runJob({
      ...preset,
      name: 'phone',
      controllers: [preset.controllers[1]],
      simulation: { ...preset.simulation, duration: 1 },
    });
    await page.goto(`${server.base}/runs/${run.id}`);
    await figuresReady(page);
    await assertNoHorizontalOverflow(page);
    const box = await page.locator('.path-time').boundingBox();
    assert.ok(box.x >= 0 && box.x + box.width <= PHONE.width, JSON.stringify(box));
    await screenshot(page, 'plants-phone-run');
    await page.goto(`${server.base}/new`);
    await page.locator('[data-plant-picker] option').first().waitFor({ state: 'attached' });
    await page.locator('.scenario-form fieldset').first().waitFor();
    await assertNoHorizontalOverflow(page);
    await screenshot(page, 'plants-phone-new');
  });
});
