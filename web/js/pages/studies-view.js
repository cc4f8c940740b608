// Study view ("/studies/{id}"): what the study is, its statistics with the controllers side by
// side, the paired win rates, the ECDF of each Table I norm, each metric against each varied
// parameter, the heat map of a two-parameter grid and the worst samples. Everything is
// aggregated by the server (statistics, thinned scatter points, one page of samples), so the
// page of a study of any size loads a few hundred kilobytes. While the study runs the page
// polls it and fills in; a click on any sample re-simulates it and opens the compare view.
import { h, replace } from '../dom.js';
import { dateTime, duration, num, secondsBetween } from '../format.js';
import { api } from '../api.js';
import { editLink, isActive, statusCell } from '../runs.js';
import { studyApi, studyDownloads } from '../study-api.js';
import {
  COLORMAP_CSS,
  ConvergenceChart,
  EcdfChart,
  HeatMap,
  ScatterChart,
  boundarySegments,
} from '../study-charts.js';
import {
  TABLE1_METRICS,
  controllerColor,
  controllerLabel,
  describeParameter,
  metricAxis,
  metricInfo,
  metricSets,
  numberAxis,
  parameterAxis,
  prettyUnit,
} from '../study-metrics.js';
import { pairedTable, samplesTable, statisticsTable } from '../study-tables.js';
import { confirmDialog, errorBox, poll } from '../ui.js';

const POLL_MS = 1000;
/** Charts that fetch (scatter plots, samples) refresh at most this often while a study runs. */
const REFETCH_MS = 3000;
const ECDF_HEIGHT = 230;
const SCATTER_HEIGHT = 240;
const WORST_ROWS = 15;

function select(label, options, value, onchange) {
  return h(
    'label',
    { class: 'inline-select' },
    label,
    ' ',
    h(
      'select',
      { onchange: (e) => onchange(e.target.value) },
      options.map(([v, text]) => h('option', { value: v, selected: v === value }, text)),
    ),
  );
}

/** A labelled checkbox; `onchange(checked)`. */
function toggle(name, label, checked, onchange, cls = 'toggle') {
  return h(
    'label',
    { class: cls },
    h('input', {
      type: 'checkbox',
      name,
      checked,
      onchange: (e) => onchange(e.target.checked),
    }),
    ` ${label}`,
  );
}

/** A parameter's unit for reading, or '' for none (dimensionless: "1"). */
const unitOf = (p) => (p?.unit && p.unit !== '1' ? prettyUnit(p.unit) : '');

function card(title, ...children) {
  return h('section', { class: 'card' }, h('h2', {}, title), ...children);
}

/**
 * A section of the study view: a title with `controls` (nodes, or null) at its right, a note
 * under it (text or a node), then `body`.
 */
function panel(attrs, title, controls, note, ...body) {
  return h(
    'section',
    { class: 'card', ...attrs },
    h(
      'div',
      { class: 'figure-head' },
      h('h2', {}, title),
      h('div', { class: 'controls' }, controls),
    ),
    typeof note === 'string' ? h('p', { class: 'figure-note' }, note) : note,
    ...body,
  );
}

function facts(items) {
  return h(
    'dl',
    { class: 'facts' },
    items.filter(Boolean).flatMap(([k, v]) => [h('dt', {}, k), h('dd', {}, v)]),
  );
}

/** The controllers of the study with their colours: the key of every chart of the page. */
function controllerKey(controllers) {
  return h(
    'ul',
    { class: 'controller-key', 'aria-label': 'controllers' },
    controllers.map((c) =>
      h(
        'li',
        { 'data-controller': c.index },
        h('span', { class: 'swatch', style: `background:${controllerColor(c.index)}` }),
        controllerLabel(c),
      ),
    ),
  );
}

/** Each controller's ECDF of `metric`: the fraction of its runs (that ran) with J <= x. */
function ecdfSeries(statistics, metric) {
  return statistics.controllers.map((c) => {
    const e = c.metrics?.[metric]?.ecdf ?? { x: [], p: [] };
    return { label: controllerLabel(c), color: controllerColor(c.index), x: e.x, p: e.p };
  });
}

/** Entry (i, j) of a grid table: a matrix [i][j], or a flat list in grid order. */
function gridAt(table, i, j, ny) {
  if (!table) return null;
  return Array.isArray(table[0]) ? table[i]?.[j] : table[i * ny + j];
}

/** Statuses from which POST /api/studies/{id}/resume runs the missing samples again. */
const RESUMABLE = new Set(['incomplete', 'failed', 'cancelled', 'interrupted']);

export async function studyPage(ctx) {
  const id = Number(ctx.params[0]);
  const root = h('div', { class: 'study-view', 'data-study': id });
  const head = h('div', { class: 'page-head' });
  const notice = h('div');
  const summary = h('div');
  const statsBody = h('div');
  const pairedBody = h('div');
  const figures = h('div', { class: 'study-figures' });
  const worstBody = h('div');
  replace(ctx.outlet, root);
  root.append(head, notice, summary);

  let study = null;
  let metricSet = 'table1';
  let logMetric = false;
  let scatterSet = 'table1';
  let heatMetric = 'e_q.table_norm';
  let sharedScale = false;
  const worst = { metric: 'e_q.table_norm', controller: '', status: '' };
  const charts = { ecdf: [], heat: [], scatter: [] };
  let observer = null;
  let busy = false;
  ctx.onLeave(() => {
    observer?.disconnect();
    for (const c of [...charts.ecdf, ...charts.heat, ...charts.scatter]) c.chart?.destroy();
    charts.tuning?.destroy();
  });

  const statistics = () => study.statistics ?? { metrics: [], controllers: [], paired: [] };
  const metricNames = () => (statistics().metrics?.length ? statistics().metrics : TABLE1_METRICS);
  const sets = () => metricSets(metricNames());
  const setMetrics = (key) => (sets().find((s) => s.key === key) ?? sets()[0])?.metrics ?? [];
  const parameters = () => study.parameters ?? [];
  /** The metrics the grid table has cells for (the server may keep to a few). */
  const heatOptions = () =>
    metricOptions().filter(([m]) => statistics().grid?.cells?.[m] !== undefined);
  const metricOptions = () =>
    metricNames().map((m) => [m, `${metricInfo(m).label} — ${metricInfo(m).what}`]);

  /** Re-simulates sample k with every controller and opens the compare view of its runs. */
  async function pick(k) {
    if (busy) return;
    busy = true;
    replace(
      notice,
      h(
        'p',
        { class: 'card muted', 'data-resimulating': k },
        `Re-simulating sample ${k} with full series…`,
      ),
    );
    try {
      const job = await studyApi.resimulate(id, k, { signal: ctx.signal });
      ctx.navigate(job.compare ?? `/compare?runs=${job.run_ids.join(',')}`);
    } catch (err) {
      busy = false;
      if (err.name !== 'AbortError') replace(notice, errorBox(err));
    }
  }

  /** POSTs a study action (studyApi.cancel or studyApi.resume), then refreshes the page. */
  async function act(action) {
    try {
      await action(id, { signal: ctx.signal });
      refresh();
    } catch (err) {
      if (err.name !== 'AbortError') replace(notice, errorBox(err));
    }
  }

  /** A study on Slurm: one cell per shard (array task) with its state and samples. */
  function shardsLine() {
    if (!study.shards) return null;
    return h(
      'p',
      { class: 'shards', 'data-shards': '' },
      h('span', { class: 'muted' }, 'Slurm shards: '),
      study.shards.map((s) =>
        h(
          'span',
          {
            class: `shard shard-${s.state}`,
            'data-shard': s.index,
            'data-state': s.state,
            title: `task ${s.job ?? '-'}`,
          },
          `${s.index}: ${s.state} ${s.samples_done}/${s.samples} `,
        ),
      ),
    );
  }

  async function remove() {
    const ok = await confirmDialog(
      `Delete study #${id} ${study.name}?`,
      `Its ${study.samples_done ?? 0} stored samples and its document are removed from the ` +
        'database.',
      'Delete',
    );
    if (!ok) return;
    try {
      await studyApi.remove(id, { signal: ctx.signal });
      ctx.navigate('/studies');
    } catch (err) {
      if (err.name !== 'AbortError') replace(notice, errorBox(err));
    }
  }

  function renderHead() {
    const done = study.samples_done ?? 0;
    replace(
      head,
      h(
        'div',
        {},
        h('h1', {}, `Study #${study.id} ${study.name}`),
        h(
          'p',
          { class: 'subtitle' },
          statusCell(study),
          h('span', { 'data-progress': '' }, `${done} of ${study.samples} samples`),
          study.counts &&
            h(
              'span',
              { class: 'muted' },
              ` · ${study.counts.succeeded ?? 0} runs succeeded, ` +
                `${study.counts.failed ?? 0} failed`,
            ),
        ),
        shardsLine(),
      ),
      h(
        'div',
        { class: 'actions' },
        isActive(study) &&
          h('button', { type: 'button', onclick: () => act(studyApi.cancel) }, 'Cancel'),
        RESUMABLE.has(study.status) &&
          h(
            'button',
            { type: 'button', onclick: () => act(studyApi.resume), 'data-resume': '' },
            'Resume',
          ),
        h('a', { class: 'button', href: `/studies/new?from=${id}` }, 'New study from this one'),
        h(
          'a',
          { class: 'button', href: studyDownloads.csv(id), download: `study-${id}.csv` },
          'CSV',
        ),
        h(
          'a',
          { class: 'button', href: studyDownloads.json(id), download: `study-${id}.json` },
          'JSON',
        ),
        h('button', { type: 'button', class: 'danger', onclick: remove }, 'Delete'),
      ),
    );
  }

  function renderSummary() {
    const doc = study.document ?? {};
    const design = doc.design ?? { type: study.design };
    const error = study.error;
    const wall = secondsBetween(study.started_at, study.finished_at);
    replace(
      summary,
      error &&
        h(
          'div',
          { class: 'error-box', role: 'alert' },
          h('strong', {}, `This study ${study.status}: ${error.reason ?? ''}`),
          error.message && h('p', {}, error.message),
        ),
      h(
        'div',
        { class: 'columns' },
        card(
          'Design',
          study.description && h('p', { class: 'muted' }, study.description),
          facts([
            ['design', design.type ?? study.design],
            design.samples != null && ['samples per grid point', String(design.samples)],
            design.seed != null && ['seed', String(design.seed)],
            ['samples N', String(study.samples)],
            ['controllers', controllerKey(study.controllers ?? [])],
          ]),
        ),
        card(
          'Varied parameters',
          h(
            'ul',
            { class: 'parameter-list' },
            (doc.parameters ?? parameters()).map((p, i) =>
              h(
                'li',
                { 'data-pointer': p.pointer },
                h('code', {}, p.pointer),
                unitOf(parameters()[i]) &&
                  h('span', { class: 'muted' }, ` (${unitOf(parameters()[i])})`),
                p.values || p.linspace || p.logspace || p.distribution
                  ? `: ${describeParameter(p)}`
                  : '',
              ),
            ),
          ),
          facts([
            ['created', dateTime(study.created_at)],
            ['started', dateTime(study.started_at)],
            ['finished', dateTime(study.finished_at)],
            ['wall time', duration(wall)],
          ]),
        ),
      ),
    );
  }

  function renderTables() {
    const stats = statistics();
    const shown = setMetrics(metricSet);
    replace(
      statsBody,
      stats.controllers.length
        ? statisticsTable(stats, shown, parameters(), pick)
        : h('p', { class: 'muted' }, 'No samples yet.'),
    );
    replace(pairedBody, stats.controllers.length ? pairedTable(stats, shown) : null);
  }

  // --- Figures -------------------------------------------------------------------------------

  function ecdfFigure() {
    const stats = statistics();
    const grid = h('div', { class: 'chart-grid cols-3' });
    const section = panel(
      { class: 'figure card', 'data-figure': 'ecdf' },
      'Empirical CDF of each Table I norm',
      null,
      'Fraction of each controller’s runs with a norm at most x. Failed runs have no value, ' +
        'so a line ends at 1 − the failure rate. Further left and higher is better.',
      controllerKey(stats.controllers),
      grid,
    );
    charts.ecdf = TABLE1_METRICS.filter((m) => metricNames().includes(m)).map((metric) => {
      const holder = h('div', {
        class: 'chart',
        'data-metric': metric,
        style: `min-height:${ECDF_HEIGHT + 40}px`,
      });
      grid.append(holder);
      return { metric, holder, chart: null };
    });
    return section;
  }

  function drawEcdf() {
    for (const entry of charts.ecdf) {
      const series = ecdfSeries(statistics(), entry.metric);
      if (entry.chart) entry.chart.update(series, logMetric);
      else
        entry.chart = new EcdfChart(entry.holder, {
          width: entry.holder.clientWidth,
          height: ECDF_HEIGHT,
          label: metricAxis(entry.metric),
          logX: logMetric,
          series,
        });
    }
  }

  function heatFigure() {
    const grid = statistics().grid;
    if (!grid || grid.parameters?.length !== 2) return null;
    const body = h('div', {
      class: 'heat-maps',
      style: `--n:${Math.min(3, statistics().controllers.length)}`,
    });
    charts.heatNote = h('p', { class: 'figure-note' });
    const section = panel(
      { class: 'figure card', 'data-figure': 'heatmap' },
      'Heat map over the grid',
      [
        toggle('shared-scale', 'one colour scale for all controllers', sharedScale, (on) => {
          sharedScale = on;
          drawHeat();
        }),
        select('metric', heatOptions(), heatMetric, (v) => {
          heatMetric = v;
          drawHeat(true);
        }),
      ],
      charts.heatNote,
      body,
    );
    charts.heatBody = body;
    return section;
  }

  /** The colour scale {lo, hi, log} of `values` (finite ones; positive ones on a log scale). */
  function colorScale(values) {
    const finite = values.filter((v) => v != null && Number.isFinite(v));
    const positive = finite.filter((v) => v > 0);
    const log = logMetric && positive.length > 0;
    const used = log ? positive : finite;
    if (!used.length) return { lo: 0, hi: 1, log };
    return { lo: Math.min(...used), hi: Math.max(...used), log };
  }

  function drawHeat(rebuild = false) {
    const grid = statistics().grid;
    const body = charts.heatBody;
    if (!grid || !body) return;
    const [px, py] = grid.parameters;
    const [xs, ys] = grid.values;
    const axisOf = (ptr) =>
      numberAxis(parameters().find((p) => p.pointer === ptr) ?? { pointer: ptr });
    const cells = grid.cells?.[heatMetric] ?? [];
    const flat = (m) => (Array.isArray(m) ? m.flat() : []);
    const all = colorScale(cells.flatMap(flat));
    const pickable = study.document?.design?.type === 'grid';
    const boundary = boundarySegments(grid.tbar_boundary ?? [], xs, ys);
    charts.heatNote.textContent =
      'Median of the metric at each grid point (darker is lower). Grey crossed cells: every ' +
      'run there failed; a white dot: some did. ' +
      (boundary.length
        ? 'Dashed: where |T| = T̄ (Assumption 2 holds on the side of the smaller |T|). '
        : '') +
      (pickable ? 'Click a cell to re-simulate that sample.' : '');
    if (rebuild || !charts.heat.length) {
      for (const c of charts.heat) c.chart.destroy();
      body.replaceChildren();
      charts.heat = statistics().controllers.map((c, ci) => {
        const holder = h('div', { class: 'chart heat', 'data-controller': c.index });
        const readout = h('p', { class: 'readout muted' });
        const bar = h(
          'div',
          { class: 'colorbar', 'data-colorbar': '' },
          h('span', { class: 'end lo' }),
          h('span', { class: 'ramp', style: `background:${COLORMAP_CSS}` }),
          h('span', { class: 'end hi' }),
          h('span', { class: 'what' }),
        );
        body.append(
          h(
            'div',
            { class: 'heat-cell' },
            h(
              'h4',
              {},
              h('span', { class: 'swatch', style: `background:${controllerColor(c.index)}` }),
              controllerLabel(c),
            ),
            holder,
            bar,
            readout,
          ),
        );
        return { holder, readout, bar, ci, chart: null };
      });
    }
    for (const entry of charts.heat) {
      const matrix = cells[entry.ci];
      const failed = grid.failed?.[entry.ci];
      const scale = sharedScale ? all : colorScale(flat(matrix));
      entry.bar.querySelector('.lo').textContent = num(scale.lo);
      entry.bar.querySelector('.hi').textContent = num(scale.hi);
      entry.bar.querySelector('.what').textContent =
        `median ${metricAxis(heatMetric)}${scale.log ? ', log scale' : ''}`;
      const opts = {
        scale,
        boundary,
        value: (i, j) => gridAt(matrix, i, j, ys.length),
        failed: (i, j) => gridAt(failed, i, j, ys.length) ?? 0,
      };
      const say = (cell) => {
        if (!cell) {
          entry.readout.textContent = 'Hover a cell for its value.';
          return;
        }
        const v = opts.value(cell.i, cell.j);
        const nf = opts.failed(cell.i, cell.j);
        entry.readout.textContent =
          `${axisOf(px).name} = ${num(xs[cell.i])}, ${axisOf(py).name} = ${num(ys[cell.j])}: ` +
          `${metricInfo(heatMetric).label} ${v == null ? 'none (failed)' : num(v)}` +
          (nf ? ` · ${nf} failed` : '') +
          (pickable ? ` · sample #${cell.i * ys.length + cell.j}` : '');
      };
      say(null);
      if (entry.chart) {
        entry.chart.update(opts);
        continue;
      }
      const width = entry.holder.clientWidth;
      entry.chart = new HeatMap(entry.holder, {
        ...opts,
        width,
        height: Math.round(Math.min(0.8 * width, 420)),
        x: { label: axisOf(px).label, values: xs },
        y: { label: axisOf(py).label, values: ys },
        onHover: say,
        onPick: pickable ? (cell) => pick(cell.i * ys.length + cell.j) : null,
      });
    }
  }

  function scatterFigure() {
    const body = h('div');
    const section = panel(
      { class: 'figure card', 'data-figure': 'scatter' },
      'Each metric against each varied parameter',
      select(
        'metrics',
        sets().map((x) => [x.key, x.label]),
        scatterSet,
        (v) => {
          scatterSet = v;
          buildScatter();
        },
      ),
      'One point per sample and controller; failed samples are crosses in the band at the top. ' +
        'Hover a point for its sample, click it to re-simulate that sample; drag to zoom, ' +
        'double-click to reset.',
      controllerKey(statistics().controllers),
      body,
    );
    charts.scatterBody = body;
    return section;
  }

  function buildScatter() {
    for (const c of charts.scatter) c.chart?.destroy();
    observer?.disconnect();
    const body = charts.scatterBody;
    body.replaceChildren();
    const params = parameters();
    const cols = Math.min(params.length, 3);
    charts.scatter = setMetrics(scatterSet).flatMap((metric) => {
      const grid = h('div', { class: `chart-grid cols-${cols}` });
      body.append(
        h(
          'h4',
          { class: 'metric-row' },
          metricInfo(metric).label,
          ' ',
          h('span', { class: 'muted' }, metricInfo(metric).what),
        ),
        grid,
      );
      return params.map((p) => {
        const holder = h('div', {
          class: 'chart scatter',
          'data-metric': metric,
          'data-parameter': p.pointer,
          style: `min-height:${SCATTER_HEIGHT}px`,
        });
        grid.append(holder);
        return { metric, parameter: p, holder, chart: null, seq: 0, requested: false };
      });
    });
    // A chart is fetched when it comes near the window, so that the first requests are for
    // what the reader sees; the others follow one at a time once the page is ready.
    observer = new IntersectionObserver(
      (items) => {
        for (const item of items) {
          const entry = charts.scatter.find((c) => c.holder === item.target);
          if (entry && item.isIntersecting && !entry.requested) requestScatter(entry);
        }
      },
      { rootMargin: '300px 0px' },
    );
    for (const c of charts.scatter) observer.observe(c.holder);
    if (built) prefetchScatter();
  }

  function requestScatter(entry) {
    entry.requested = true;
    return loadScatter(entry).catch((err) => {
      if (err.name !== 'AbortError') replace(entry.holder, errorBox(err));
    });
  }

  /** Fetches the scatter plots not requested yet, one after another. */
  async function prefetchScatter() {
    const list = charts.scatter;
    for (const entry of list) {
      if (list !== charts.scatter || ctx.signal.aborted) return;
      if (!entry.requested) await requestScatter(entry);
    }
  }

  async function loadScatter(entry) {
    const seq = ++entry.seq;
    const width = entry.holder.clientWidth;
    const res = await studyApi.scatter(
      id,
      {
        x: entry.parameter.pointer,
        y: entry.metric,
        maxPoints: Math.max(400, Math.min(2000, 2 * width)),
      },
      { signal: ctx.signal },
    );
    if (seq !== entry.seq) return;
    const series = res.controllers.map((c) => ({
      ...c,
      controller: c.index,
      label:
        c.label || controllerLabel(statistics().controllers.find((s) => s.index === c.index) ?? c),
      color: controllerColor(c.index),
    }));
    if (entry.chart) entry.chart.update(series, logMetric);
    else
      entry.chart = new ScatterChart(entry.holder, {
        width,
        height: SCATTER_HEIGHT,
        xLabel: parameterAxis(entry.parameter),
        yLabel: metricAxis(entry.metric),
        logX: false,
        logY: logMetric,
        series,
        onPick: ({ sample }) => pick(sample),
        format: (pt) =>
          `sample #${pt.sample} · ${pt.label}: ${entry.parameter.pointer} = ${num(pt.x)}, ` +
          (pt.failed ? 'failed' : `${metricInfo(entry.metric).label} = ${num(pt.y)}`),
      });
    entry.holder.dataset.loaded = 'true';
  }

  function refreshScatter() {
    return Promise.all(charts.scatter.filter((c) => c.requested).map((c) => loadScatter(c)));
  }

  // --- Worst samples -----------------------------------------------------------------------

  async function loadWorst() {
    const page = await studyApi.samples(
      id,
      {
        sort: `-${worst.metric}`,
        controller: worst.controller,
        status: worst.status,
        limit: WORST_ROWS,
      },
      { signal: ctx.signal },
    );
    const shown = [worst.metric, ...TABLE1_METRICS.filter((m) => m !== worst.metric)];
    replace(
      worstBody,
      page.samples.length
        ? samplesTable(page, shown, statistics().controllers, pick)
        : h('p', { class: 'muted' }, 'No samples match.'),
    );
  }

  function worstSection() {
    const controllers = statistics().controllers;
    const reload = () =>
      loadWorst().catch((err) => err.name !== 'AbortError' && replace(worstBody, errorBox(err)));
    return panel(
      { 'data-section': 'worst' },
      'Worst samples',
      [
        select('by', metricOptions(), worst.metric, (v) => {
          worst.metric = v;
          reload();
        }),
        select(
          'controller',
          [['', 'all'], ...controllers.map((c) => [String(c.index), controllerLabel(c)])],
          worst.controller,
          (v) => {
            worst.controller = v;
            reload();
          },
        ),
        select(
          'status',
          [
            ['', 'any'],
            ['succeeded', 'succeeded'],
            ['failed', 'failed'],
          ],
          worst.status,
          (v) => {
            worst.status = v;
            reload();
          },
        ),
      ],
      'Sorted by the metric, largest first. Click a row to re-simulate its sample and compare ' +
        'the runs.',
      worstBody,
    );
  }

  // --- Tuning (design "optimize") ----------------------------------------------------------

  const tuningChart = h('div', { class: 'chart', 'data-chart': 'convergence' });
  const tuningGains = h('div');
  const comparisons = h('div', { 'data-figure': 'comparisons' });
  let logTuning = false;

  function drawTuning() {
    const tuning = statistics().tuning;
    if (!tuning) return;
    charts.tuning?.destroy();
    tuningChart.replaceChildren();
    charts.tuning = new ConvergenceChart(tuningChart, {
      width: Math.floor(tuningChart.clientWidth) || 640,
      height: ECDF_HEIGHT + 40,
      logY: logTuning,
      series: tuning.map((t) => ({
        label: t.label,
        color: controllerColor(t.index),
        evaluation: t.evaluation,
        objective: t.objective,
        best: t.best_so_far,
      })),
    });
    const rows = tuning.flatMap((t) =>
      t.parameters.map((pointer, i) =>
        h(
          'tr',
          { 'data-controller': t.index },
          i === 0
            ? h(
                'td',
                { rowspan: t.parameters.length },
                h('span', { class: 'swatch', style: `background:${controllerColor(t.index)}` }),
                t.label,
                h('br'),
                h('span', { class: 'muted' }, `best J ${num(t.best_objective)} at evaluation `,
                  t.best_evaluation ?? '–'),
              )
            : null,
          h('td', {}, h('code', {}, pointer)),
          h('td', { class: 'num' }, num(t.start_gains[i])),
          h('td', { class: 'num', 'data-best': pointer }, t.best_gains ? num(t.best_gains[i]) : '–'),
        ),
      ),
    );
    replace(
      tuningGains,
      h(
        'table',
        { class: 'data', 'data-table': 'gains' },
        h('thead', {}, h('tr', {}, ...['controller', 'tuned field', 'start', 'best'].map((t) => h('th', { scope: 'col' }, t)))),
        h('tbody', {}, rows),
      ),
    );
  }

  /** The tuned job (compare view, Edit as new run) and the validation study's paired rates. */
  async function loadComparisons() {
    if (!statistics().tuning) return;
    const parts = [];
    if (study.tuned_job_id != null) {
      const job = await api.job(study.tuned_job_id, { signal: ctx.signal });
      const ids = job.run_ids ?? [];
      parts.push(
        h(
          'p',
          { class: 'actions' },
          h('a', { class: 'button', href: `/compare?runs=${ids.join(',')}`, 'data-action': 'tuned-compare' },
            'Compare the tuned controllers'),
          ' ',
          ids.length ? editLink({ id: ids[0] }, ids) : null,
        ),
      );
    }
    let pending = false;
    if (study.validation_study_id != null) {
      const v = await studyApi.get(study.validation_study_id, { signal: ctx.signal });
      pending = isActive(v);
      parts.push(
        h('p', {}, h('a', { href: `/studies/${v.id}`, 'data-action': 'validation' },
          `Validation study #${v.id}`), ` on ${v.samples} fresh plants: ${v.status} (${v.samples_done} of ${v.samples})`),
        v.statistics?.paired?.length ? pairedTable(v.statistics, TABLE1_METRICS) : null,
      );
    }
    if (!parts.length) {
      parts.push(h('p', { class: 'muted' }, isActive(study)
        ? 'When the tuning ends, the tuned controllers run on the base scenario and on fresh plants.'
        : 'No comparisons.'));
    }
    replace(comparisons, h('div', {}, ...parts));
    if (pending && !ctx.signal?.aborted) setTimeout(() => loadComparisons().catch(() => {}), POLL_MS);
  }

  function tuningSection() {
    return panel(
      { 'data-figure': 'tuning' },
      'Tuning',
      toggle('log-tuning', 'log scale', logTuning, (on) => {
        logTuning = on;
        drawTuning();
      }),
      'Every controller tuned by the same algorithm, budget, seed and objective: J of each ' +
        'evaluation (points) and the best so far (line); the best gains beside the starting ones.',
      controllerKey(study.controllers ?? []),
      tuningChart,
      tuningGains,
      h('h3', {}, 'The tuned controllers'),
      comparisons,
    );
  }

  // --- Layout and updates ------------------------------------------------------------------

  let built = false;
  function build() {
    built = true;
    const heat = heatFigure();
    // A tuning's samples are its evaluations: sample k of two controllers are unrelated gains,
    // so no paired comparison of them (the tuned controllers' comes from the validation study).
    const tuned = Boolean(statistics().tuning);
    if (tuned) root.append(tuningSection());
    root.append(
      panel(
        {},
        'Statistics per controller',
        select(
          'metrics',
          sets().map((x) => [x.key, x.label]),
          metricSet,
          (v) => {
            metricSet = v;
            renderTables();
          },
        ),
        tuned
          ? 'Over the succeeded evaluations of each controller (sample k: its evaluation k, ' +
              'each with other gains); click a sample number to re-simulate it.'
          : 'Over the succeeded runs of each controller; click a sample number to re-simulate it.',
        statsBody,
      ),
      ...(tuned
        ? []
        : [
            panel(
              { 'data-figure': 'paired' },
              'Paired comparison',
              null,
              'On the same samples: how often controller a has the lower value (a failed run ' +
                'loses to a succeeded one; both failed or equal values are ties and left out).',
              pairedBody,
            ),
          ]),
      toggle(
        'log-metric',
        'log scale for the metrics (ECDF x, scatter y, heat map colours)',
        logMetric,
        (on) => {
          logMetric = on;
          drawEcdf();
          drawHeat();
          for (const c of charts.scatter) if (c.requested) requestScatter(c);
        },
        'toggle log-toggle',
      ),
      figures,
      worstSection(),
    );
    figures.append(ecdfFigure());
    if (heat) figures.append(heat);
    figures.append(scatterFigure());
    renderTables();
    drawEcdf();
    drawHeat(true);
    buildScatter();
    drawTuning();
  }

  let lastDone = -1;
  let lastStatus = '';
  let lastFetch = 0;
  const refresh = poll(
    ctx,
    POLL_MS,
    async () => {
      study = await studyApi.get(id, { signal: ctx.signal });
      document.title = `Study #${study.id} ${study.name} · nonholo`;
      notice.replaceChildren();
      renderHead();
      const changed = study.samples_done !== lastDone || study.status !== lastStatus;
      if (!built) {
        renderSummary();
        build();
        await Promise.all([loadWorst(), loadComparisons()]);
        lastFetch = Date.now();
        root.dataset.ready = 'true';
        performance.mark('nonholo:study-ready');
        prefetchScatter();
      } else if (changed) {
        renderSummary();
        renderTables();
        drawEcdf();
        drawHeat();
        drawTuning();
        if (study.status !== lastStatus) loadComparisons().catch(() => {});
        const finished = !isActive(study);
        if (finished || Date.now() - lastFetch > REFETCH_MS) {
          lastFetch = Date.now();
          await Promise.all([refreshScatter(), loadWorst()]);
        }
      }
      lastDone = study.samples_done;
      lastStatus = study.status;
      root.dataset.status = study.status;
      return isActive(study);
    },
    (err) => replace(notice, errorBox(err)),
  );
  await refresh();
}
