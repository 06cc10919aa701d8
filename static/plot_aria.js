// mecanum-sim explorer: a plot's key numbers for a screen reader.  Plotly
// gives one tick labels only; each plot's aria-label gets, from the traces
// it draws, every line's start, end and range (a path: its start and end
// point), so the run can be followed without seeing it.
const n3 = (v) => (Number.isFinite(v) ? String(+v.toPrecision(3)) : 'none');

function traceText(t, xy) {
  const x = t.x || [], y = t.y || [];
  if (!y.length) return '';
  const last = y.length - 1;
  if (xy) return `${t.name}: from (${n3(x[0])}, ${n3(y[0])}) to (${n3(x[last])}, ${n3(y[last])}) m`;
  let lo = Infinity, hi = -Infinity;
  for (const v of y) if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  return `${t.name}: ${n3(y[0])} at t = ${n3(x[0])} s, ${n3(y[last])} at t = ${n3(x[last])} s, between ${n3(lo)} and ${n3(hi)}`;
}

// Sets the aria-label of plot `id` to its title and its lines' numbers.
export function describePlot(id, xy = false) {
  const gd = document.getElementById(id);
  if (!gd || !gd.data) return;
  const title = (gd.layout && gd.layout.title && gd.layout.title.text) || id;
  const unit = gd.layout && gd.layout.yaxis && gd.layout.yaxis.title ? ` (${gd.layout.yaxis.title.text || gd.layout.yaxis.title})` : '';
  // a pinned run's muted lines (pin.js) come after the run's own, named as such
  const isPinned = (t) => t.meta && t.meta.pinned, key = gd.data.find((t) => isPinned(t) && t.meta.key);
  const text = (ts) => ts.filter((t) => t.type !== 'heatmap' && t.name).map((t) => traceText(isPinned(t) ? { ...t, name: t.meta.name } : t, xy)).filter(Boolean);
  const lines = text(gd.data.filter((t) => !isPinned(t))), pinned = text(gd.data.filter((t) => isPinned(t) && !t.meta.key));
  gd.setAttribute('aria-label', `${title}${xy ? '' : unit}. ${lines.length ? lines.join('; ') : 'No lines'}.` +
    (key && pinned.length ? ` Drawn muted, ${key.name.replace(/<br>/g, ' ')}: ${pinned.join('; ')}.` : ''));
}
