// mecanum-sim explorer: the comparison's time plots as a set (the fixed
// ones and a drive run's), and the cursor line that follows the animation.
import { $ } from './dom.js';
import { app } from './state.js';
import { drivePlotIds } from './drive.js';

const TIME_PLOTS = ['plot-xy', 'plot-psi', 'plot-wheels', 'plot-divergence', 'plot-energy', 'plot-residual', 'plot-forces'];
export const timePlots = () => [...TIME_PLOTS, ...drivePlotIds()];

// The cursor at time t, a dotted vertical line (also live mode's, live.js).
export const cursorShape = (t) => ({ type: 'line', xref: 'x', yref: 'paper', x0: t, x1: t, y0: 0, y1: 1, line: { color: '#555', width: 1, dash: 'dot' } });

let lastCursor = 0; // when the cursors last moved (performance.now())
// The cursor at time t on every time plot, with the slip markers
// (app.markers); at most every 150 ms unless forced.
export function moveCursors(t, force) {
  const now = performance.now();
  if (!force && now - lastCursor < 150) return; // relayout of 7 plots is not free
  lastCursor = now;
  const shape = cursorShape(t);
  for (const id of timePlots()) if ($(id).data) Plotly.relayout(id, { shapes: [...(app.markers || []), shape] });
}
