// Bearer token for a server started with --token-file: asked for on the first 401, kept in
// sessionStorage (this tab only, gone when it closes), sent as `Authorization: Bearer` on REST and
// as a second WebSocket subprotocol (`bodhi.bearer.<token>`: browsers cannot set headers on a
// WebSocket, and a token in the URL would end up in proxy logs).
const KEY = 'bodhi.token';
const store = () => { try { return globalThis.sessionStorage ?? null; } catch { return null; } };

export function token() { return store()?.getItem(KEY) ?? ''; }
export function setToken(t) {
  const s = store();
  if (!s) return;
  if (t) s.setItem(KEY, t); else s.removeItem(KEY);
}

export function authHeaders(headers = {}) {
  const t = token();
  return t ? { ...headers, Authorization: `Bearer ${t}` } : { ...headers };
}

/** Subprotocols for new WebSocket(url, protocols): the server answers with "bodhi". */
export function wsProtocols() {
  const t = token();
  return t ? ['bodhi', `bodhi.bearer.${t}`] : ['bodhi'];
}

/** Asks the user; `ask` is injectable for tests. Returns true when a token was given. */
export function askToken(ask = (m) => globalThis.prompt?.(m)) {
  const t = (ask('This Bodhi server needs an access token:') ?? '').trim();
  setToken(t);
  return t !== '';
}

/**
 * fetch() with the token. On 401: if another request already got a new token meanwhile, retry
 * with it; else ask once and retry once. A token the server refused is forgotten.
 */
export async function authFetch(url, opts = {}, ask) {
  const used = token();
  const r = await fetch(url, { ...opts, headers: authHeaders(opts.headers) });
  if (r.status !== 401) return r;
  if (token() === used) {
    if (used) setToken('');
    if (!askToken(ask)) return r;
  }
  return fetch(url, { ...opts, headers: authHeaders(opts.headers) });
}
