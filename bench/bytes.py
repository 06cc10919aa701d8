#!/usr/bin/env python3
"""Bytes per run of the page (issue 25, item 3): gzip'd reply bodies as the
page requests them (Accept-Encoding: gzip), side by side.

For each preset (3 models, 1001 samples), the page's two requests of a run:
the comparison and the second, looser solve of run_errors.js (every 10th
sample, 10x the tolerances that ran):
  today     no output (every series, shortest digits)
  page      output.series = the series the page reads (static/output_select.js
            SHOWN, repeated below), every digit; the second solve t, x, y, psi
            without divergence arrays
  digits=d  the page's selection at d digits (a reply that is only drawn;
            PLOT_DIGITS = 6), with the path shapes path_shape.js reads off it
            (the notes: "line", "circle", "spiral"), against today's, so the
            digits the notes need are measured, not guessed.

Usage: bench/bytes.py SERVER_BINARY [PRESETS_DIR]
"""
import gzip
import http.client
import json
import os
import subprocess
import sys

from benchlib import start_server

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
W = [1, 2, 3, 4]
# static/output_select.js SHOWN (tests/browser/bytes25.test.mjs checks the page sends it)
SHOWN = (["t", "x", "y", "psi"] + [f"w{i}" for i in W] + ["kinetic_energy", "work", "constraint_residual"]
         + [f"V{i}" for i in W] + [f"I{i}" for i in W] + ["electrical_energy", "copper_loss", "other_loss"]
         + [f"w_ref{i}" for i in W] + ["x_cmd", "y_cmd", "tracking_error", "V_bus", "I_battery"]
         + [f"current_limited{i}" for i in W] + [f"F{i}" for i in W] + [f"mu_required{i}" for i in W])
PRESETS = ["10-figure4", "20-figure6", "70-motor-voltage", "74-battery-sag"]
DIGITS = [6, 8, 9, 10]


def post(port, body):
    """(gzip'd body bytes on the wire, parsed reply)"""
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    c.request("POST", "/api/v1/compare", json.dumps(body),
              {"Content-Type": "application/json", "Accept": "application/json", "Accept-Encoding": "gzip"})
    r = c.getresponse()
    raw = r.read()
    c.close()
    if r.status != 200:
        raise SystemExit(f"HTTP {r.status}: {raw[:200]!r}")
    text = gzip.decompress(raw) if r.getheader("Content-Encoding") == "gzip" else raw
    return len(raw), json.loads(text)


def loose(req, reply, output):
    """run_errors.js's second solve of the reply's run."""
    st = next(iter(reply["runs"].values()))["stats"]
    body = dict(req, samples=101, solver=dict(req.get("solver", {}), method=st["method"],
                                              rtol=min(1e-2, 10 * st["rtol"]), atol=min(1, 10 * st["atol"])))
    if output:
        body["output"] = output
    return body


def shapes(reply):
    """path_shape.js's kind of each model's path, read by node."""
    code = ("import { pathShape } from '" + os.path.join(ROOT, "static", "path_shape.js") + "';"
            "let s = ''; process.stdin.on('data', (d) => { s += d; }); process.stdin.on('end', () => {"
            "const r = JSON.parse(s); console.log(Object.values(r.runs).map((run) => pathShape(run.series).kind).join(','));});")
    out = subprocess.run(["node", "--input-type=module", "-e", code], input=json.dumps(reply), capture_output=True,
                         text=True, env=dict(os.environ, NODE_NO_WARNINGS="1"))
    return out.stdout.strip()


def main():
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    presets = sys.argv[2] if len(sys.argv) > 2 else os.path.join(ROOT, "presets")
    proc, port = start_server(sys.argv[1], ["--workers", "2"], os.path.join(ROOT, "static"))
    try:
        with open("/proc/loadavg") as f:
            print(f"load average: {f.read().split()[0]}; bytes are gzip'd reply bodies (headers not counted)")
        print(f"{'preset':18} {'request':10} {'comparison':>11} {'2nd solve':>10} {'run total':>10}  path shapes")
        for name in PRESETS:
            with open(os.path.join(presets, name + ".json")) as f:
                req = dict(json.load(f)["request"], models=["exact", "approximate", "approximate_nonholonomic"],
                           samples=1001)
            today, full = post(port, req)
            today2, _ = post(port, loose(req, full, None))
            truth = shapes(full)
            print(f"{name:18} {'today':10} {today:11} {today2:10} {today + today2:10}  {truth}")
            page, reply = post(port, dict(req, output={"series": SHOWN}))
            page2, _ = post(port, loose(req, reply, {"series": ["t", "x", "y", "psi"], "divergence": False}))
            print(f"{'':18} {'page':10} {page:11} {page2:10} {page + page2:10}  {shapes(reply)}")
            for d in DIGITS:
                b, r = post(port, dict(req, output={"series": SHOWN, "digits": d}))
                got = shapes(r)
                print(f"{'':18} {'digits=' + str(d):10} {b:11} {page2:10} {b + page2:10}  {got}"
                      f"{'' if got == truth else '  <- notes would differ'}")
    finally:
        proc.terminate()
        proc.wait()


if __name__ == "__main__":
    main()
