"""Charts and the generated report of the validation suite (apps/otfluid-validate/run_validation.sh runs it).

    /usr/bin/python3 -s apps/otfluid-validate/plot.py apps/otfluid-validate/results docs/img docs/validation.md

Reads the CSV tables otfluid-validate wrote, draws docs/img/validation_*.png, and replaces the part of
docs/validation.md between the markers <!-- validation report: begin --> and <!-- validation report: end -->
with the tables of the measured errors, so that the numbers there are copied, not typed.
Needs matplotlib (Debian's python3-matplotlib).
"""
import csv
import math
import sys
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

RESULTS = Path(sys.argv[1] if len(sys.argv) > 1 else "apps/otfluid-validate/results")
IMAGES = Path(sys.argv[2] if len(sys.argv) > 2 else "docs/img")
REPORT = Path(sys.argv[3] if len(sys.argv) > 3 else "docs/validation.md")
IMAGES.mkdir(parents=True, exist_ok=True)
BEGIN = "<!-- validation report: begin -->"
END = "<!-- validation report: end -->"


def read(name):
    path = RESULTS / name
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(row, key):
    return float(row[key])


def g(x, digits=3):
    """A number for a table: 3 significant digits, no exponent for ordinary sizes."""
    x = float(x)
    if x == 0:
        return "0"
    if abs(x) >= 1e-3 and abs(x) < 1e5:
        return f"{x:.{digits}g}"
    return f"{x:.{digits - 1}e}"


def pct(x):
    return f"{100 * float(x):+.2g} %" if abs(float(x)) < 0.1 else f"{100 * float(x):+.3g} %"


def save(fig, name):
    fig.tight_layout()
    fig.savefig(IMAGES / name, dpi=110)
    plt.close(fig)


def two_panels(fig, ax, left, right, name, caption):
    """Labels (x, y, title) and legends of a two-panel chart, saved as `name`, and its line in the report."""
    for a, (xlabel, ylabel, title) in zip(ax, (left, right)):
        a.set(xlabel=xlabel, ylabel=ylabel, title=title)
        a.legend(fontsize=6)
    save(fig, name)
    out.append(f"\n![{caption}](img/{name})\n")


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def order(rows, key):
    """Log-log slope of `key` against N over the rows (a convergence order in N)."""
    pts = [(math.log(num(r, "particles")), math.log(abs(num(r, key)))) for r in rows if abs(num(r, key)) > 0]
    if len(pts) < 2:
        return float("nan")
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    my = sum(p[1] for p in pts) / n
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sum((p[0] - mx) ** 2 for p in pts)


out = []
speed = []  # (case, label, seconds, error)

# --- free fall -----------------------------------------------------------------------------------------
free = read("free_fall.csv")
free_series = read("free_fall_series.csv")
if free:
    out.append("### Free fall of a drop (V1)\n")
    out.append(table(["N", "ε", "tolerance", "solver", "wall s", "centre-of-mass error", "velocity error",
                      "L error", "min fluid fraction", "max pockets", "max isolated cells"],
                     [[r["particles"], g(r["epsilon"]), g(r["tolerance"]), r["method"] + "/" + r["backend"],
                       g(r["seconds"]), g(r["com_error"]), g(r["velocity_error"]), g(r["angular_momentum_error"]),
                       g(r["min_fluid_fraction"], 4), r["max_air_pockets"], r["max_isolated_cells"]] for r in free]))
    for r in free:
        speed.append(("free fall", f"N={r['particles']} {r['method']}/{r['backend']} tol {g(r['tolerance'])}",
                      num(r, "seconds"), max(num(r, "com_error"), 1e-16)))
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    groups = defaultdict(list)
    for r in free_series:
        groups[(r["particles"], r["tolerance"], r["method"], r["backend"])].append(r)
    for (n, tol, method, backend), rows in sorted(groups.items(), key=lambda kv: (int(kv[0][0]), kv[0][1])):
        label = f"N={n} tol {g(tol)} {method}/{backend}"
        t = [num(r, "time") for r in rows if num(r, "time") > 0]
        ax[0].semilogy(t, [max(num(r, "com_error"), 1e-16) for r in rows if num(r, "time") > 0], label=label)
        if float(tol) == 1e-6 and method == "newton" and backend == "cgal":
            ax[1].plot([num(r, "time") for r in rows], [num(r, "fluid_fraction") for r in rows], label=f"N={n}")
    two_panels(fig, ax, ("t [s]", "max centre-of-mass error / (g t²/2)", "free fall: against the closed form"),
               ("t [s]", "fluid fraction", "interior air in free fall (A2)"), "validation_free_fall.png", "free fall")

# --- hydrostatic ---------------------------------------------------------------------------------------
hydro = read("hydrostatic.csv")
if hydro:
    out.append("### Hydrostatic tank (V2)\n")
    out.append(table(["N", "lattice", "S", "tolerance", "solver", "set-up s", "settle iterations",
                      "face pressure RMS / ρgH", "max", "floor force error", "KE/PE after 400 steps"],
                     [[r["particles"], r["lattice"], g(r["softness"]), g(r["tolerance"]), r["method"],
                       g(r["setup_seconds"]), r["settle_iterations"], g(r["face_rms"]), g(r["face_max"]),
                       g(r["floor_error"]), g(r["kinetic_ratio"])] for r in hydro]))
    hex_n = [r for r in hydro if r["lattice"] == "hexagonal" and num(r, "softness") == 0.1
             and num(r, "tolerance") == 1e-6 and r["method"] == "newton"]
    if len(hex_n) > 1:
        out.append(f"\nFace-pressure RMS against N (hexagonal, S = 0.1): order {order(hex_n, 'face_rms'):.2f} in N.\n")
    for r in hydro:
        speed.append(("hydrostatic", f"N={r['particles']} {r['lattice']} S={g(r['softness'])} {r['method']} tol {g(r['tolerance'])}",
                      num(r, "setup_seconds") + num(r, "seconds"), max(num(r, "face_rms"), 1e-16)))

# --- Taylor–Green ---------------------------------------------------------------------------------------
tg = read("taylor_green.csv")
tg_series = read("taylor_green_series.csv")
if tg:
    out.append("### Taylor–Green / Beltrami flow (V3)\n")
    out.append(table(["series", "N", "ε", "tolerance", "solver", "wall s", "KE(1)/KE(0)", "position error E_x",
                      "velocity error E_v"],
                     [[r["series"], r["particles"], g(r["epsilon"]), g(r["tolerance"]), r["method"], g(r["seconds"]),
                       g(r["kinetic_ratio"], 4), g(r["position_error"]), g(r["velocity_error"])] for r in tg]))
    for name in ["eps2=0.3h", "eps=0.1"]:
        rows = [r for r in tg if r["series"] == name]
        if len(rows) > 1:
            out.append(f"\nSeries {name}: position error order {order(rows, 'position_error'):.2f}, velocity error "
                       f"order {order(rows, 'velocity_error'):.2f}, KE deficit order "
                       f"{order([dict(r, deficit=1 - num(r, 'kinetic_ratio')) for r in rows], 'deficit'):.2f} in N.\n")
    for r in tg:
        speed.append(("taylor-green", f"{r['series']} N={r['particles']} {r['method']} tol {g(r['tolerance'])}",
                      num(r, "seconds"), num(r, "position_error")))
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    for name, marker in [("eps2=0.3h", "o-"), ("eps=0.1", "s--")]:
        rows = [r for r in tg if r["series"] == name]
        ax[0].loglog([num(r, "particles") for r in rows], [num(r, "position_error") for r in rows], marker, label=f"E_x, {name}")
        ax[0].loglog([num(r, "particles") for r in rows], [num(r, "velocity_error") for r in rows], marker, label=f"E_v, {name}")
        ax[1].semilogx([num(r, "particles") for r in rows], [num(r, "kinetic_ratio") for r in rows], marker, label=name)
    two_panels(fig, ax, ("N", "error at t = 1", "Taylor–Green: against the exact flow map"),
               ("N", "KE(1) / KE(0)", "kinetic energy kept (exact: 1)"), "validation_taylor_green.png", "Taylor–Green")

# --- Rayleigh–Taylor ------------------------------------------------------------------------------------
rt = read("rayleigh_taylor.csv")
rt_series = read("rayleigh_taylor_series.csv")
if rt:
    out.append("### Rayleigh–Taylor growth (V4)\n")
    out.append(table(["series", "N", "S (heavy)", "ε", "tolerance", "solver", "set-up s", "wall s", "σ fitted",
                      "σ theory", "error", "error vs σ(ε)", "KE/KE_mode at 0.1 s"],
                     [[r["series"], r["particles"], g(r["softness"]), g(r["epsilon"]), g(r["tolerance"]), r["method"],
                       g(r["setup_seconds"]), g(r["seconds"]), g(r["sigma_fit"], 4), g(r["sigma_theory"], 4),
                       pct(r["relative_error"]), pct(r["relative_error_eps"]), g(r["kinetic_ratio_early"])] for r in rt]))
    for name in ["S=0.4", "S=0.1"]:
        rows = [r for r in rt if r["series"] == name]
        if len(rows) > 1:
            out.append(f"\nSeries {name}: |σ error| order {order(rows, 'relative_error'):.2f} in N.\n")
    for r in rt:
        speed.append(("rayleigh-taylor", f"{r['series']} N={r['particles']} {r['method']} tol {g(r['tolerance'])}",
                      num(r, "setup_seconds") + num(r, "seconds"), abs(num(r, "relative_error"))))
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    groups = defaultdict(list)
    for r in rt_series:
        groups[(r["series"], r["columns"], r["softness"])].append(r)
    sigma = 5.5411
    for (series, columns, s), rows in sorted(groups.items(), key=lambda kv: (kv[0][0], int(kv[0][1]))):
        if series not in ("S=0.4", "S=0.1"):
            continue
        ax[0].semilogy([num(r, "time") for r in rows], [abs(num(r, "amplitude")) / 0.002 for r in rows],
                       "-" if series == "S=0.4" else ":", label=f"{series}, {columns} columns")
    t = [0.01 * k for k in range(61)]
    ax[0].semilogy(t, [math.cosh(sigma * x) for x in t], "k--", label="cosh σt, σ = 5.541")
    ax[0].axhline(0.1 / (2 * math.pi) / 0.002, color="grey", lw=0.5)
    ax[0].set(ylim=(0.5, 40))
    for name, marker in [("S=0.4", "o-"), ("S=0.1", "s--"), ("N=7360", "^:")]:
        rows = [r for r in rt if r["series"] == name]
        ax[1].loglog([1 / math.sqrt(num(r, "particles")) / num(r, "softness") for r in rows],
                     [abs(num(r, "relative_error")) for r in rows], marker, label=name)
    two_panels(fig, ax, ("t [s]", "a(t) / a0", "interface amplitude (κa = 0.1: grey)"),
               ("h / S", "|σ_fit / σ − 1|", "growth-rate error against h/S"), "validation_rayleigh_taylor.png",
               "Rayleigh–Taylor")

# --- elliptical drop ------------------------------------------------------------------------------------
ell = read("elliptical_drop.csv")
ell_series = read("elliptical_drop_series.csv")
if ell:
    out.append("### Stretching elliptical drop (V5)\n")
    out.append(table(["series", "N", "ε", "tolerance", "solver", "wall s", "b error t=0.0038", "a error t=0.0038",
                      "b error t=0.0076", "a error t=0.0076", "KE kept", "min fluid fraction", "max pockets",
                      "max isolated cells"],
                     [[r["series"], r["particles"], g(r["epsilon"]), g(r["tolerance"]), r["method"], g(r["seconds"]),
                       pct(r["b_error_mid"]), pct(r["a_error_mid"]), pct(r["b_error_end"]), pct(r["a_error_end"]),
                       g(r["kinetic_ratio"], 4), g(r["min_fluid_fraction"], 4), r["max_air_pockets"],
                       r["max_isolated_cells"]] for r in ell]))
    rows = [r for r in ell if r["series"] == "eps=0.001"]
    if len(rows) > 1:
        out.append(f"\nSeries ε = 0.001: |b error| order {order(rows, 'b_error_end'):.2f}, |a error| order "
                   f"{order(rows, 'a_error_end'):.2f} in N.\n")
    for r in ell:
        speed.append(("elliptical drop", f"{r['series']} N={r['particles']} {r['method']} tol {g(r['tolerance'])}",
                      num(r, "seconds"), abs(num(r, "b_error_end"))))
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    groups = defaultdict(list)
    for r in ell_series:
        groups[(r["series"], r["particles"], r["epsilon"])].append(r)
    first = True
    for (series, n, e), rows in sorted(groups.items(), key=lambda kv: (kv[0][0], int(kv[0][1]))):
        if series != "eps=0.001":
            continue
        t = [1000 * num(r, "time") for r in rows]
        ax[0].plot(t, [num(r, "b") for r in rows], label=f"b, N={n}")
        ax[0].plot(t, [num(r, "a") for r in rows], ":", label=f"a, N={n}")
        ax[1].plot(t, [num(r, "fluid_fraction") for r in rows], label=f"N={n}")
        if first:
            ax[0].plot(t, [num(r, "b_exact") for r in rows], "k--", label="exact")
            ax[0].plot(t, [num(r, "a_exact") for r in rows], "k--")
            first = False
    two_panels(fig, ax, ("t [ms]", "semi-axes", "stretching drop: semi-axes"),
               ("t [ms]", "fluid fraction", "interior air in the stretching drop"), "validation_elliptical_drop.png",
               "elliptical drop")

# --- dam break ------------------------------------------------------------------------------------------
dam = read("dam_break.csv")
dam_series = read("dam_break_series.csv")
MM_T = [0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51, 2.65, 2.83, 2.98, 3.11, 3.33]
MM_Z = [1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00, 3.22, 3.44, 3.67, 3.89, 4.11]
if dam:
    out.append("### Dam break against Martin & Moyce (V6)\n")
    out.append(table(["series", "N", "layout", "S", "tolerance", "solver", "wall s", "front Z(0)",
                      "RMS ΔT (as measured)", "best shift", "RMS ΔT (shifted)", "late dZ/dT", "min fluid fraction"],
                     [[r["series"], r["particles"], r["layout"], g(r["softness"]), g(r["tolerance"]), r["method"],
                       g(r["seconds"]), g(r["front_start"], 4), g(r["rms_unshifted"]), g(r["best_shift"]),
                       g(r["rms_shifted"]), g(r["late_slope"]), g(r["min_fluid_fraction"], 4)] for r in dam]))
    for r in dam:
        if num(r, "rms_unshifted") > 0:
            speed.append(("dam break", f"{r['series']} N={r['particles']} {r['method']} tol {g(r['tolerance'])}",
                          num(r, "seconds"), num(r, "rms_shifted")))
    fig, ax = plt.subplots(figsize=(6, 4))
    groups = defaultdict(list)
    for r in dam_series:
        groups[(r["series"], r["particles"])].append(r)
    for (series, n), rows in sorted(groups.items(), key=lambda kv: (kv[0][0], int(kv[0][1]))):
        if series not in ("hydrostatic", "relaxed"):
            continue
        ax.plot([num(r, "T") for r in rows], [num(r, "Z") for r in rows], "-" if series == "hydrostatic" else ":",
                label=f"{series}, N={n}")
    ax.plot(MM_T, MM_Z, "ko", label="Martin & Moyce (1952), n² = 2")
    ax.plot([0, 1.5], [1, 4], "k:", lw=0.7, label="shallow water: Z = 1 + 2T")
    ax.set(xlabel="T = t √(2g/a)", ylabel="Z = z / a", title="dam break: surge front", xlim=(0, 3.5), ylim=(0.9, 4.1))
    ax.legend(fontsize=7)
    save(fig, "validation_dam_break.png")
    out.append("\n![dam break](img/validation_dam_break.png)\n")

# --- air remedy -----------------------------------------------------------------------------------------
air = read("air_remedy.csv")
if air:
    out.append("### The remedy evaluated: air as matter\n")
    out.append(table(["case", "error measure", "ρ_air", "particles", "steps", "wall s", "error", "min fluid fraction"],
                     [[r["case"], r["error_measure"], g(r["rho_air"]), r["particles"], r["steps"], g(r["seconds"]),
                       g(r["error"]), g(r["min_fluid_fraction"], 4)] for r in air]))

# --- a liquid without surface tension -------------------------------------------------------------------
ghost = read("ghost_air.csv")
if ghost:
    out.append("### A liquid without surface tension: ghost air and ε from N\n")
    out.append(table(["case", "error measure", "variant", "N", "h/ε", "exclusion [h]", "steps", "wall s", "error",
                      "min fluid fraction", "final fluid fraction", "a·b/R² − 1", "internal speed / g·0.3 s", "ghosts",
                      "diagrams", "w_g [λ]", "band [h]", "fade [h]", "b/exact − 1 (particles)"],
                     [[r["case"], r["error_measure"], r["variant"], r["particles"], g(r["h_over_epsilon"]),
                       g(r["exclusion"]), r["steps"], g(r["seconds"]), g(r["error"]), g(r["min_fluid_fraction"], 4),
                       g(r["final_fluid_fraction"], 4), g(r["max_area_inflation"]), g(r["max_internal_speed"]),
                       r["ghosts"], r.get("diagrams", ""), g(r.get("ghost_weight", 0)), g(r.get("band_layers", 0)),
                       g(r.get("fade", 0)), g(r.get("particle_b_error", 0))] for r in ghost]))

# --- surface tension and capillary waves ---------------------------------------------------------------
tension = read("surface_tension.csv")
tension_series = read("surface_tension_series.csv")
if tension:
    out.append("### Surface tension: Laplace's pressure and the n = 2 oscillation (C8)-(C10)\n")
    out.append(table(["N", "h/ε", "dt", "Laplace / (σ/R)", "L / 2πR", "periods", "mode-2 period error",
                      "energy drift (total)", "energy drift (mode's)", "wall s"],
                     [[r["particles"], g(r["h_over_epsilon"]), g(r["dt"]), g(r["laplace_ratio"], 4),
                       g(r["length_ratio"], 4), g(r["periods"]), pct(r["period_error"]), g(r["energy_drift"]),
                       g(r.get("mode_energy_drift", "nan")), g(r["seconds"])] for r in tension]))
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    groups = defaultdict(list)
    for r in tension_series:
        groups[(int(r["particles"]), float(r["epsilon"]))].append(r)
    period = num(tension[0], "period_exact")
    for (n, eps), rows in sorted(groups.items()):
        t0, q0 = num(rows[0], "time"), num(rows[0], "deformation")
        ax[0].plot([(num(r, "time") - t0) / period for r in rows], [num(r, "deformation") / q0 for r in rows], lw=0.7,
                   label=f"N={n}, ε={g(eps)}")
    t = [i / 200 for i in range(int(200 * max(num(r, "periods") for r in tension)))]
    ax[0].plot(t, [math.cos(2 * math.pi * x) for x in t], color="black", lw=0.8, ls="--", label="cos ω₂t (C8)")
    ax[0].set_xlim(0, 3)
    for eps in sorted({r["epsilon"] for r in tension}):
        rows = [r for r in tension if r["epsilon"] == eps]
        ax[1].plot([num(r, "particles") for r in rows], [num(r, "laplace_ratio") for r in rows], "o-", label=f"Laplace, ε={eps}")
        ax[1].plot([num(r, "particles") for r in rows], [1 + num(r, "period_error") for r in rows], "s--",
                   label=f"mode-2 period, ε={eps}")
    ax[1].axhline(1.0, color="black", lw=0.8)
    ax[1].set_xscale("log")
    two_panels(fig, ax, ("t / T₂", "Q(t) / Q(0), less the drop at rest", "the n = 2 oscillation (C8)"),
               ("N", "measured / theory", "Laplace's pressure and the mode-2 period"),
               "validation_surface_tension.png", "surface tension")
waves = read("capillary_waves.csv")
waves_series = read("capillary_waves_series.csv")
if waves:
    out.append("### Capillary waves (W1)-(W5)\n")
    out.append(table(["N", "h/ε", "σ", "dt", "crossings", "period error", "against (L3)",
                      "capillary part of ω² / theory", "energy drift (wave's)", "wall s"],
                     [[r["particles"], g(r["h_over_epsilon"]), g(r["sigma"]), g(r["dt"]), r["crossings"],
                       pct(r["period_error"]), pct(r["period_error_eps"]),
                       g(r["capillary_ratio"], 4) if num(r, "sigma") > 0 else "", g(r["energy_drift"]),
                       g(r["seconds"])] for r in waves]))
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    groups = defaultdict(list)
    for r in waves_series:
        groups[(int(r["particles"]), float(r["sigma"]))].append(r)
    for (n, sigma), rows in sorted(groups.items()):
        t = [num(r, "time") for r in rows]
        t0 = t[0]
        ax[0 if sigma > 0 else 1].plot([x - t0 for x in t], [num(r, "amplitude") for r in rows], lw=0.7,
                                       label=f"N={n}")
    omega_of = {float(r["sigma"]): 2 * math.pi / num(r, "period_exact") for r in waves}
    for panel, sigma in ((0, max(omega_of)), (1, 0.0)):
        if sigma in omega_of:
            t = [i * 0.002 for i in range(int(3 * 2 * math.pi / omega_of[sigma] / 0.002))]
            ax[panel].plot(t, [0.004 * math.cos(omega_of[sigma] * x) for x in t], color="black", lw=0.8, ls="--",
                           label="a cos ωt (W1)")
    two_panels(fig, ax, ("t [s]", "mode amplitude a(t) [m]", f"capillary waves, σ = {g(max(omega_of))} (W3)"),
               ("t [s]", "mode amplitude a(t) [m]", "the same at σ = 0 (gravity waves)"),
               "validation_capillary_waves.png", "capillary waves")

# --- fluid fraction, case by case -----------------------------------------------------------------------
panels = [p for p in [("free fall (Newton, 10⁻⁶)", "t [s]", free_series, lambda r: r["particles"],
                       lambda r: num(r, "time"),
                       lambda r: float(r["tolerance"]) == 1e-6 and r["method"] == "newton" and r["backend"] == "cgal"),
                      ("elliptical drop (ε = 0.001)", "t [ms]", ell_series, lambda r: r["particles"],
                       lambda r: 1000 * num(r, "time"), lambda r: r["series"] == "eps=0.001"),
                      ("dam break", "T = t √(2g/a)", dam_series, lambda r: f"{r['particles']} {r['series']}",
                       lambda r: num(r, "T"), lambda r: r["series"] in ("hydrostatic", "relaxed"))] if p[2]]
if panels or ghost:
    count = len(panels) + (1 if ghost else 0)
    fig, axes = plt.subplots(1, count, figsize=(3.6 * count, 3.4), squeeze=False)
    for ax, (title, xlabel, rows, key, x, keep) in zip(axes[0], panels):
        groups = defaultdict(list)
        for r in rows:
            if keep(r):
                groups[key(r)].append(r)
        for name, series in sorted(groups.items(), key=lambda kv: kv[0]):
            ax.plot([x(r) for r in series], [num(r, "fluid_fraction") for r in series], label=f"N={name}")
        ax.axhline(math.pi / (2 * math.sqrt(3)), color="grey", lw=0.6, ls=":", label="π/(2√3): hexagonal disks")
        ax.set(xlabel=xlabel, ylabel="fluid fraction", title=title, ylim=(0.85, 1.005))
        ax.legend(fontsize=6)
    if ghost:
        ax = axes[0][count - 1]
        falls = [r for r in ghost if r["case"] == "free-fall"]
        labels = [f"{r['variant']} N={r['particles']}" + (f" h/ε={g(r['h_over_epsilon'])}" if r["variant"] == "epsilon" else "")
                  + (f" x{g(r['exclusion'])}" if num(r, "exclusion") > 0 else "")
                  + (f" w{g(r['ghost_weight'])}" if float(r.get("ghost_weight", 0)) > 0 else "") for r in falls]
        ax.barh(range(len(falls)), [num(r, "min_fluid_fraction") for r in falls], color="tab:blue")
        ax.set_yticks(range(len(falls)), labels, fontsize=6)
        ax.axvline(0.99, color="tab:red", lw=0.8, label="goal 0.99")
        ax.set(xlabel="min fluid fraction in free fall", title="remedies", xlim=(0.85, 1.005))
        ax.legend(fontsize=6)
    save(fig, "validation_fluid_fraction.png")
    out.append("### Fluid fraction\n\nThe fluid fraction inside the fluid's outline (docs/math.md (A3)) over time, case "
               "by case, and the smallest one of each remedy's free fall; the dotted line is the fraction of disks "
               "packed hexagonally, where a fluid at zero pressure ends (A4).\n\n"
               "![fluid fraction](img/validation_fluid_fraction.png)\n")

# --- Archimedes -----------------------------------------------------------------------------------------
arch = read("archimedes.csv")
arch_series = read("archimedes_series.csv")
if arch:
    out.append("### Archimedes: a block held under water (V7)\n")
    out.append(table(["start", "N", "ε", "dt", "set-up s", "wall s", "mean F_x / ρgA", "mean F_y error",
                      "spread of F_y / ρgA", "KE/PE at the end"],
                     [[r["start"], r["particles"], g(r["epsilon"]), g(r["dt"]), g(r["setup_seconds"]),
                       g(r["seconds"]), pct(r["force_x_relative"]), pct(r["force_y_error"]), g(r["force_y_spread"]),
                       g(r["kinetic_ratio"])] for r in arch]))
    for start in sorted({r["start"] for r in arch}):
        rows = [r for r in arch if r["start"] == start]
        if len(rows) > 1:
            out.append(f"\n|Mean force error| against N, start {start}: order {order(rows, 'force_y_error'):.2f} in N.\n")
    for r in arch:
        speed.append(("archimedes", f"N={r['particles']} {r.get('start', 'none')}", num(r, "setup_seconds") + num(r, "seconds"),
                      max(abs(num(r, "force_y_error")), 1e-16)))
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    groups = defaultdict(list)
    for r in arch_series:
        groups[(r["start"], int(r["particles"]))].append(r)
    buoyancy = 9.81 * 0.02
    for (start, n), rows in sorted(groups.items()):
        t = [num(r, "time") for r in rows]
        style = "-" if start == "flow" else ":"
        ax[0].plot(t, [num(r, "force_y") / buoyancy for r in rows], lw=0.6, ls=style, label=f"N={n} {start}")
        ax[1].plot(t, [num(r, "force_x") / buoyancy for r in rows], lw=0.6, ls=style, label=f"N={n} {start}")
    ax[0].axhline(1.0, color="black", lw=0.8, ls="--", label="ρgA")
    two_panels(fig, ax, ("t [s]", "F_y / ρgA", "Archimedes: the vertical force"),
               ("t [s]", "F_x / ρgA", "the horizontal force (0 at rest)"), "validation_archimedes.png", "Archimedes")

# --- stability maps -------------------------------------------------------------------------------------
stab = read("stability.csv")
CLASSES = ["stable", "interior_air", "energy_growth", "solver_failure", "left_box"]
COLOURS = {"stable": "tab:green", "interior_air": "gold", "energy_growth": "tab:red",
           "solver_failure": "tab:purple", "left_box": "black"}
if stab:
    out.append("### Stability maps\n")
    for scene in ["drop", "dam-break"]:
        variants = sorted({(r["method"], r["backend"]) for r in stab if r["scene"] == scene})
        fig, axes = plt.subplots(1, len(variants), figsize=(3.6 * len(variants), 3.6), squeeze=False)
        for ax, (method, backend) in zip(axes[0], variants):
            rows = [r for r in stab if r["scene"] == scene and r["method"] == method and r["backend"] == backend]
            for c in CLASSES:
                pts = [r for r in rows if r["class"] == c]
                ax.scatter([num(r, "softness") for r in pts], [num(r, "omega_dt") for r in pts], c=COLOURS[c],
                           s=90, marker="s", label=c.replace("_", " "))
            ax.set_xscale("log")
            ax.set(xlabel="softness S", ylabel="ω dt", title=f"{scene}: {method}/{backend}")
        axes[0][0].legend(fontsize=6, loc="upper left")
        save(fig, f"validation_stability_{scene.replace('-', '_')}.png")
        out.append(f"\n![stability {scene}](img/validation_stability_{scene.replace('-', '_')}.png)\n")
        counts = defaultdict(int)
        for r in stab:
            if r["scene"] == scene:
                counts[r["class"]] += 1
        out.append("\n" + scene + ": " + ", ".join(f"{counts[c]} {c.replace('_', ' ')}" for c in CLASSES if counts[c]) + ".\n")

# --- speed against accuracy -----------------------------------------------------------------------------
if speed:
    cases = sorted({s[0] for s in speed})
    fig, axes = plt.subplots((len(cases) + 2) // 3, 3, figsize=(13, 3.75 * ((len(cases) + 2) // 3)), squeeze=False)
    for ax, case in zip(axes.flat, cases):
        pts = [s for s in speed if s[0] == case]
        for label, seconds, error in [(s[1], s[2], s[3]) for s in pts]:
            marker = "o"
            if "lbfgs" in label:
                marker = "s"
            elif "clipper" in label:
                marker = "D"
            elif "tol 0.0001" in label or "tol 1e-04" in label or "tol 1.0e-04" in label:
                marker = "v"
            elif "tol 1e-08" in label or "tol 1.0e-08" in label or "tol 1e-10" in label or "tol 1.0e-10" in label:
                marker = "^"
            ax.loglog(seconds, max(error, 1e-16), marker, ms=5)
            ax.annotate(label.replace("series ", ""), (seconds, max(error, 1e-16)), fontsize=4.5)
        ax.set(xlabel="wall time [s]", ylabel="error", title=case)
    for ax in axes.flat[len(cases):]:
        ax.axis("off")
    save(fig, "validation_speed_accuracy.png")
    out.append("### Speed against accuracy\n\nEach case's error (free fall: centre of mass; hydrostatic: face-pressure "
               "RMS; Taylor–Green: position error; Rayleigh–Taylor: |σ error|; elliptical drop: |b error|; dam break: "
               "shifted RMS ΔT; Archimedes: |mean force error|) against the run's wall time on this 2-core machine (shared, so times are noisy): circles "
               "Newton at 10⁻⁶, triangles down 10⁻⁴, up 10⁻⁸ (10⁻¹⁰), squares L-BFGS, diamonds the clipper.\n\n"
               "![speed against accuracy](img/validation_speed_accuracy.png)\n")

text = "\n".join(out)
report = REPORT.read_text()
if BEGIN in report and END in report:
    head, rest = report.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    REPORT.write_text(head + BEGIN + "\n" + text + "\n" + END + tail)
else:
    REPORT.write_text(report + "\n" + BEGIN + "\n" + text + "\n" + END + "\n")
print(f"plot.py: {len(list(IMAGES.glob('validation_*.png')))} charts in {IMAGES}, report section in {REPORT}")
