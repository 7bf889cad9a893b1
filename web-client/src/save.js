// Saving a stage at full quality (REST: POST /api/v1/render with the session's current desc) and
// the toast that says how it went. What they use comes in explicitly (`app`): the connection, the
// view state, the size rule, the toast and the fetch that carries the access token.

/** A toast on `el`: `toast(msg, ms)` shows msg for ms, replacing the one shown. */
export function createToast(el) {
  let timer = 0;
  return (msg, ms = 4000) => {
    el.textContent = msg;
    el.classList.add('show');
    clearTimeout(timer);
    timer = setTimeout(() => el.classList.remove('show'), ms);
  };
}

/** The render request for `stage` as `format`: the session's desc at the single view's full size. */
export function saveRequest(sessionDesc, stage, format, size) {
  const desc = { ...sessionDesc };
  delete desc.stage;
  return { ...desc, stages: [stage], format, ...size };
}

/**
 * Renders `stage` as `format` through REST and downloads it. `app`: { conn, state, fullSize()
 * (the single view's size at full quality), toast, fetch }.
 */
export async function saveStage(app, stage, format) {
  const { conn, toast } = app;
  if (!conn.session) { toast('not connected'); return; }
  toast(`rendering ${stage} as ${format.toUpperCase()}…`, 60000);
  try {
    const r = await app.fetch(`/api/v1/sessions/${encodeURIComponent(conn.session)}`);
    if (!r.ok) throw new Error(`session: HTTP ${r.status}`);
    const { desc } = await r.json();
    const full = app.fullSize();
    const res = await app.fetch('/api/v1/render', { method: 'POST',
      body: JSON.stringify(saveRequest(desc, stage, format, full)),
      headers: { 'Content-Type': 'application/json' } });
    if (!res.ok) {
      const err = await res.json().catch(() => ({}));
      throw new Error(err.error?.message ?? `HTTP ${res.status}`);
    }
    const blob = await res.blob();
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = `bodhi-${stage}-${res.headers.get('X-Bodhi-Frame-Id') ?? ''}.${format}`;
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
    toast(`saved ${a.download} (${full.width}×${full.height}, ${(blob.size / 1024).toFixed(0)} kB)`);
  } catch (e) {
    toast(`save failed: ${e.message}`);
  }
}
