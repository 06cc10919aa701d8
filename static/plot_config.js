// mecanum-sim explorer: how every plot looks and what its toolbar offers,
// and a model's line on one.
import { COLOR, MODEL_DASH } from './models.js';
import { captionedPng, captionFromHeader } from './png_export.js';
import { csvHeader } from './provenance.js';

// Titles short, left-aligned and just above the plot area, below the toolbar
// (top right), which therefore never covers them; the legend sits at the bottom of the figure, below the x-axis title,
// and Plotly grows the bottom margin to fit it (automargin).
export const baseLayout = (title, xt, yt) => ({
  title: { text: title, font: { size: 15 }, x: 0, xref: 'paper', xanchor: 'left', y: 1, yref: 'paper', yanchor: 'bottom', pad: { b: 8 } },
  margin: { l: 60, r: 50, t: 62, b: 40 },
  xaxis: { title: { text: xt }, automargin: true }, yaxis: { title: { text: yt }, automargin: true },
  legend: { orientation: 'h', x: 0, xanchor: 'left', y: 0, yref: 'container', yanchor: 'bottom' },
  hovermode: 'closest', font: { size: 13 }, dragmode: 'zoom',
});
// Nothing leaves the machine: no "Share chart" upload to Plotly's cloud (its
// default server is cloud.plotly.com), no Chart Studio link, no logo link.
// PNG export stays: it is drawn in the page.
export const plotConfig = { responsive: true, displaylogo: false, scrollZoom: true,
  showSendToCloud: false, showEditInChartStudio: false, plotlyServerURL: '', showLink: false,
  // four buttons (zoom, pan, reset, PNG) instead of ten: fewer tab stops, less to cover
  modeBarButtonsToRemove: ['sendDataToCloud', 'editInChartStudio', 'select2d', 'lasso2d', 'zoomIn2d', 'zoomOut2d',
    'autoScale2d', 'toggleSpikelines', 'hoverClosestCartesian', 'hoverCompareCartesian', 'toImage'],
  // Plotly's PNG button without a caption, replaced by one with the CSV header's scenario (png_export.js)
  modeBarButtonsToAdd: [captionedPng(async () => captionFromHeader(await csvHeader()))],
  toImageButtonOptions: { format: 'png', filename: 'mecanum-plot', scale: 2 } };

export function line(name, model, x, y, extra) {
  return Object.assign({ type: 'scatter', mode: 'lines', name, x, y, legendgroup: model,
    line: { color: COLOR[model], dash: MODEL_DASH[model], width: 2 } }, extra || {});
}
