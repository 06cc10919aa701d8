// mecanum-sim explorer: what an export says about itself: its file name,
// the API's version, and the "# " header of a CSV (also a PNG's caption).
import { app } from './state.js';
import { INITIAL } from './models.js';

// The run an export is of: the one shown, unless told (the pinned run, pin.js).
const shownRun = () => ({ request: app.shownRequest, response: app.response, presetId: app.shownPresetId });

// What an exported file is, in its name: preset (or "scenario"), models, t_end.
export function exportName(ext, run = shownRun()) {
  const r = run.request;
  const short = { exact: 'exact', approximate: 'approx', approximate_nonholonomic: 'nonholo' };
  return `mecanum-${run.presetId || 'scenario'}-${r.models.map((m) => short[m] || m).join('-')}-t${r.t_end}s.${ext}`;
}

// The API's version, for the exports' provenance (its OpenAPI document).
export async function apiVersion() {
  if (app.version) return app.version;
  try {
    const r = await fetch('/api/v1/openapi.json');
    app.version = r.ok ? `mecanum-sim API ${(await r.json()).info.version}` : 'mecanum-sim (version unknown)';
  } catch {
    app.version = 'mecanum-sim (version unknown)';
  }
  return app.version;
}

// The initial state, every coordinate (a request may leave them out: zero).
export const initialText = (r) => INITIAL.map(([k, unit]) => `${k} = ${(r.initial && r.initial[k]) || 0} ${unit}`).join(', ');

// "# " lines before the CSV: the scenario as JSON, so the file says what it is.
export async function csvHeader(run = shownRun()) {
  const r = run.request, first = Object.values(run.response.runs)[0];
  return [`# ${await apiVersion()}, ${new Date().toISOString()}, ${location.origin}`,
    `# models: ${r.models.join(', ')} (model column; reference ${run.response.reference})`,
    `# robot: ${JSON.stringify(first.robot)}`, `# initial: ${initialText(r)}`,
    `# time: 0 to ${r.t_end} s, ${first.series.t.length} samples`,
    ...['torques', 'drive', 'friction'].filter((k) => r[k]).map((k) => `# ${k}: ${JSON.stringify(r[k])}`),
    `# solver: ${JSON.stringify(first.stats && { method: first.stats.method, rtol: first.stats.rtol, atol: first.stats.atol })}`,
    `# request: ${JSON.stringify(r)}`, ''].join('\n');
}
