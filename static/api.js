// mecanum-sim explorer: talking to the simulation API: POSTs that wait out
// a busy server (503) politely and say where they stand in its queue, and
// error replies read into the API's error shape.
import { setStatus } from './status.js';

// Seconds to wait after a 503: at least the server's Retry-After (seconds or
// an HTTP date), plus up to half again at random, so that a class of thirty
// pages refused together does not come back together; without Retry-After,
// 1, 2, 4, 8... s (at most 16), each spread over 0.5-1.5 x.
export function retryDelay(attempt, retryAfter, random = Math.random) {
  let ra = null;
  if (retryAfter && /^\d+$/.test(retryAfter.trim())) ra = Number(retryAfter);
  else if (retryAfter && !Number.isNaN(Date.parse(retryAfter))) ra = Math.max(0, (Date.parse(retryAfter) - Date.now()) / 1000);
  if (ra !== null) return Math.min(ra, 60) * (1 + 0.5 * random());
  return Math.min(2 ** (attempt - 1), 16) * (0.5 + random());
}

// While a request has been pending for more than a second, ask the server
// where it stands (GET /api/v1/queue?id=, the id the POST carried as
// X-Request-Id): the requests the fair queue starts before it.  A server
// that cannot say (no `request` in the answer) gets its queue's length said
// as a length; a server without that endpoint (404) or any failure just
// stops the polling, quietly.
let queueMissing = false; // a 404 once: this server has no queue endpoint
function queueText(q) {
  const eta = (s) => (Number.isFinite(s) && s > 0 ? `, about ${Math.ceil(s)} s` : '');
  const r = q.request;
  if (r && r.waiting) return `Waiting in the queue: ${r.ahead === 0 ? 'yours is next' : `${r.ahead} request${r.ahead === 1 ? '' : 's'} ahead of yours`}${eta(r.est_wait_s)}…`;
  if (r) return 'Running (no longer waiting in the queue)…';
  return q.waiting > 0 ? `Waiting: ${q.waiting} request${q.waiting === 1 ? '' : 's'} in the server's queue${eta(q.est_wait_s)}…` : null;
}
function watchQueue(say, id) {
  let stopped = queueMissing, timer = null;
  const poll = async () => {
    if (stopped) return;
    try {
      const r = await fetch(`/api/v1/queue?id=${id}`, { headers: { Accept: 'application/json' } });
      if (r.status === 404) queueMissing = true;
      if (!r.ok || stopped) { stopped = true; return; }
      const q = await r.json();
      if (stopped) return;
      const text = queueText(q);
      if (text) say(text);
      timer = setTimeout(poll, 1000);
    } catch { stopped = true; }
  };
  timer = setTimeout(poll, 1000);
  return () => { stopped = true; clearTimeout(timer); };
}

// A request's own id for the queue (X-Request-Id): 128 random bits, base64url.
const requestId = () => btoa(String.fromCharCode(...crypto.getRandomValues(new Uint8Array(16))))
  .replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');

// headers: more request headers (live mode's X-Live-Session, live.js).
export async function post(path, body, accept, say = (t) => setStatus(t, 'busy'), headers = {}) {
  for (let attempt = 1; ; attempt++) {
    const id = requestId();
    const stop = watchQueue(say, id);
    let resp;
    try {
      resp = await fetch(path, {
        method: 'POST', body, headers: { 'Content-Type': 'application/json', Accept: accept || 'application/json', 'X-Request-Id': id, ...headers },
      });
    } finally {
      stop();
    }
    if (resp.status !== 503 || attempt >= 6) return resp;
    const wait = retryDelay(attempt, resp.headers.get('Retry-After'));
    say(`The server is busy (all workers occupied); retrying in ${wait.toFixed(1)} s (attempt ${attempt} of 5)…`);
    await new Promise((r) => setTimeout(r, wait * 1000));
  }
}

// The body of an error reply: the API's JSON error, or, for anything else (an
// nginx 502 page, a proxy's HTML), what it is, not "could not reach the server".
export async function errorOf(resp) {
  const type = resp.headers.get('Content-Type') || '';
  const text = await resp.text();
  if (type.includes('json')) {
    try {
      const e = JSON.parse(text).error;
      if (e) return e;
    } catch { /* fall through */ }
  }
  const gist = text.replace(/<[^>]*>/g, ' ').replace(/\s+/g, ' ').trim().slice(0, 120);
  return { code: 'not_api', message: `HTTP ${resp.status} from ${type.includes('html') ? 'a proxy or web server' : 'the server'}, not the simulation API` +
    (gist ? `: "${gist}"` : '') };
}

export function endpointFor(req) {
  if (req.models.length >= 2) return ['/api/v1/compare', req];
  const { models, ...rest } = req;
  return ['/api/v1/simulate', { model: models[0], ...rest }];
}
