// A small history-API router. A page is `async (ctx) => void`; ctx gives the outlet element,
// the route's captures, the query, an AbortSignal that fires when the page is left, and
// `onLeave` to register cleanups (timers, charts). A page whose state lives in its query (a
// page of a list, its filters) can make each change a history entry with `setQuery` and follow
// Back and Forward itself with `onQueryChange`, instead of being rendered again.

/** "?a=1&b=2" of the params that have a value ("" when none has). */
export function queryString(params) {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(params)) if (v != null && v !== '') q.set(k, v);
  const s = q.toString();
  return s ? `?${s}` : '';
}

export function createRouter(routes, outlet, { onChange } = {}) {
  let current = null;

  async function render() {
    if (current) current.leave();
    const url = new URL(window.location.href);
    const route = routes.find((r) => r.pattern.test(url.pathname));
    const controller = new AbortController();
    const cleanups = [];
    const page = {
      path: url.pathname,
      onQuery: null,
      leave() {
        controller.abort();
        for (const fn of cleanups.splice(0)) fn();
      },
    };
    current = page;
    const ctx = {
      outlet,
      params: url.pathname.match(route.pattern)?.slice(1) ?? [],
      query: url.searchParams,
      signal: controller.signal,
      onLeave: (fn) => cleanups.push(fn),
      navigate,
      /** What `saveState` kept in this history entry (it survives Back, Forward and reload). */
      state: history.state,
      /** Keeps `state` (structured-cloneable) in the current history entry. */
      saveState(state) {
        history.replaceState(state, '', window.location.href);
      },
      /**
       * Sets the query of the current page without rendering it again: a new history entry with
       * `push`, else in place (the entry's saved state is kept then).
       */
      setQuery(params, { push = false } = {}) {
        const href = `${url.pathname}${queryString(params)}`;
        if (push) history.pushState(null, '', href);
        else history.replaceState(history.state, '', href);
      },
      /** Back or Forward to another query of this page calls `fn(query)` instead of a render. */
      onQueryChange(fn) {
        page.onQuery = fn;
      },
    };
    outlet.replaceChildren();
    onChange?.(url, route);
    try {
      await route.page(ctx);
    } catch (err) {
      if (err.name !== 'AbortError') throw err;
    }
  }

  function navigate(href, { replace = false } = {}) {
    history[replace ? 'replaceState' : 'pushState'](null, '', href);
    window.scrollTo(0, 0);
    return render();
  }

  function onPopState() {
    const url = new URL(window.location.href);
    if (current?.onQuery && url.pathname === current.path) current.onQuery(url.searchParams);
    else render();
  }

  function onClick(event) {
    if (event.defaultPrevented || event.button !== 0) return;
    if (event.metaKey || event.ctrlKey || event.shiftKey || event.altKey) return;
    const a = event.target.closest('a[href]');
    if (!a || a.target || a.hasAttribute('download')) return;
    const url = new URL(a.href);
    if (url.origin !== window.location.origin || url.pathname.startsWith('/api/')) return;
    event.preventDefault();
    navigate(url.pathname + url.search);
  }

  return {
    start() {
      document.addEventListener('click', onClick);
      window.addEventListener('popstate', onPopState);
      return render();
    },
    navigate,
  };
}
