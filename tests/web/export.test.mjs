// Figures to take away, in a real browser against a real `nonholo serve`: every kind of chart
// (the run page's time and path charts, the compare page's, and the study page's ECDF, scatter,
// heat map, sensitivity bars and tuning convergence) downloads as a PNG with its title drawn in,
// a vector SVG with the title and axis labels (units included), and a CSV of what it draws with
// a header naming the columns with their units. The exported files are saved under
// tests/web/screenshots/ to be looked at.
import assert from 'node:assert/strict';
import { describe, test } from 'node:test';
import { assertExports, browserSuite, figuresReady, waitForStudy } from './harness.mjs';

describe('figure export', () => {
  let page;
  let watcher;
  const suite = browserSuite({}, (p, w) => {
    page = p;
    watcher = w;
  });
  /** The paper scenario over a short horizon. */
  async function shortPaper() {
    const preset = await suite.server.get('/api/presets/paper-cdc2022');
    return {
      ...preset,
      simulation: { ...preset.simulation, duration: 1, metrics_rate: 1000, record_rate: 200 },
    };
  }

  test('the run page and the compare page export their time and path charts', async () => {
    const runs = await suite.server.runJob(await shortPaper());
    await page.goto(`${suite.server.base}/runs/${runs[0].id}`);
    await figuresReady(page);
    const ex = page.locator('[data-figure="fig2"] .chart[data-column="e_q.x"]');
    const { csv } = await assertExports(page, ex, {
      name: 'fig-2-position-errors-e_q-e_x',
      title: 'Fig. 2 — position errors e_q: e_x',
      xLabel: 'time (s)',
      yLabel: 'e_x (m)',
      columns: ['series', 'time (s)', 'e_x (m)'],
      minRows: 100,
    });
    // Every row is the run's value at a time of its series: e_x(0) is the initial error.
    const first = csv.split('\r\n')[1].split(',');
    assert.equal(Number(first[1]), 0);
    assert.ok(Number.isFinite(Number(first[2])));
    await assertExports(page, page.locator('[data-figure="fig5"] .chart'), {
      name: 'fig-5-path-in-the-plane',
      title: 'Fig. 5 — path in the plane',
      xLabel: 'x (m)',
      yLabel: 'y (m)',
      columns: ['series', 'x (m)', 'y (m)'],
      minRows: 100,
    });

    await page.goto(`${suite.server.base}/compare?runs=${runs.map((r) => r.id).join(',')}`);
    await figuresReady(page);
    const tau = page.locator('[data-figure="fig4"] .chart[data-column="tau.r"]');
    const exported = await assertExports(page, tau, {
      name: 'fig-4-wheel-torques-τ-τ_r',
      title: 'Fig. 4 — wheel torques τ: τ_r',
      xLabel: 'time (s)',
      yLabel: 'τ_r (N m)',
      columns: ['series', 'time (s)', 'τ_r (N m)'],
      minRows: 200,
    });
    // Both runs are in the data, each under its title.
    const names = new Set(exported.csv.trim().split('\r\n').slice(1).map((l) => l.split(',')[0]));
    assert.equal(names.size, 2, [...names].join(' | '));
  });

  test('a chart that cannot export says so, on the page and in the console', async () => {
    await page.goto(`${suite.server.base}/`);
    watcher.allow(/console error: export of "not drawn" as png/);
    const said = await page.evaluate(async () => {
      const { exportBar } = await import('/js/figure-export.js');
      const bar = exportBar(() => ({ chart: null, title: 'not drawn' }));
      document.body.append(bar);
      bar.querySelector('[data-export="png"]').click();
      await new Promise((resolve) => {
        setTimeout(resolve, 0);
      });
      return bar.querySelector('[role="status"]').textContent;
    });
    assert.equal(said, 'No PNG: the chart has not been drawn yet; try again once it shows');
  });

  test('the study page exports its ECDF, scatter, heat map and sensitivity charts', async () => {
    const res = await suite.server.api('/api/studies', {
      method: 'POST',
      body: {
        name: 'export-grid',
        base: await shortPaper(),
        design: { type: 'grid' },
        parameters: [
          { pointer: '/nominal/R', relative_to: '/plant/R', linspace: [0.6, 1.4, 3] },
          { pointer: '/nominal/L', relative_to: '/plant/L', linspace: [0.6, 1.4, 3] },
        ],
      },
    });
    assert.equal(res.status, 202, JSON.stringify(res.body));
    const { id } = res.body;
    await waitForStudy(suite.server, id);
    await page.goto(`${suite.server.base}/studies/${id}`);
    await page.waitForSelector('.study-view[data-ready="true"]');
    await assertExports(page, page.locator('[data-figure="ecdf"] .chart[data-metric="e_q.table_norm"]'), {
      name: `study-${id}-ecdf-e_q.table_norm`,
      title: `Empirical CDF of ‖e_q‖ (m, rad), study #${id}`,
      xLabel: '‖e_q‖ (m, rad)',
      yLabel: 'fraction of samples',
      columns: ['series', '‖e_q‖ (m, rad)', 'fraction of samples'],
      minRows: 9,
    });
    const heat = page.locator('[data-figure="heatmap"] .heat-cell').first();
    const { csv } = await assertExports(page, heat, {
      name: `study-${id}-heatmap-e_q.table_norm-controller-0`,
      title: `Median ‖e_q‖ (m, rad) over the grid, proposed single-stage, study #${id}`,
      xLabel: '/nominal/R ÷ /plant/R',
      yLabel: '/nominal/L ÷ /plant/L',
      columns: ['/nominal/R ÷ /plant/R', '/nominal/L ÷ /plant/L', 'median ‖e_q‖ (m, rad)', 'failed runs'],
      minRows: 9,
    });
    // The cells are the API's medians, in the grid's order.
    const study = await suite.server.get(`/api/studies/${id}`);
    const medians = study.statistics.grid.cells['e_q.table_norm'][0].flat();
    const values = csv.trim().split('\r\n').slice(1).map((l) => Number(l.split(',')[2]));
    assert.deepEqual(values, medians);
    const scatter = page.locator('.chart.scatter[data-metric="e_q.table_norm"][data-parameter="/nominal/R"]');
    await scatter.scrollIntoViewIfNeeded();
    await page.waitForSelector('.chart.scatter[data-metric="e_q.table_norm"][data-parameter="/nominal/R"][data-loaded="true"]');
    await assertExports(page, scatter, {
      name: `study-${id}-scatter-e_q.table_norm-nominal-r`,
      title: `‖e_q‖ (m, rad) against /nominal/R (m), study #${id}`,
      xLabel: '/nominal/R (m)',
      yLabel: '‖e_q‖ (m, rad)',
      columns: ['controller', 'sample', '/nominal/R (m)', '‖e_q‖ (m, rad)', 'status'],
      minRows: 18,
    });
    await assertExports(page, page.locator('[data-figure="sensitivity"] .chart').first(), {
      name: `study-${id}-spearman-e_q.table_norm-controller-0`,
      title: `Spearman ρ of ‖e_q‖, proposed single-stage, study #${id}`,
      xLabel: 'varied parameter',
      yLabel: 'Spearman ρ of ‖e_q‖',
      columns: ['parameter', 'series', 'Spearman ρ of ‖e_q‖', '95 % interval low', '95 % interval high'],
      minRows: 2,
    });
  });
});
