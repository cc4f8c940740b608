// The dashboard against `nonholo serve --token`: it asks for the token when the server first
// refuses a change, says clearly when the token is wrong, keeps it for the tab (submit, cancel
// and delete then just work), and says what happened when the reader declines.
import assert from 'node:assert/strict';
import { before, describe, test } from 'node:test';
import { browserSuite, screenshot } from './harness.mjs';

const TOKEN = 'correct horse battery staple';

describe('a server started with --token', () => {
  let server;
  let page;
  let watcher;

  const suite = browserSuite({ token: TOKEN }, (p, w) => {
    page = p;
    watcher = w;
    // The refusals the dashboard answers by asking for the token.
    w.allow(/HTTP 401 (POST|DELETE) |status of 401/);
  });
  before(async () => {
    ({ server } = suite);
  });

  const dialog = () => page.locator('dialog.confirm');

  test('asks for the token once, says when it is wrong, and keeps it for the tab', async () => {
    await page.goto(`${server.base}/new?preset=paper-cdc2022`);
    await page.waitForFunction(() => document.querySelector('[data-pointer="/name"]')?.value);
    await page.fill('[data-pointer="/simulation/duration"]', '0.2');
    await page.getByRole('button', { name: 'Run simulation' }).click();

    await dialog().waitFor();
    assert.match(await dialog().innerText(), /This server needs its access token/);
    assert.match(await dialog().innerText(), /kept for this tab only/);
    await dialog().getByLabel('access token').fill('wrong token');
    await dialog().getByRole('button', { name: 'Send' }).click();

    await dialog().locator('.warning').waitFor();
    assert.match(await dialog().innerText(), /The server refused that access token/);
    assert.match(await dialog().innerText(), /HTTP 401/);
    await screenshot(page, 'token-refused');
    await dialog().getByLabel('access token').fill(TOKEN);
    await dialog().getByRole('button', { name: 'Send' }).click();

    await page.waitForURL(/\/compare\?runs=\d+,\d+$/);
    const [single, double] = new URL(page.url()).searchParams.get('runs').split(',').map(Number);
    assert.equal((await server.get(`/api/runs/${single}`)).scenario.simulation.duration, 0.2);
    assert.equal(await page.evaluate(() => sessionStorage.getItem('nonholo:token')), TOKEN);

    // Deleting needs the token too: no question this time.
    await page.goto(`${server.base}/runs/${double}`);
    await page.getByRole('button', { name: 'Delete' }).click();
    await dialog().getByRole('button', { name: 'Delete' }).click();
    await page.waitForURL(`${server.base}/`);
    assert.equal((await server.api(`/api/runs/${double}`)).status, 404);
    assert.equal(await dialog().count(), 0);
    watcher.allow(new RegExp(`HTTP 404 GET .*/api/runs/${double}$|status of 404`));
  });

  test('declining the question changes nothing and says why', async () => {
    const preset = await server.get('/api/presets/paper-cdc2022');
    const [run] = await server.runJob({
      ...preset,
      name: 'kept',
      controllers: [preset.controllers[0]],
      simulation: { ...preset.simulation, duration: 0.1 },
    });
    await page.goto(`${server.base}/runs/${run.id}`);
    await page.getByRole('button', { name: 'Delete' }).click();
    await dialog().getByRole('button', { name: 'Delete' }).click();
    await dialog().getByLabel('access token').waitFor();
    await dialog().getByRole('button', { name: 'Cancel' }).click();
    const box = page.locator('.error-box');
    await box.waitFor();
    assert.match(await box.innerText(), /This server needs an access token/);
    assert.match(await box.innerText(), /Nothing was changed/);
    assert.equal((await server.api(`/api/runs/${run.id}`)).status, 200);
    await screenshot(page, 'token-declined');
  });
});
