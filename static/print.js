// mecanum-sim explorer: the printed page: the scenario as text (the form is
// not printed), and the plots at a size that fits A4.
import { $ } from './dom.js';
import { app } from './state.js';
import { ROBOT } from './models.js';
import { describeDrive } from './drive.js';
import { timePlots } from './time_plots.js';
import { initialText } from './provenance.js';
import { pinnedPrintRows } from './pin.js';

// The scenario as text, for the printed page (the form is not printed).
export function showPrintScenario(req, result) {
  const preset = app.presets.find((p) => p.id === app.presetId);
  const robot = Object.values(result.runs)[0].robot;
  const stats = Object.values(result.runs)[0].stats;
  const rows = [
    ['Scenario', preset ? preset.title : 'own scenario'], ['Models', req.models.join(', ')],
    ...describeDrive(req), ['Robot', ROBOT.map(([k, unit]) => `${k} = ${robot[k]} ${unit}`).join(', ')],
    ['Initial state', initialText(req)], ['Time', `0 to ${req.t_end} s, ${Object.values(result.runs)[0].series.t.length} samples`],
    ['Solver', `${stats.method}, rtol ${stats.rtol}, atol ${stats.atol}`], ['Link', location.href],
    ...pinnedPrintRows(req), // a pinned run drawn with it (pin.js)
  ];
  const box = $('print-scenario');
  box.textContent = '';
  const h = document.createElement('h2'); h.textContent = 'Scenario'; box.appendChild(h);
  const dl = document.createElement('dl');
  for (const [k, v] of rows) {
    const dt = document.createElement('dt'); dt.textContent = k;
    const dd = document.createElement('dd'); dd.textContent = v;
    dl.append(dt, dd);
  }
  box.appendChild(dl);
}

// Plots drawn for the screen are too wide for A4: redraw them for the page
// while printing, and back afterwards.
window.addEventListener('beforeprint', () => {
  for (const id of ['plot-path', ...timePlots()]) if ($(id).data) Plotly.relayout(id, { width: 330, height: 260 });
});
window.addEventListener('afterprint', () => {
  for (const id of ['plot-path', ...timePlots()]) if ($(id).data) Plotly.relayout(id, { width: null, height: null, autosize: true });
});
