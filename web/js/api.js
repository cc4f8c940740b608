// Fetch wrappers for the nonholo HTTP API. Every failure becomes an ApiError that carries the
// server's application/problem+json document (title, detail, errors[{pointer, message}]).

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.status = status;
    this.problem = { title: `HTTP ${status}`, errors: [], ...problem };
  }
}

async function request(method, path, { body, signal } = {}) {
  let res;
  try {
    res = await fetch(path, {
      method,
      signal,
      headers:
        body === undefined
          ? { Accept: 'application/json' }
          : { Accept: 'application/json', 'Content-Type': 'application/json' },
      body: body === undefined ? undefined : JSON.stringify(body),
    });
  } catch (err) {
    if (err.name === 'AbortError') throw err;
    throw new ApiError(0, { title: 'The server cannot be reached', detail: err.message });
  }
  const type = res.headers.get('Content-Type') || '';
  const data = type.includes('json') ? await res.json() : await res.text();
  if (!res.ok) {
    throw new ApiError(
      res.status,
      typeof data === 'object' && data ? data : { title: res.statusText, detail: String(data) },
    );
  }
  return data;
}

function query(params) {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(params)) if (v != null && v !== '') q.set(k, v);
  const s = q.toString();
  return s ? `?${s}` : '';
}

export const api = {
  presets: (opts) => request('GET', '/api/presets', opts),
  preset: (name, opts) => request('GET', `/api/presets/${encodeURIComponent(name)}`, opts),
  /** {runs: [...], next_cursor} newest first; filters: limit, cursor, status, controller, q. */
  runs: (filters, opts) => request('GET', `/api/runs${query(filters)}`, opts),
  run: (id, opts) => request('GET', `/api/runs/${id}`, opts),
  job: (id, opts) => request('GET', `/api/jobs/${id}`, opts),
  /** Columnar series; `channels` is a list of column or group names. */
  series: (id, { channels, t0, t1, maxPoints }, opts) =>
    request(
      'GET',
      `/api/runs/${id}/series${query({
        channels: channels.join(','),
        t0,
        t1,
        max_points: maxPoints,
      })}`,
      opts,
    ),
  submit: (scenario, opts) => request('POST', '/api/runs', { ...opts, body: scenario }),
  cancel: (id, opts) => request('POST', `/api/runs/${id}/cancel`, opts),
  remove: (id, opts) => request('DELETE', `/api/runs/${id}`, opts),
  compare: (ids, opts) =>
    request('GET', `/api/compare${query({ runs: ids.join(','), all: 'true' })}`, opts),
};

/** Download links (plain navigations, not fetches). */
export const downloads = {
  csv: (id) => `/api/runs/${id}/series?format=csv`,
  json: (id) => `/api/runs/${id}`,
};

/** Any route of the API, for the wrappers of other resources (study-api.js). */
export { request as apiRequest };
