// Fetch wrappers for the nonholo HTTP API. Every failure becomes an ApiError that carries the
// server's application/problem+json document (title, detail, errors[{pointer, message}]).
// A 401 asks for the server's access token (onTokenNeeded) and sends the request again with it.
import { queryString } from './router.js';

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.status = status;
    this.problem = { title: `HTTP ${status}`, errors: [], ...problem };
  }
}

const TOKEN_KEY = 'nonholo:token';
let askToken = null;
let asking = null;

/**
 * Sets how the access token of a server started with --token is asked for: `ask({refused})`
 * resolves to the token, or null when the reader declines; `refused` says that the token sent
 * was wrong. The token is kept in sessionStorage: for this tab, until it is closed.
 */
export function onTokenNeeded(ask) {
  askToken = ask;
}

/** One question at a time, however many requests were refused together. */
function newToken(refused) {
  asking ??= Promise.resolve(askToken({ refused })).finally(() => {
    asking = null;
  });
  return asking;
}

async function request(method, path, { body, signal } = {}) {
  for (;;) {
    const token = sessionStorage.getItem(TOKEN_KEY);
    const headers = { Accept: 'application/json' };
    if (body !== undefined) headers['Content-Type'] = 'application/json';
    if (token) headers.Authorization = `Bearer ${token}`;
    let res;
    try {
      res = await fetch(path, {
        method,
        signal,
        headers,
        body: body === undefined ? undefined : JSON.stringify(body),
      });
    } catch (err) {
      if (err.name === 'AbortError') throw err;
      throw new ApiError(0, { title: 'The server cannot be reached', detail: err.message });
    }
    if (res.status === 401 && askToken) {
      const next = await newToken(token != null);
      signal?.throwIfAborted();
      if (next) {
        sessionStorage.setItem(TOKEN_KEY, next);
        continue;
      }
      sessionStorage.removeItem(TOKEN_KEY);
      throw new ApiError(401, {
        title: token ? 'The access token was refused' : 'This server needs an access token',
        detail:
          'Nothing was changed. The server was started with --token (or NONHOLO_TOKEN); ' +
          'try again and enter that token.',
      });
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
}

export const api = {
  presets: (opts) => request('GET', '/api/presets', opts),
  preset: (name, opts) => request('GET', `/api/presets/${encodeURIComponent(name)}`, opts),
  /** The preset as the engine would run it: every default applied. */
  resolvedPreset: (name, opts) =>
    request('GET', `/api/presets/${encodeURIComponent(name)}?resolved=true`, opts),
  /** The built-in plant descriptions: [{name, description, n, m, r, coordinates}]. */
  plants: (opts) => request('GET', '/api/plants', opts),
  /** A built-in plant's description (SPEC 9.1). */
  plant: (name, opts) => request('GET', `/api/plants/${encodeURIComponent(name)}`, opts),
  /** The load-time report of a description (SPEC 9.3); a 422's errors name the expression. */
  checkPlant: (description, opts) =>
    request('POST', '/api/plants/check', { ...opts, body: description }),
  /** {runs: [...], next_cursor} newest first; filters: limit, cursor, status, controller, q. */
  runs: (filters, opts) => request('GET', `/api/runs${queryString(filters)}`, opts),
  run: (id, opts) => request('GET', `/api/runs/${id}`, opts),
  job: (id, opts) => request('GET', `/api/jobs/${id}`, opts),
  /** Columnar series; `channels` is a list of column or group names. */
  series: (id, { channels, t0, t1, maxPoints }, opts) =>
    request(
      'GET',
      `/api/runs/${id}/series${queryString({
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
    request('GET', `/api/compare${queryString({ runs: ids.join(','), all: 'true' })}`, opts),
};

/** Download links (plain navigations, not fetches). */
export const downloads = {
  csv: (id) => `/api/runs/${id}/series?format=csv`,
  json: (id) => `/api/runs/${id}`,
};

/** Any route of the API, for the wrappers of other resources (study-api.js). */
export { request as apiRequest };
