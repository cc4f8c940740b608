// The paper's figures for one or more runs of any plant: Fig. 2 (position errors), Fig. 3
// (velocity errors), Fig. 4 (the inputs: the robot's wheel torques), Fig. 5 (the path in the
// plane, with the plant's declared points and a time slider), the adaptive gains and |xi|; the
// charts, names and units come from the runs' recorded channels (channels.js).
// Every run is one series in its own style (colour and dash, colors.js); each figure has one
// legend with the values under the cursor. Data is fetched decimated to about twice the chart's
// pixel width, and again for the visible range when the time charts are zoomed.
import { api } from './api.js';
import { planarChannels, planarColumns, pretty, timeFigures } from './channels.js';
import { PathChart, TimeChart, TimeGroup } from './charts.js';
import { SHARED_COLOR, lighter } from './colors.js';
import { h } from './dom.js';
import { exportBar } from './figure-export.js';
import { num } from './format.js';
import { Legend } from './legend.js';
import { PoseMarks, nearestIndex, timeSlider } from './pose-marks.js';
import { runTitle } from './runs.js';

const { uPlot } = window;

const CHART_HEIGHT = 210;
const PATH_MAX_SIZE = 560;

const hasColumn = (run, column) => run.series?.channels?.includes(column) ?? false;

/** Points per channel to ask for: about two per pixel of a plotting area `width` pixels wide. */
const pointsFor = (width) => Math.max(200, Math.round(2 * width));
/** Room the y axis takes from a chart's width, before the chart exists to say exactly. */
const Y_AXIS_ALLOWANCE = 60;

/** One run's series for a set of columns; keeps the whole-run overview for resets. */
class RunSeries {
  constructor(run, columns, signal) {
    this.run = run;
    this.columns = columns.filter((c) => hasColumn(run, c));
    this.signal = signal;
    this.overview = null;
  }

  /**
   * The series over `range` (null: all of it) with about `points` samples of each channel. The
   * server keeps, in each of max_points / (2 * channels) buckets, the rows where a channel is
   * lowest and highest: so many buckets need max_points = points * channels.
   */
  async get(range, points) {
    // A full-resolution overview already holds every sample of any range.
    if (this.overview && (!range || !this.overview.decimated)) return this.overview;
    const res = await api.series(
      this.run.id,
      {
        channels: this.columns,
        t0: range?.[0],
        t1: range?.[1],
        maxPoints: points * this.columns.length,
      },
      { signal: this.signal },
    );
    if (!range) this.overview = res;
    return res;
  }
}

function column(res, name) {
  return res.data[res.columns.indexOf(name)];
}

function figureSection(id, title, note) {
  return h(
    'section',
    { class: 'figure card', 'data-figure': id },
    h('h3', {}, title),
    note && h('p', { class: 'figure-note' }, note),
  );
}

/** A chart's place on the page, with a loading indicator until the chart replaces it. */
function chartHolder(column, minHeight) {
  return h(
    'div',
    { class: 'chart', 'data-column': column, style: minHeight && `min-height:${minHeight}px` },
    h('div', { class: 'loading', role: 'status' }, h('span', { class: 'spinner' }), 'Loading…'),
  );
}

/** Removes the loading indicator of a holder whose chart has been drawn. */
function loaded(holder) {
  holder.querySelector(':scope > .loading')?.remove();
}

/**
 * The value of `ys` nearest to index `i` among its non-null values, or null where the series
 * has none (before its first or after its last sample: a run that ended early has no value
 * there). `span` is [first, last] index of its non-null values.
 */
function nearestValue(ys, i, [first, last]) {
  if (i < first || i > last) return null;
  for (let k = 0; ; k++) {
    if (ys[i - k] != null) return ys[i - k];
    if (ys[i + k] != null) return ys[i + k];
  }
}

/** [first, last] index of the non-null values of `ys` ([Infinity, -1] when there are none). */
function valueSpan(ys) {
  let first = 0;
  let last = ys.length - 1;
  while (first < ys.length && ys[first] == null) first++;
  while (last >= 0 && ys[last] == null) last--;
  return first > last ? [Infinity, -1] : [first, last];
}

/**
 * What the time figures and the path figure share: the runs' series sources and the order of
 * work that makes a page interactive soon. The empty figure is laid out first (its width says
 * how many points to ask for, and it keeps its place on the page), then the data is fetched,
 * and each chart is created with its data, so that it draws once.
 */
class Figure {
  constructor(entries, columnsOf, signal) {
    this.entries = entries;
    this.sources = new Map(
      entries.map((e) => [e.run.id, new RunSeries(e.run, columnsOf(e), signal)]),
    );
    this.widths = [];
  }

  /** Reads the widths of the laid-out figure (call for all figures before changing the page). */
  measure() {
    this.widths = this.holders.map((el) => el.clientWidth);
  }

  /** Fetches every run for `range` (null: all of it); resolves to a Map run id -> response. */
  async fetch(range, points) {
    return new Map(
      await Promise.all(
        this.entries.map(async (e) => [
          e.run.id,
          await this.sources.get(e.run.id).get(range, points),
        ]),
      ),
    );
  }

  /** Fetches and shows the whole run. */
  async first() {
    this.show(await this.fetch(null, this.firstPoints()), null);
  }

  destroy() {
    for (const chart of this.charts) chart?.destroy();
  }
}

/**
 * A figure of time charts, one chart per quantity, sharing the page's time group, and one
 * legend: a row per run, a column per chart with the value under the cursor.
 */
class TimeFigure extends Figure {
  constructor(parent, def, entries, group, signal) {
    super(entries, () => def.charts.map((c) => c.column), signal);
    this.group = group;
    this.title = def.title;
    this.specs = def.charts.map((c) => ({
      ...c,
      runs: entries.filter((e) => hasColumn(e.run, c.column)),
    }));
    // The shortest time axis: one recording interval of the slowest-recorded run.
    this.span = Math.max(...entries.map((e) => 1 / (e.run.series?.rate || 1)));
    this.holders = def.charts.map((c) => chartHolder(c.column, CHART_HEIGHT));
    this.legend = new Legend({
      rows: entries.map((e) => ({ label: runTitle(e.run), style: e.style })),
      columns: def.charts,
      onToggle: (row, shown) =>
        this.specs.forEach((spec, i) => {
          const j = spec.runs.indexOf(entries[row]);
          if (j >= 0) this.charts[i]?.show(j, shown);
        }),
    });
    // Runs of different plants overlay where their channels' names match: a chart of a channel
    // that some runs do not record says which runs it draws, and their legend cells say so.
    this.specs.forEach((spec, i) => {
      if (spec.runs.length === entries.length) return;
      entries.forEach((e, row) => {
        if (!spec.runs.includes(e)) this.legend.setAbsent(row, i);
      });
      const ids = spec.runs.map((e) => `#${e.run.id}`).join(', ');
      this.holders[i].prepend(
        h(
          'p',
          { class: 'chart-note', 'data-only': spec.column },
          `${spec.label}: only ${ids} ${spec.runs.length > 1 ? 'record' : 'records'} it`,
        ),
      );
    });
    const cols = def.charts.length === 4 ? 2 : Math.min(def.charts.length, 3);
    const section = figureSection(def.id, def.title);
    section.append(this.legend.el, h('div', { class: `chart-grid cols-${cols}` }, this.holders));
    parent.append(section);
    this.charts = [];
    this.spans = [];
    this.seq = 0;
  }

  firstPoints() {
    return pointsFor(this.widths[0] - Y_AXIS_ALLOWANCE);
  }

  /** Fetches and shows `range` (null: the whole run), for as many points as the chart is wide. */
  async load(range) {
    const seq = ++this.seq;
    const results = await this.fetch(range, pointsFor(this.charts[0].plotWidth));
    if (seq === this.seq) this.show(results, range);
  }

  show(results, range) {
    this.specs.forEach((spec, i) => {
      const tables = spec.runs.map((e) => {
        const res = results.get(e.run.id);
        return [res.data[0], column(res, spec.column)];
      });
      const data = tables.length === 1 ? tables[0] : uPlot.join(tables);
      this.spans[i] = data.slice(1).map(valueSpan);
      if (this.charts[i]) {
        this.charts[i].setData(data, range);
        return;
      }
      loaded(this.holders[i]);
      this.charts[i] = new TimeChart(this.holders[i], {
        width: this.widths[i],
        height: CHART_HEIGHT,
        group: this.group,
        data,
        label: spec.label,
        unit: spec.unit,
        span: this.span,
        series: spec.runs.map((e) => ({ ...e.style, label: runTitle(e.run) })),
        onCursor: (u) => this.cursorMoved(i, u),
      });
      this.holders[i].append(
        exportBar(() => ({ chart: this.charts[i], title: `${this.title}: ${spec.label}` })),
      );
    });
  }

  /** Shows in the legend the values of chart `i` under its cursor. */
  cursorMoved(i, u) {
    const { idx } = u.cursor;
    const spec = this.specs[i];
    if (idx == null) this.legend.setCursor(null);
    else this.legend.setCursor(`t = ${u.data[0][idx].toFixed(4)} s`);
    spec.runs.forEach((e, j) => {
      const v = idx == null ? null : nearestValue(u.data[j + 1], idx, this.spans[i][j]);
      this.legend.setValue(this.entries.indexOf(e), i, idx == null ? '' : num(v));
    });
  }
}

/**
 * Runs grouped by the desired path they follow (the same reference over the same horizon):
 * [{key, entries}] in the order of their first run.
 */
function byReference(entries) {
  const groups = new Map();
  for (const e of entries) {
    const key = JSON.stringify([e.run.scenario?.reference, e.run.scenario?.simulation?.duration]);
    if (!groups.has(key)) groups.set(key, []);
    groups.get(key).push(e);
  }
  return [...groups.values()];
}

/**
 * Fig. 5: the desired path drawn wide and light (grey when all runs follow the same one; else
 * each in the colour of the first run that follows it), each run's actual path in the run's
 * style and the path of each of its plant's declared points (a trailer's axle) dotted, a star
 * where each starts and a diamond where it ends; one legend naming every line. A time slider
 * marks at one instant each run's pose (an arrow at its heading) joined to its points, and the
 * reference pose.
 */
class PathFigure extends Figure {
  constructor(parent, entries, signal) {
    const planar = new Map(entries.map((e) => [e.run.id, planarChannels(e.run)]));
    super(entries, (e) => planarColumns(planar.get(e.run.id)), signal);
    this.planar = planar;
    const groups = byReference(entries).filter((g) => planar.get(g[0].run.id).xd);
    this.groups = groups;
    const common = groups.length === 1;
    this.common = common;
    const single = entries.length === 1;
    this.lines = [
      ...groups.map((g) => ({
        label: common
          ? 'desired path'
          : `desired path of ${g.map((e) => `#${e.run.id}`).join(', ')}`,
        style: common
          ? { color: lighter(SHARED_COLOR, 0.35), dash: [] }
          : { color: g[0].style.light, dash: g[0].style.dash },
        width: 5,
      })),
      ...entries.map((e) => ({
        label: runTitle(e.run),
        style: e.style,
        width: 1.75,
        markers: true,
      })),
      ...entries.flatMap((e) =>
        planar.get(e.run.id).points.map((p) => ({
          label: single ? p.name : `${p.name} of #${e.run.id}`,
          title: `${p.name} of ${runTitle(e.run)}`,
          style: { color: e.style.color, dash: [2, 3] },
          width: 1.5,
          markers: true,
        })),
      ),
    ];
    this.legend = new Legend({
      rows: this.lines,
      onToggle: (row, shown) => {
        this.charts[0]?.show(row, shown);
        this.charts[0]?.redraw();
      },
    });
    const points = entries.some((e) => planar.get(e.run.id).points.length);
    const section = figureSection(
      'fig5',
      'Fig. 5 — path in the plane',
      'Desired paths wide and light (in the colour of their first run when the runs follow ' +
        'different ones), actual paths in the style of their run' +
        (points ? ', the plant’s declared points dotted' : '') +
        '; ★ start, ◆ end. The slider marks, at one instant, each pose (an arrow at its ' +
        'heading)' +
        (points ? ' joined to its points' : '') +
        ' and the reference pose (hollow). Equal scales on both axes; drag to zoom a box.',
    );
    this.holders = [chartHolder('path')];
    this.holders[0].classList.add('path-chart');
    this.sliderHolder = h('div', { class: 'path-slider' });
    section.append(this.legend.el, this.holders[0], this.sliderHolder);
    parent.append(section);
    this.charts = [];
  }

  measure() {
    super.measure();
    this.holders[0].style.minHeight = `${Math.min(this.widths[0], PATH_MAX_SIZE)}px`;
  }

  firstPoints() {
    return pointsFor(Math.min(this.widths[0], PATH_MAX_SIZE) - Y_AXIS_ALLOWANCE);
  }

  /** The marks of the time slider, sampled from `results` (run id -> series). */
  marks(results) {
    const shown = (row) => () => this.legend.shown[row];
    const sampler = (res, x, y, heading, points) => (t) => {
      const i = nearestIndex(res.data[0], t);
      const at = (c) => column(res, c)?.[i];
      if (i < 0 || at(x) == null || at(y) == null) return null;
      return {
        x: at(x),
        y: at(y),
        heading: heading ? at(heading) : null,
        points: points
          .map((p) => ({ x: at(p.x), y: at(p.y) }))
          .filter((p) => p.x != null && p.y != null),
      };
    };
    return new PoseMarks({
      references: this.groups.map((g, k) => {
        const p = this.planar.get(g[0].run.id);
        return {
          color: this.common ? SHARED_COLOR : g[0].style.color,
          shown: shown(k),
          sample: sampler(results.get(g[0].run.id), p.xd, p.yd, p.headingd, []),
        };
      }),
      poses: this.entries.map((e, j) => {
        const p = this.planar.get(e.run.id);
        return {
          color: e.style.color,
          shown: shown(this.groups.length + j),
          sample: sampler(results.get(e.run.id), p.x, p.y, p.heading, p.points),
        };
      }),
    });
  }

  show(results) {
    const pair = (res, x, y) => [column(res, x), column(res, y)];
    const first = this.planar.get(this.entries[0].run.id);
    const [xName, yName] = [first.x, first.y].map((c) => pretty(c.slice(2)));
    const marks = this.marks(results);
    loaded(this.holders[0]);
    this.charts = [
      new PathChart(this.holders[0], {
        width: this.widths[0],
        maxSize: PATH_MAX_SIZE,
        xLabel: `${xName} (${first.unit})`,
        yLabel: `${yName} (${first.unit})`,
        overlay: marks,
        series: this.lines.map((l) => ({
          ...l.style,
          label: l.label,
          width: l.width,
          markers: l.markers,
        })),
        data: [
          null,
          ...this.groups.map((g) => {
            const p = this.planar.get(g[0].run.id);
            return pair(results.get(g[0].run.id), p.xd, p.yd);
          }),
          ...this.entries.map((e) => {
            const p = this.planar.get(e.run.id);
            return pair(results.get(e.run.id), p.x, p.y);
          }),
          ...this.entries.flatMap((e) =>
            this.planar.get(e.run.id).points.map((p) => pair(results.get(e.run.id), p.x, p.y)),
          ),
        ],
      }),
    ];
    this.holders[0].append(
      exportBar(() => ({ chart: this.charts[0], title: 'Fig. 5 — path in the plane' })),
    );
    const end = Math.max(...[...results.values()].map((res) => res.data[0].at(-1) ?? 0));
    this.slider = timeSlider(marks, end, () => this.charts[0].redraw());
    this.sliderHolder.replaceChildren(this.slider.el);
  }

  destroy() {
    this.slider?.stop();
    super.destroy();
  }
}

/**
 * All figures for `entries` ([{run, style}], runs that have recorded samples; style from
 * colors.js runStyle), appended to `parent`. `ready` settles when every chart has drawn its
 * first data.
 */
export class FigureBoard {
  constructor(parent, entries, { signal }) {
    parent.append(
      h(
        'p',
        { class: 'hint' },
        'Each legend shows the values under the cursor. Drag across a chart to zoom in (the ' +
          'time charts zoom together and fetch full detail), double-click to reset; press a ' +
          'name in a legend to hide or show that run.',
      ),
    );
    const group = new TimeGroup();
    const usable = (def) =>
      entries.filter((e) => def.charts.some((c) => hasColumn(e.run, c.column)));
    const withPath = entries.filter((e) => planarChannels(e.run));
    this.time = [];
    this.path = null;
    for (const def of timeFigures(entries.map((e) => e.run))) {
      const members = usable(def);
      if (members.length) this.time.push(new TimeFigure(parent, def, members, group, signal));
      if (def.id === 'fig4' && withPath.length)
        this.path = new PathFigure(parent, withPath, signal);
    }
    this.figures = [...this.time, this.path].filter(Boolean);
    for (const f of this.figures) f.measure();

    this.unsubscribe = group.subscribe((range) => {
      if (range) parent.dataset.range = range.map((t) => t.toFixed(4)).join(',');
      else delete parent.dataset.range;
      for (const f of this.time) f.load(range).catch(ignoreAbort);
    });
    // `data-ready` and the performance mark tell readers (and the browser tests) that every
    // chart has drawn.
    delete parent.dataset.ready;
    this.ready = Promise.all(this.figures.map((f) => f.first())).then(() => {
      parent.dataset.ready = 'true';
      performance.mark('nonholo:figures-ready');
    });
    this.parent = parent;
  }

  destroy() {
    delete this.parent.dataset.ready;
    delete this.parent.dataset.range;
    this.unsubscribe();
    for (const f of this.figures) f.destroy();
  }
}

function ignoreAbort(err) {
  if (err.name !== 'AbortError') throw err;
}
