// The WebSocket to /api/v1/stream: sequence numbers on every message, send times for the
// input-to-frame latency, and reconnect with capped exponential backoff. A server that wants a
// token (401) is not retried: the state is 'auth' until connect() is called with one.
import { parseFrame } from './protocol.js';
import { authFetch, authHeaders, wsProtocols } from './auth.js';

export class Connection extends EventTarget {
  constructor(url, base = '') {
    super();
    this.url = url;
    this.base = base;
    this.sessionId = null; // REST session this client created; survives reconnects
    this.makeSession = null; // () => {desc, fps} for a new session
    this.ws = null;
    this.state = 'idle';
    this.seq = 0;
    this.helloSeq = 0; // this.seq when the current socket's hello came: older seqs went elsewhere
    this.attempts = 0; // connect() calls (each failed one costs the console a network error)
    this.sentAt = new Map(); // seq -> performance.now() at send
    this.bytesIn = 0;
    this.retryMs = 500;
    this.retryAt = 0;
    this.timer = null;
    this.session = null;
  }

  /**
   * Opens the stream. The session is created by REST first (POST /api/v1/sessions with the
   * client's desc) and joined with ?session=ID, so the very first frame is already the size and
   * quality the client wants: a socket-created session would first render the server's default
   * 1280x720 desc, which costs seconds on a CPU renderer. After a drop the same session is
   * rejoined while the server still has it (GET says so), else a new one is made.
   */
  async connect() {
    clearTimeout(this.timer);
    this.attempts++;
    this.setState('connecting');
    let id = this.sessionId;
    try {
      if (id) {
        const r = await authFetch(`${this.base}/api/v1/sessions/${encodeURIComponent(id)}`, { cache: 'no-store' });
        if (r.status === 401) { this.setState('auth'); return; }
        if (!r.ok) id = null;
      }
      if (!id) {
        const r = await authFetch(`${this.base}/api/v1/sessions`, {
          method: 'POST', headers: { 'Content-Type': 'application/json' },
          body: JSON.stringify(this.makeSession?.() ?? {}),
        });
        if (r.status === 401) { this.setState('auth'); return; }
        if (!r.ok) {
          const err = await r.json().catch(() => null);
          this.emit('session_error', err?.error ?? { code: `http_${r.status}` });
          throw new Error(`POST /sessions: HTTP ${r.status}`);
        }
        id = (await r.json()).id;
      }
    } catch (e) {
      this.lastError = e.message;
      this.scheduleRetry();
      return;
    }
    this.sessionId = id;
    let ws;
    try {
      ws = new WebSocket(`${this.url}?session=${encodeURIComponent(id)}`, wsProtocols());
    } catch (e) {
      this.scheduleRetry();
      return;
    }
    ws.binaryType = 'arraybuffer';
    this.ws = ws;
    ws.onmessage = (ev) => {
      if (typeof ev.data === 'string') {
        let msg;
        try { msg = JSON.parse(ev.data); } catch { return; }
        if (msg.type === 'hello') {
          this.session = msg.session;
          this.helloSeq = this.seq;
          this.retryMs = 500;
          this.setState('live');
        }
        this.emit('message', msg);
        return;
      }
      this.bytesIn += ev.data.byteLength;
      let f;
      try { f = parseFrame(ev.data); } catch (e) { this.emit('message', { type: 'error', error: { code: 'bad_frame', message: e.message } }); return; }
      f.receivedAt = performance.now();
      f.bytes = ev.data.byteLength;
      f.sentAt = this.sentAt.get(f.inputSeq);
      // Every seq up to the echoed one is reflected in this frame: forget them.
      for (const s of this.sentAt.keys()) if (s <= f.inputSeq) this.sentAt.delete(s); else break;
      this.emit('frame', f);
    };
    ws.onclose = (ev) => {
      if (this.ws !== ws) return;
      this.ws = null;
      this.session = null;
      this.sentAt.clear();
      this.emit('closed', { code: ev.code, reason: ev.reason });
      this.scheduleRetry();
    };
    ws.onerror = () => {}; // onclose follows and handles it
  }

  scheduleRetry() {
    const wait = this.retryMs;
    this.retryMs = Math.min(5000, this.retryMs * 2);
    this.retryAt = performance.now() + wait;
    this.setState('disconnected');
    this.timer = setTimeout(() => this.connect(), wait);
  }

  /** Ends the REST session (page closing); the server's --session-idle would expire it anyway. */
  endSession() {
    if (!this.sessionId) return;
    fetch(`${this.base}/api/v1/sessions/${encodeURIComponent(this.sessionId)}`, { method: 'DELETE', keepalive: true, headers: authHeaders() }).catch(() => {});
    this.sessionId = null;
  }

  /** Reconnect now (the "retry" button). */
  retryNow() {
    if (this.state === 'disconnected') this.connect();
  }

  /**
   * The newest seq sent on this socket, 0 when none: what a frame of this session can echo. A
   * session made or rejoined after a drop holds the client's whole state from before, but its
   * frames echo only the seqs it was sent (a new one starts at 0).
   */
  sentSeq() { return this.seq > this.helloSeq ? this.seq : 0; }

  /** Sends a typed message with the next seq; returns the seq (0 when not connected). */
  send(type, body = {}) {
    if (!this.ws || this.ws.readyState !== WebSocket.OPEN) return 0;
    const seq = ++this.seq;
    this.sentAt.set(seq, performance.now());
    if (this.sentAt.size > 512) this.sentAt.delete(this.sentAt.keys().next().value);
    this.ws.send(JSON.stringify({ type, seq, ...body }));
    return seq;
  }
  /** Messages without a seq (stream, stats). */
  sendRaw(obj) {
    if (this.ws && this.ws.readyState === WebSocket.OPEN) this.ws.send(JSON.stringify(obj));
  }

  setState(s) {
    if (this.state === s) return;
    this.state = s;
    this.emit('state', { state: s });
  }
  emit(name, detail) {
    this.dispatchEvent(new CustomEvent(name, { detail }));
  }
}
