// mecanum-sim explorer: the comparison view's status line (#status).
import { $ } from './dom.js';

export function setStatus(text, kind) {
  $('status').textContent = text;
  $('status').className = kind || '';
  $('retry').hidden = true;
}

// fetch() rejects (a TypeError, "Failed to fetch" in Chromium) only when
// no answer arrived at all: the server stopped, the network dropped.
export const CONNECTION_LOST = 'The connection to the server was lost: no answer arrived. ' +
  'Check that the server is still running and that this computer is online, then press Retry.';

// The status for a request that got no answer, with a Retry button that calls again().
export function connectionLost(again) {
  setStatus(CONNECTION_LOST, 'error');
  const b = $('retry');
  b.hidden = false;
  b.onclick = () => { b.hidden = true; again(); };
}
