// The paper's Table I, and which runs it belongs beside: a run whose resolved scenario is the
// paper preset's (every default applied), in everything that changes its numbers
// (scenarios.js: name, description and labels do not; nor do the job's other controllers).
import { api } from './api.js';
import { sameRun } from './scenarios.js';

const PAPER_PRESET = 'paper-cdc2022';

/** Table I of Tao, Roy, Baldi (CDC 2022): norms of e_q, e_u and tau per controller. */
const PAPER_TABLE1 = {
  single_stage: { e_q: 209.17, e_u: 172.52, tau: 63.5 },
  double_stage: { e_q: 298.06, e_u: 116.18, tau: 294.17 },
};

let preset = null;

/** The resolved paper preset, fetched once per page load; null when the server has none. */
function paperPreset() {
  preset ??= api.resolvedPreset(PAPER_PRESET).catch(() => {
    preset = null;
    return null;
  });
  return preset;
}

/**
 * The paper's Table I row for each run ([run] -> [row or null]): only for full runs (with
 * their scenario) of the paper preset that reached its horizon.
 */
export async function paperRows(runs) {
  const candidates = runs.filter(
    (r) => r.status === 'succeeded' && r.scenario && PAPER_TABLE1[r.controller],
  );
  const reference = candidates.length ? await paperPreset() : null;
  return runs.map((r) =>
    reference && candidates.includes(r) && sameRun(r.scenario, r.controller_index, reference)
      ? PAPER_TABLE1[r.controller]
      : null,
  );
}
