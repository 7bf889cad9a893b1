// Bearer token for a server started with --token-file: typed into the page's token form (or given
// once as a `#token=` link), kept in sessionStorage (this tab only, gone when it closes), sent as
// `Authorization: Bearer` on REST and as a second WebSocket subprotocol (`bodhi.bearer.<token>`:
// browsers cannot set headers on a WebSocket, and a token in the URL would end up in proxy logs).
// Nothing here asks the user: a 401 is announced on `authEvents` and the page shows its form.
const KEY = 'bodhi.token';
const store = () => { try { return globalThis.sessionStorage ?? null; } catch { return null; } };

export function token() { return store()?.getItem(KEY) ?? ''; }
export function setToken(t) {
  const s = store();
  if (!s) return;
  if (t) s.setItem(KEY, t); else s.removeItem(KEY);
}

/** 'needed' events, detail {reason}: 'required' (no token was sent) or 'refused' (one was). */
export const authEvents = new EventTarget();

/**
 * Takes a token from a `#token=...` fragment (a link someone was given: the fragment never reaches
 * the server) and removes it from the address bar, keeping any other fragment. Returns whether
 * one was there.
 */
export function takeTokenFromHash(loc = globalThis.location, hist = globalThis.history) {
  const m = /^#(?:(.*?)&)?token=([^&]*)(?:&(.*))?$/.exec(loc?.hash ?? '');
  if (!m) return false;
  let t = '';
  try { t = decodeURIComponent(m[2]).trim(); } catch { /* a malformed escape: no token */ }
  setToken(t);
  const rest = [m[1], m[3]].filter(Boolean).join('&');
  hist?.replaceState(hist.state, '', `${loc.pathname}${loc.search}${rest ? `#${rest}` : ''}`);
  return t !== '';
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

/**
 * fetch() with the token. A 401 is returned as it is, never retried: a token the server refused
 * is forgotten, and `authEvents` says a token is needed and why. Whoever shows the form retries
 * once the user gave one.
 */
export async function authFetch(url, opts = {}) {
  const used = token();
  const r = await fetch(url, { ...opts, headers: authHeaders(opts.headers) });
  if (r.status === 401) {
    if (used && token() === used) setToken('');
    authEvents.dispatchEvent(new CustomEvent('needed', { detail: { reason: used ? 'refused' : 'required' } }));
  }
  return r;
}
