// Fetch wrappers for the study routes of the API (see api.js for errors and problem+json).
import { apiRequest as request } from './api.js';

/** "?a=1&b=2" of the params that have a value. */
function search(params) {
  const q = new URLSearchParams(
    Object.entries(params).filter(([, v]) => v != null && v !== ''),
  ).toString();
  return q ? `?${q}` : '';
}

export const studyApi = {
  /** {studies: [Summary...], next_cursor} newest first; filters: limit, cursor, status, q. */
  list: (filters, opts) => request('GET', `/api/studies${search(filters)}`, opts),
  /** Summary + document + statistics. */
  get: (id, opts) => request('GET', `/api/studies/${id}`, opts),
  /** 202: the study's Summary (its id names /studies/{id}). */
  submit: (doc, opts) => request('POST', '/api/studies', { ...opts, body: doc }),
  cancel: (id, opts) => request('POST', `/api/studies/${id}/cancel`, opts),
  /** Runs what is missing of an ended, incomplete study again (on Slurm: the missing shards). */
  resume: (id, opts) => request('POST', `/api/studies/${id}/resume`, opts),
  remove: (id, opts) => request('DELETE', `/api/studies/${id}`, opts),
  /** {parameters, metrics, samples: [...], next_cursor}; query: controller, status, sort, limit. */
  samples: (id, query, opts) => request('GET', `/api/studies/${id}/samples${search(query)}`, opts),
  /** {x, y, controllers: [{index, label, sample, x, y, failed}]}. */
  scatter: (id, { x, y, maxPoints }, opts) =>
    request('GET', `/api/studies/${id}/scatter${search({ x, y, max_points: maxPoints })}`, opts),
  /** Re-simulates sample k with full series: the job of its runs. */
  resimulate: (id, k, opts) => request('POST', `/api/studies/${id}/samples/${k}/runs`, opts),
  /** Studies side by side on one metric: {metric, unit, studies, paired, reason}. */
  compare: (ids, metric, opts) =>
    request('GET', `/api/studies/compare${search({ ids: ids.join(','), metric })}`, opts),
  presets: (opts) => request('GET', '/api/study-presets', opts),
  preset: (name, opts) => request('GET', `/api/study-presets/${encodeURIComponent(name)}`, opts),
  /** The numeric fields of a preset's scenario (by name) or of a scenario document. */
  fields: (base, opts) =>
    typeof base === 'string'
      ? request('GET', `/api/scenario-fields${search({ preset: base })}`, opts)
      : request('POST', '/api/scenario-fields', { ...opts, body: base }),
};

/** Download links (plain navigations). */
export const studyDownloads = {
  csv: (id) => `/api/studies/${id}/samples?format=csv`,
  json: (id) => `/api/studies/${id}`,
};
