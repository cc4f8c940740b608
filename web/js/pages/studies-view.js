// Study view ("/studies/{id}"): what the study is, its statistics with the controllers side by
// side, the paired win rates, the ECDF of each Table I norm, each metric against each varied
// parameter, the heat map of a two-parameter grid and the worst samples. Everything is
// aggregated by the server (statistics, thinned scatter points, one page of samples), so the
// page of a study of any size loads a few hundred kilobytes. While the study runs the page
// polls it and fills in; a click on any sample re-simulates it and opens the compare view.
// Each panel is a module of ../study-view/ ({node, update(study), destroy()}); this page lays
// them out, polls the study and hands each new state to every panel.
import { api } from '../api.js';
import { h, replace } from '../dom.js';
import { isActive } from '../runs.js';
import { withPlantFacts } from '../study-metrics.js';
import { studyApi } from '../study-api.js';
import { ecdfPanel } from '../study-view/ecdf.js';
import { headPanel } from '../study-view/head.js';
import { heatMapPanel } from '../study-view/heat-map.js';
import { scatterPanel } from '../study-view/scatter.js';
import { sensitivityPanel } from '../study-view/sensitivity.js';
import { statisticsPanel } from '../study-view/statistics.js';
import { summaryPanel } from '../study-view/summary.js';
import { tuningPanel } from '../study-view/tuning.js';
import { worstPanel } from '../study-view/worst.js';
import { statisticsOf, toggle } from '../study-view/widgets.js';
import { errorBox, poll } from '../ui.js';

const POLL_MS = 1000;

/**
 * The description of the plant a study's base scenario simulates (inline, or a built-in named by
 * the scenario or by its preset), whose parameters' units and docs label the study's axes; null
 * for the robot's flat fields.
 */
async function plantDescription(doc, signal) {
  const base = doc?.base?.preset ? await api.preset(doc.base.preset, { signal }) : doc?.base;
  const model = base?.plant?.model;
  if (typeof model === 'string') return api.plant(model, { signal });
  return model && typeof model === 'object' ? model : null;
}

export async function studyPage(ctx) {
  const id = Number(ctx.params[0]);
  const root = h('div', { class: 'study-view', 'data-study': id });
  const notice = h('div');
  replace(ctx.outlet, root);

  let busy = false;
  let refresh = null;
  /** What the panels share: the study's id, the page's context and actions, the log scale. */
  const view = {
    id,
    ctx,
    logMetric: false,
    notify: (node) => replace(notice, node),
    /** Re-simulates sample k with every controller and opens the compare view of its runs. */
    async pick(k) {
      if (busy) return;
      busy = true;
      view.notify(
        h(
          'p',
          { class: 'card muted', 'data-resimulating': k },
          `Re-simulating sample ${k} with full series…`,
        ),
      );
      try {
        const job = await studyApi.resimulate(id, k, { signal: ctx.signal });
        const compare = job.compare ?? `/compare?runs=${job.run_ids.join(',')}`;
        ctx.navigate(`${compare}&study=${id}&sample=${k}`);
      } catch (err) {
        busy = false;
        if (err.name !== 'AbortError') view.notify(errorBox(err));
      }
    },
    /** POSTs a study action (studyApi.cancel or studyApi.resume), then refreshes the page. */
    async act(action) {
      try {
        await action(id, { signal: ctx.signal });
        refresh();
      } catch (err) {
        if (err.name !== 'AbortError') view.notify(errorBox(err));
      }
    },
  };
  const head = headPanel(view);
  const summary = summaryPanel();
  root.append(head.node, notice, summary.node);
  /** The panels built with the study's first state, in the order of the page. */
  let panels = null;
  let figures = null;
  ctx.onLeave(() => {
    for (const p of panels ?? []) p.destroy();
  });

  function build(study) {
    const tuned = Boolean(statisticsOf(study).tuning);
    const tuning = tuned ? tuningPanel(view, study) : null;
    const ecdf = ecdfPanel(view, study);
    const heat = heatMapPanel(view, study);
    const sensitivity = tuned ? null : sensitivityPanel(view, study);
    const scatter = scatterPanel(view, study);
    const worst = worstPanel(view, study);
    const statistics = statisticsPanel(view, study, tuned);
    figures = { tuning, ecdf, heat, scatter, worst };
    panels = [tuning, statistics, ecdf, heat, sensitivity, scatter, worst].filter(Boolean);
    root.append(
      ...(tuning ? [tuning.node] : []),
      statistics.node,
      toggle(
        'log-metric',
        'log scale for the metrics (ECDF x, scatter y, heat map colours)',
        view.logMetric,
        (on) => {
          view.logMetric = on;
          ecdf.update(latest);
          heat?.update(latest);
          scatter.relog();
        },
        'toggle log-toggle',
      ),
      h('div', { class: 'study-figures' }, ecdf.node, heat?.node, sensitivity?.node, scatter.node),
      worst.node,
    );
    ecdf.update(study);
    heat?.update(study);
    sensitivity?.update(study);
    tuning?.update(study);
  }

  /** The study as last polled, and its plant's description (a promise, once asked). */
  let latest = null;
  let plant = null;
  let lastDone = -1;
  let lastStatus = '';
  refresh = poll(
    ctx,
    POLL_MS,
    async () => {
      const study = await studyApi.get(id, { signal: ctx.signal });
      // Without its description (not found, or a server without plants) the pointers label.
      plant ??= plantDescription(study.document, ctx.signal).catch((err) => {
        if (err.name === 'AbortError') throw err;
        return null;
      });
      study.parameters = withPlantFacts(study.parameters ?? [], await plant);
      latest = study;
      document.title = `Study #${study.id} ${study.name} · nonholo`;
      notice.replaceChildren();
      head.update(study);
      const changed = study.samples_done !== lastDone || study.status !== lastStatus;
      if (!panels) {
        summary.update(study);
        build(study);
        await Promise.all([figures.worst.load(), figures.tuning?.load()]);
        root.dataset.ready = 'true';
        performance.mark('nonholo:study-ready');
        figures.heat?.load();
        figures.scatter.prefetch();
      } else if (changed) {
        summary.update(study);
        await Promise.all(panels.map((p) => p.update(study)));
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
