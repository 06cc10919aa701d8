"""Executes examples/figure4_and_map.ipynb against a real mecanum-server
(nbconvert, the Debian package's python3 -m nbconvert) and checks what it
printed against the paper's closed forms, computed here from (101) and (102)
alone, and against the paper's statements.

Also checks that the committed notebook holds no outputs, that no cell
failed, that the sweep's progress is one output updated in place (not a line
per poll), and that the figures were drawn.  The executed copy goes to
ARTIFACT_DIR (the build tree), never next to the source.

    python3 check_notebook.py            (MECANUM_SERVER: the server binary)

Exits 77 (ctest's skip) without nbconvert, ipykernel, numpy or matplotlib,
unless MECANUM_REQUIRE_NOTEBOOK=1 (CI).
"""
import json
import math
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE = os.path.dirname(HERE)
NOTEBOOK = os.path.join(PACKAGE, "examples", "figure4_and_map.ipynb")
sys.path.insert(0, HERE)
from support import RealServer  # noqa: E402

# (101): the prototype; (102): the torques of Figure 4
m0, m1, R, rho, l, J0, J1, J2 = 3.1, 0.35, 0.05, 0.15, 0.15, 0.032, 6.25e-4, 3.13e-4
M1, M2, M3, M4 = 0.05, 0.25, -0.05, 0.20
ms = m0 + 4 * m1                                   # (29)
JC = J0 + 4 * (J2 + m1 * (rho ** 2 + l ** 2))      # (29)
A_plus_C = ms * R ** 2 / 4 + J1                    # below (79): A + C = m R^2/4 + J1
M_xi = R / (4 * A_plus_C) * (M1 + M2 + M3 + M4)    # (94)
M_eta = -R / (4 * A_plus_C) * (M1 - M2 - M3 + M4)  # (94)
# (45), right-hand form; (94)'s M_psi has a typo, (A+C) for (rho+l) (docs/models.md)
M_psi = -R * (rho + l) / (JC * R ** 2 + 4 * J1 * (rho + l) ** 2) * (M1 - M2 + M3 - M4)


def psi(t):  # (95)
    return 0.5 * M_psi * t * t


def approximate_xy(t):  # (97)
    ph = psi(t)
    return (M_xi / M_psi * math.sin(ph) + M_eta / M_psi * math.cos(ph) - M_eta / M_psi,
            -M_xi / M_psi * math.cos(ph) + M_eta / M_psi * math.sin(ph) + M_xi / M_psi)


RADIUS = math.hypot(M_xi, M_eta) / abs(M_psi)  # (98)


def requirements():
    missing = []
    for mod in ("nbconvert", "ipykernel", "numpy", "matplotlib", "pandas"):
        try:
            __import__(mod)
        except ImportError:
            missing.append(mod)
    return missing


def execute(url, out_dir):
    os.makedirs(out_dir, exist_ok=True)
    out = os.path.join(out_dir, "figure4_and_map.executed.ipynb")
    # PYDEVD_...: silences ipykernel's debugger warning about frozen modules
    env = dict(os.environ, MECANUM_URL=url, PYTHONPATH=PACKAGE, PYDEVD_DISABLE_FILE_VALIDATION="1")
    subprocess.run([sys.executable, "-m", "nbconvert", "--to", "notebook", "--execute",
                    "--ExecutePreprocessor.timeout=600", "--output", out, NOTEBOOK],
                   check=True, env=env, cwd=os.path.dirname(NOTEBOOK))
    with open(out) as f:
        return json.load(f)


def printed_numbers(nb):
    values = {}
    for cell in nb["cells"]:
        for o in cell.get("outputs", []):
            if o["output_type"] == "stream":
                for line in "".join(o["text"]).splitlines():
                    m = re.fullmatch(r"([\w.]+) = (-?[0-9.]+(?:e[-+]?\d+)?)", line.strip())
                    if m:
                        values[m.group(1)] = float(m.group(2))
    return values


class Checks:
    def __init__(self):
        self.failed, self.passed = [], 0

    def that(self, ok, what):
        print(("ok   " if ok else "FAIL ") + what)
        if ok:
            self.passed += 1
        else:
            self.failed.append(what)

    def near(self, name, got, want, tol):
        self.that(abs(got - want) <= tol, f"{name} = {got!r}, closed form {want!r}, |diff| {abs(got - want):.3g} <= {tol:.3g}")


def check_source(c):
    with open(NOTEBOOK) as f:
        src = json.load(f)
    code = [cell for cell in src["cells"] if cell["cell_type"] == "code"]
    c.that(all(not cell["outputs"] and cell["execution_count"] is None for cell in code),
           "the committed notebook has no outputs and no execution counts")


def check_outputs(c, nb):
    errors = [o for cell in nb["cells"] for o in cell.get("outputs", []) if o["output_type"] == "error"]
    c.that(not errors, f"no cell raised ({len(errors)} errors)")
    images = sum("image/png" in o.get("data", {}) for cell in nb["cells"] for o in cell.get("outputs", []))
    c.that(images == 3, f"three figures drawn (Figure 4 a-d, the paths, the map): {images}")
    sweep_cell = [cell for cell in nb["cells"] if "client.sweep(" in "".join(cell["source"])][0]
    shown = [o for o in sweep_cell["outputs"] if o["output_type"] == "display_data"]
    streams = [o for o in sweep_cell["outputs"] if o["output_type"] == "stream"]
    text = "".join(shown[0]["data"]["text/plain"]) if shown else ""
    c.that(len(shown) == 1 and not streams and "441/441 points" in text and text.rstrip().endswith("done"),
           f"the job's progress is one output updated in place, ending done: {len(shown)} outputs, {text!r}")


def check_figure4(c, v):
    t_end = v["t_end"]
    c.that(t_end == 4.0, f"the preset runs to 4 s: {t_end}")
    # Default tolerances (rtol 1e-8): over 116 rad of rotation the heading's
    # global error stays well below 1e-7 relative; 1e-6 leaves room and still
    # fails for a wrong coefficient (a 1 % change in J1 moves psi by ~0.5 %).
    for m in ("exact", "approximate", "approximate_nonholonomic"):
        c.near(f"psi({t_end:g}) of {m} (45)/(95)", v[f"psi_end_{m}"], psi(t_end), 1e-6 * abs(psi(t_end)))
    c.near("omega(4) of exact (45)", v["omega_end_exact"], M_psi * t_end, 1e-6 * abs(M_psi * t_end))
    # (97): the position error stays below 1e-6 of the trajectory's size
    # (docs/api.md, "auto"); 1e-5 x the circle's radius is ~1 um
    for t in (1, 2, 3, 4):
        x, y = approximate_xy(t)
        c.near(f"approximate x({t}) (97)", v[f"approximate_x_at_{t}"], x, 1e-5 * RADIUS)
        c.near(f"approximate y({t}) (97)", v[f"approximate_y_at_{t}"], y, 1e-5 * RADIUS)
    # (98): a circle.  The notebook reads the curvature radius off the series
    # with central differences, exact for the approximate model's heading
    # (quadratic in t, (95)) and its fixed body-frame velocity direction (93);
    # what is left is the solver's error, below 1e-6 relative as above
    for t in (1, 3.5):
        c.near(f"approximate curvature radius at {t} s (98)", v[f"approximate_curvature_radius_at_{t}"], RADIUS,
               1e-6 * RADIUS)
    r1, r4 = v["exact_curvature_radius_at_1"], v["exact_curvature_radius_at_3.5"]
    c.that(r4 < 0.25 * r1 and r4 < 0.6 * RADIUS,
           f"Fig. 4a: the exact path spirals in (curvature radius {r1:.4g} m at 1 s, {r4:.4g} m at 3.5 s), "
           f"unlike the circle of radius {RADIUS:.4g} m")
    # (55)-(58): the non-holonomic variant's body moves as the exact model's;
    # 1e-6 m is the solver's accuracy on a trajectory of ~0.5 m
    c.that(v["nonholonomic_max_position_gap"] < 1e-6,
           f"approximate_nonholonomic's body on the exact one: {v['nonholonomic_max_position_gap']:.3g} m < 1e-6 m")
    c.that(v["approximate_max_position_gap"] > 0.1,
           f"the approximate model leaves the exact path: {v['approximate_max_position_gap']:.3g} m > 0.1 m")
    # T of (29) equals the torques' work: the constraint forces do no work
    c.that(v["exact_energy_balance_relative"] < 1e-6,
           f"energy balance of the exact run: {v['exact_energy_balance_relative']:.3g} < 1e-6")


def check_map(c, v):
    c.that(v["map_cells"] == 441 and v["map_translational_cells"] == 21, "a 21 x 21 map, 21 cells on M3 = M2")
    # (79)-(82): translational torques from rest keep psi = 0 and give both
    # models the same body velocities: zero gap to the cells' error bars
    c.that(v["map_translational_max"] <= 3 * v["map_translational_max_error_bar"] + 1e-12,
           f"on M1 + M3 = M2 + M4 the models agree: gap {v['map_translational_max']:.3g} m "
           f"<= 3 x error bar {v['map_translational_max_error_bar']:.3g} m")
    c.that(v["map_other_min_over_error_bar"] > 3,
           f"off that line every cell is above 3x its error bar (at least {v['map_other_min_over_error_bar']:.3g}x, "
           f"{v['map_other_min']:.3g} m)")


def main():
    missing = requirements()
    if missing:
        why = f"{', '.join(missing)} missing (scripts/setup.sh test installs them)"
        if os.environ.get("MECANUM_REQUIRE_NOTEBOOK") == "1":
            print(f"notebook check: FAIL: {why}", file=sys.stderr)
            return 1
        print(f"notebook check: SKIPPED: {why}", file=sys.stderr)
        return 77
    c = Checks()
    check_source(c)
    server = RealServer("--workers", "2")
    try:
        nb = execute(server.url, os.environ.get("ARTIFACT_DIR") or os.path.join(PACKAGE, "..", "..", "build"))
    finally:
        server.stop()
    check_outputs(c, nb)
    v = printed_numbers(nb)
    check_figure4(c, v)
    check_map(c, v)
    print(f"notebook: {c.passed} passed, {len(c.failed)} failed")
    return 1 if c.failed else 0


if __name__ == "__main__":
    sys.exit(main())
