// The loop of gain tuning on the New run page: an edited paper scenario is named as such and
// shown without the paper's Table I, the draft survives a submit and Back (and a reload), "Edit
// as new run" on run and compare views, fields for the true plant and the disturbance's
// frequency and phase, number fields that refuse "1e" and "2,5", and a JSON editor that
// explains `null` and forgets a rejected submission's errors once the JSON is replaced.
import assert from 'node:assert/strict';
import { before, describe, test } from 'node:test';
import {
  PHONE,
  assertNoHorizontalOverflow,
  paperChecked,
  screenshot,
  browserSuite,
} from './harness.mjs';

describe('editing runs', () => {
  let server;
  let page;
  let watcher;
  let preset;
  let paper; // [single, double] of the paper preset as it is

  const suite = browserSuite({}, (p, w) => {
    page = p;
    watcher = w;
  });
  before(async () => {
    ({ server } = suite);
    preset = await server.get('/api/presets/paper-cdc2022');
    paper = await server.runJob(preset);
  });

  const field = (pointer) => page.locator(`[data-pointer="${pointer}"]`);
  const submit = () => page.getByRole('button', { name: 'Run simulation' });
  const raw = () => page.locator('textarea.raw-json');
  const rawDoc = async () => JSON.parse(await raw().inputValue());

  async function openNewRun(query = '?preset=paper-cdc2022') {
    await page.goto(`${server.base}/new${query}`);
    await page.waitForFunction(() => document.querySelector('[data-pointer="/name"]')?.value);
  }

  /** The ids of the compare view the page is on, once its runs have ended. */
  async function comparedRuns(count) {
    await page.waitForURL(/\/compare\?runs=/);
    const ids = new URL(page.url()).searchParams.get('runs').split(',').map(Number);
    assert.equal(ids.length, count, page.url());
    await page.waitForFunction(
      (n) => document.querySelectorAll('.run-list [data-status="succeeded"]').length === n,
      count,
      { timeout: 120000 },
    );
    await page.locator('table.metrics').waitFor();
    return ids;
  }

  test("the form's units, allowed values and tooltips are /api/scenario-fields'", async () => {
    await openNewRun();
    const served = new Map(
      (await server.get('/api/scenario-fields?preset=paper-cdc2022')).map((f) => [f.pointer, f]),
    );
    /** The unit, the values allowed and the tooltip a reader sees for a number field. */
    const shown = async (holder, pointer) => {
      const input = field(pointer);
      await page.waitForFunction(
        (p) => document.querySelector(`[data-pointer="${p}"][data-allowed]`),
        pointer,
      );
      const label = page.locator(`[data-field="${holder}"] > .field-label`);
      return {
        unit: await label.evaluate((el) => el.querySelector('.unit')?.textContent.trim() ?? ''),
        allowed: await input.getAttribute('data-allowed'),
        title: await input.getAttribute('title'),
      };
    };
    for (const [holder, pointer] of [
      ['/plant/m', '/plant/m'],
      ['/nominal/R', '/nominal/R'],
      ['/simulation/duration', '/simulation/duration'],
      ['/reference/rate', '/reference/rate'],
      ['/controllers/0/Tbar', '/controllers/0/Tbar'],
    ]) {
      const f = served.get(pointer);
      const got = await shown(holder, pointer);
      assert.equal(got.unit, f.unit === '1' ? '' : `(${f.unit})`, pointer);
      assert.equal(got.allowed, f.allowed.text, pointer);
      assert.equal(got.title, f.description, pointer);
    }
    // A vector: the units of its entries, each entry's allowed values.
    const friction = await shown('/plant/friction', '/plant/friction/2');
    assert.equal(
      friction.unit,
      `(${[0, 1, 2].map((i) => served.get(`/plant/friction/${i}`).unit).join(', ')})`,
    );
    assert.equal(friction.allowed, served.get('/plant/friction/2').allowed.text);
    await screenshot(page, 'new-run-field-facts');
    // Another shape's fields take that shape's facts.
    await page.selectOption('[data-pointer="/reference/type"]', 'line');
    const line = new Map(
      (
        await server.api('/api/scenario-fields', {
          method: 'POST',
          body: { ...preset, reference: { type: 'line' } },
        })
      ).body.map((f) => [f.pointer, f]),
    );
    const speed = await shown('/reference/speed', '/reference/speed');
    assert.equal(speed.unit, `(${line.get('/reference/speed').unit})`);
    assert.equal(speed.allowed, line.get('/reference/speed').allowed.text);
  });

  test('an edited paper scenario is named "(edited)" and shown without the paper column', async () => {
    await openNewRun();
    assert.equal(await field('/name').inputValue(), 'paper-cdc2022');
    await field('/simulation/duration').fill('0.5');
    assert.equal(await field('/name').inputValue(), 'paper-cdc2022 (edited)');
    await field('/simulation/duration').fill('4');
    assert.equal(await field('/name').inputValue(), 'paper-cdc2022', 'back to the paper');
    await field('/controllers/0/K/0').fill('20');
    await field('/simulation/duration').fill('0.5');
    assert.equal((await rawDoc()).name, 'paper-cdc2022 (edited)');
    await submit().click();
    const ids = await comparedRuns(2);
    for (const id of ids) {
      assert.equal((await server.get(`/api/runs/${id}`)).name, 'paper-cdc2022 (edited)');
    }
    await paperChecked(page);
    assert.equal(await page.locator('th.paper').count(), 0, 'no paper column beside edited runs');
    await screenshot(page, 'compare-edited');

    // A run named like the paper but with other numbers gets no paper column either.
    const [impostor] = await server.runJob({
      ...preset,
      controllers: [preset.controllers[0]],
      simulation: { ...preset.simulation, duration: 0.5 },
    });
    assert.equal(impostor.name, 'paper-cdc2022');
    await page.goto(`${server.base}/compare?runs=${impostor.id},${paper.map((r) => r.id)}`);
    await paperChecked(page);
    const papered = await page.$$eval('table.metrics thead th', (ths) =>
      ths.map((th) => (th.classList.contains('paper') ? 'paper' : th.dataset.run)),
    );
    assert.deepEqual(papered.slice(1), [
      String(impostor.id),
      String(paper[0].id),
      'paper',
      String(paper[1].id),
      'paper',
    ]);
  });

  test('the draft survives a submit and Back, and a reload', async () => {
    await openNewRun();
    await field('/name').fill('tuning-K');
    await field('/controllers/0/K/0').fill('21');
    await field('/simulation/duration').fill('0.3');
    await page.uncheck('[data-include="1"]');
    await submit().click();
    await comparedRuns(1);
    await page.goBack();
    await page.waitForURL(/\/new/);
    await page.waitForFunction(
      () => document.querySelector('[data-pointer="/name"]')?.value === 'tuning-K',
    );
    assert.equal(await field('/controllers/0/K/0').inputValue(), '21');
    assert.equal(await field('/simulation/duration').inputValue(), '0.3');
    assert.equal(await page.isChecked('[data-include="1"]'), false);
    assert.equal((await rawDoc()).controllers.length, 1);
    await page.reload();
    await page.waitForFunction(
      () => document.querySelector('[data-pointer="/name"]')?.value === 'tuning-K',
    );
    assert.equal(await field('/controllers/0/K/0').inputValue(), '21');
    // A fresh New run starts from the preset again.
    await page.getByRole('navigation').getByRole('link', { name: 'New run' }).click();
    await page.waitForFunction(
      () => document.querySelector('[data-pointer="/name"]')?.value === 'paper-cdc2022',
    );
  });

  test('"Edit as new run" from a compare view and a run view: change a gain, rerun, compare', async () => {
    const [single, double] = paper.map((r) => r.id);
    await page.goto(`${server.base}/compare?runs=${single},${double}`);
    await page.locator('table.metrics').waitFor();
    const edit = page.locator(`.run-list [data-run="${single}"] [data-action="edit"]`);
    assert.equal(
      await edit.getAttribute('href'),
      `/new?from=${single}&compare=${single},${double}`,
    );
    await edit.click();
    await page.waitForFunction(
      () => document.querySelector('[data-pointer="/name"]')?.value === 'paper-cdc2022',
    );
    assert.equal(await field('/controllers/0/K/0').inputValue(), '14.5');
    assert.equal(await page.isChecked('[data-include="0"]'), true);
    assert.equal(await page.isChecked('[data-include="1"]'), false, 'only its controller');
    assert.deepEqual(
      (await rawDoc()).controllers.map((c) => c.type),
      ['single_stage'],
    );
    await field('/controllers/0/K/0').fill('29');
    await field('/simulation/duration').fill('1');
    assert.equal(await field('/name').inputValue(), 'paper-cdc2022 (edited)');
    await screenshot(page, 'new-run-from-run');
    await submit().click();
    const ids = await comparedRuns(3);
    assert.deepEqual(ids.slice(0, 2), [single, double], 'the new run beside the two it came from');
    const made = await server.get(`/api/runs/${ids[2]}`);
    assert.equal(made.scenario.controllers[0].K[0], 29);
    assert.equal(made.scenario.controllers.length, 1);

    await page.goto(`${server.base}/runs/${double}`);
    const fromRun = page.locator('[data-action="edit"]');
    assert.equal(await fromRun.getAttribute('href'), `/new?from=${double}&compare=${double}`);
    await fromRun.click();
    await page.waitForFunction(() => document.querySelector('[data-pointer="/controllers/1/k/0"]'));
    assert.equal(await page.isChecked('[data-include="0"]'), false);
    assert.equal(await page.isChecked('[data-include="1"]'), true);
  });

  test('the true plant and the disturbance frequency and phase have fields', async () => {
    await openNewRun();
    const values = {
      '/plant/m': '3.3',
      '/plant/Ic': '5.5',
      '/plant/d': '0.21',
      '/plant/R': '0.14',
      '/plant/L': '0.7',
      '/plant/friction/1': '0.1',
      '/disturbance/omega': '0.01',
      '/disturbance/phase/2': '0.5',
    };
    for (const [pointer, value] of Object.entries(values)) await field(pointer).fill(value);
    await field('/simulation/duration').fill('0.2');
    const doc = await rawDoc();
    assert.deepEqual(
      [doc.plant.m, doc.plant.Ic, doc.plant.d, doc.plant.R, doc.plant.L, doc.plant.friction],
      [3.3, 5.5, 0.21, 0.14, 0.7, [0.05, 0.1, 0.065]],
    );
    assert.equal(doc.disturbance.omega, 0.01);
    assert.deepEqual(doc.disturbance.phase, [0, Math.PI / 2, 0.5]);
    await screenshot(page, 'new-run-plant');
    await submit().click();
    const [id] = await comparedRuns(2);
    const run = await server.get(`/api/runs/${id}`);
    assert.equal(run.scenario.plant.m, 3.3);
    assert.equal(run.scenario.plant.friction[1], 0.1);
    assert.equal(run.scenario.disturbance.omega, 0.01);
    assert.equal(run.scenario.disturbance.phase[2], 0.5);
  });

  test('number fields refuse "1e" and "2,5" and block submitting', async () => {
    await openNewRun();
    const m = field('/nominal/m');
    const error = page.locator('[data-field="/nominal/m"] .field-error');
    for (const [typed, why] of [
      ['1e', /not a number/],
      ['2,5', /decimal point as a point, e\.g\. 2\.5/],
      ['3 kg', /not a number/],
    ]) {
      await m.fill(typed);
      assert.equal(await m.getAttribute('aria-invalid'), 'true', typed);
      assert.match(await error.innerText(), why);
      assert.ok(await submit().isDisabled(), `submit blocked for "${typed}"`);
      assert.match(await page.locator('.blocked').innerText(), new RegExp(`“${typed}”`));
      assert.equal((await rawDoc()).nominal.m, 3, 'the document keeps the last number');
    }
    await screenshot(page, 'new-run-not-a-number');
    // A vector's part, and a field whose re-rendering (another integrator) keeps what was typed.
    await field('/initial/q/1').fill('-1.5e');
    await page.selectOption('[data-pointer="/simulation/integrator"]', 'rk4');
    assert.equal(await field('/initial/q/1').inputValue(), '-1.5e');
    assert.equal(await field('/initial/q/1').getAttribute('aria-invalid'), 'true');
    assert.match(await page.locator('.blocked').innerText(), /2 number fields/);
    await field('/initial/q/1').fill('-1.5e0');
    await m.fill('2.5');
    assert.equal(await m.getAttribute('aria-invalid'), null);
    assert.equal(await error.innerText(), '');
    assert.ok(await submit().isEnabled());
    const doc = await rawDoc();
    assert.equal(doc.nominal.m, 2.5);
    assert.equal(doc.initial.q[1], -1.5);
    // An emptied field is the default again.
    await m.fill('');
    assert.equal((await rawDoc()).nominal.m, undefined);
    assert.ok(await submit().isEnabled());
  });

  test('the JSON editor explains null, and a replaced JSON forgets the rejected submission', async () => {
    watcher.allow(/HTTP 422 POST .*\/api\/runs$|status of 422/);
    await openNewRun();
    await page.locator('details.advanced summary').click();
    const doc = await rawDoc();
    await raw().fill('null');
    const status = page.locator('.json-status');
    assert.match(await status.innerText(), /a scenario is a JSON object .*not null/);
    assert.doesNotMatch(await status.innerText(), /Cannot read|properties/);
    assert.ok(await submit().isDisabled());
    await raw().fill('[1, 2]');
    assert.match(await status.innerText(), /not an array/);

    await raw().fill(JSON.stringify({ ...doc, nominal: { ...doc.nominal, m: -3 }, bogus: 1 }));
    assert.equal(await status.innerText(), '');
    await submit().click();
    const box = page.locator('.error-box');
    await box.waitFor();
    assert.match(await box.innerText(), /bogus/);
    await page.locator('[data-field="/nominal/m"] .field-error p').waitFor();
    await screenshot(page, 'new-run-rejected');
    await raw().fill(JSON.stringify(doc));
    assert.equal(await box.count(), 0, 'the error box of the replaced JSON is gone');
    assert.equal(await page.locator('[data-field="/nominal/m"] .field-error p').count(), 0);
    assert.ok(await submit().isEnabled());
  });

  test('the New run page fits a phone', async () => {
    await page.setViewportSize(PHONE);
    await openNewRun();
    await field('/nominal/m').fill('2,5');
    await assertNoHorizontalOverflow(page);
    await screenshot(page, 'new-run-phone-invalid');
  });
});
