// mecanum-sim explorer: the animation: the frame shown (top view, time
// label, cursors), play and pause, and the scrubber.
import { $ } from './dom.js';
import { app } from './state.js';
import { drawRobots } from './robot_view.js';
import { moveCursors } from './time_plots.js';

export function setFrame(i, forceCursor) {
  if (!app.response) return;
  app.index = i;
  $('scrubber').value = String(i);
  const first = Object.values(app.response.runs)[0];
  const t = first.series.t[i];
  $('time-label').textContent = `t = ${t.toFixed(3)} s`;
  drawRobots(i);
  moveCursors(t, forceCursor);
}

let lastTick = 0;
function tick(now) {
  if (!app.playing || !app.response) return;
  const s = Object.values(app.response.runs)[0].series.t;
  const dt = Math.min((now - lastTick) / 1000, 0.1) * Number($('speed').value);
  lastTick = now;
  const tNow = s[app.index] + dt;
  let i = app.index;
  while (i < s.length - 1 && s[i + 1] <= tNow) i++;
  if (i === app.index && dt > 0 && i < s.length - 1 && s[i + 1] - s[i] <= dt) i++;
  setFrame(i, false);
  if (i >= s.length - 1) { setPlaying(false); return; }
  requestAnimationFrame(tick);
}

function setPlaying(on) {
  app.playing = on;
  $('play').textContent = on ? 'Pause' : 'Play';
  $('play').setAttribute('aria-pressed', String(on));
  if (on) {
    const n = Number($('scrubber').max);
    if (app.index >= n) setFrame(0, true);
    lastTick = performance.now();
    requestAnimationFrame(tick);
  } else if (app.response) {
    moveCursors(Object.values(app.response.runs)[0].series.t[app.index], true);
  }
}

// The play button and the scrubber.
export function initAnimation() {
  $('play').addEventListener('click', () => setPlaying(!app.playing));
  $('scrubber').addEventListener('input', (e) => { setPlaying(false); setFrame(Number(e.target.value), true); });
  // keys move 1 % of the run (PageUp/PageDown 10 %), not one of 2001 samples
  $('scrubber').addEventListener('keydown', (e) => {
    const n = Number($('scrubber').max);
    const step = Math.max(1, Math.round(n / 100));
    const to = { ArrowRight: app.index + step, ArrowUp: app.index + step, ArrowLeft: app.index - step, ArrowDown: app.index - step,
      PageUp: app.index + 10 * step, PageDown: app.index - 10 * step, Home: 0, End: n }[e.key];
    if (to === undefined || !app.response) return;
    e.preventDefault();
    setPlaying(false);
    setFrame(Math.max(0, Math.min(n, to)), true);
  });
}
