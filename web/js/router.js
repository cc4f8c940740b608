// A small history-API router. A page is `async (ctx) => void`; ctx gives the outlet element,
// the route's captures, the query, an AbortSignal that fires when the page is left, and
// `onLeave` to register cleanups (timers, charts).

export function createRouter(routes, outlet, { onChange } = {}) {
  let current = null;

  async function render() {
    if (current) current.leave();
    const url = new URL(window.location.href);
    const route = routes.find((r) => r.pattern.test(url.pathname));
    const controller = new AbortController();
    const cleanups = [];
    current = {
      leave() {
        controller.abort();
        for (const fn of cleanups.splice(0)) fn();
      },
    };
    const ctx = {
      outlet,
      params: url.pathname.match(route.pattern)?.slice(1) ?? [],
      query: url.searchParams,
      signal: controller.signal,
      onLeave: (fn) => cleanups.push(fn),
      navigate,
      /** Updates the query string of the current page without rendering it again. */
      replaceQuery(params) {
        const q = new URLSearchParams();
        for (const [k, v] of Object.entries(params)) if (v != null && v !== '') q.set(k, v);
        const s = q.toString();
        history.replaceState(null, '', `${url.pathname}${s ? `?${s}` : ''}`);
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
      window.addEventListener('popstate', render);
      return render();
    },
    navigate,
  };
}
