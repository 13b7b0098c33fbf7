"""Work-precision diagrams and docs/accuracy.md's section "Choosing speed or accuracy".

    python experiments/tradeoff/plot.py OUT [--readme docs/accuracy.md] [--figures DIR]

reads OUT/kernels.csv, OUT/analytic.csv, OUT/compositions.csv, OUT/stability.csv and
OUT/threads.csv (written by the scripts beside this file), draws the diagrams (error
against wall time, log-log, the Pareto front marked) and rewrites the page --readme names
between its tradeoff markers. Every figure in the advice is read from those files.
"""

import argparse
import csv
import math
import re
import sys
from pathlib import Path

import markers

BEGIN, END = "<!-- tradeoff:begin -->", "<!-- tradeoff:end -->"


def rows(path):
    with open(path) as f:
        return [{k: _num(v) for k, v in r.items()} for r in csv.DictReader(f)]


def _num(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return v


def name_of(r):
    return Path(str(r["run"])).name


def pareto(points):
    """Indices of the points no other point beats in both cost and error."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def _fig(path, title, xlabel, ylabel, series, front=None, hline=None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9.5, 5))
    for label, xs, ys, style in series:
        ax.loglog(xs, ys, style, label=label, ms=6)
    if front:
        fx, fy = zip(*sorted(front))
        ax.loglog(fx, fy, "-", color="0.3", lw=2, alpha=0.4, label="Pareto front")
    if hline is not None:
        ax.axhline(hline[0], color="r", ls="--", lw=1, label=hline[1])
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small", loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def kernels(out, figures):
    data = rows(out / "kernels.csv")
    for r in data:
        m = re.match(r"n(\d+)-(.*)", name_of(r))
        r["N"], r["setting"] = int(m.group(1)), m.group(2)
    persistence = sum(r["depth_err_persistence"] for r in data) / len(data)
    settings = sorted({r["setting"] for r in data})
    styles = "os^vD<>ph*x+"
    series = []
    for i, s in enumerate(settings):
        pts = sorted((r["wall_s"], r["depth_err"]) for r in data if r["setting"] == s)
        line = "--" if s.startswith("spec-") else "-"  # spectral sums dashed
        series.append((s, [p[0] for p in pts], [p[1] for p in pts], styles[i % 12] + line))
    pts = [(r["wall_s"], r["depth_err"]) for r in data]
    front = pareto(pts)
    _fig(
        figures / "kernels.png",
        "balanced vortex, t = 10/f0: kernels x particles",
        "wall time of the run [s]",
        "depth error at the particles (relative L2)",
        series,
        [pts[i] for i in front],
        (persistence, "persistence (nothing happens)"),
    )
    return data, [data[i] for i in front], persistence


def compositions(out, figures):
    data = rows(out / "compositions.csv")
    for r in data:
        r["scheme"], r["cfl"] = name_of(r).rsplit("-cfl", 1)
    schemes = sorted({r["scheme"] for r in data})
    styles = "os^vD"
    for key, label, fname in (
        ("velocity_err", "velocity error (relative L2, grid)", "compositions.png"),
        ("E_max_rel_change", "energy error (max relative change of E)", "compositions_energy.png"),
    ):
        series = []
        for i, s in enumerate(schemes):
            pts = sorted((r["wall_s"], abs(r[key])) for r in data if r["scheme"] == s)
            series.append((s, [p[0] for p in pts], [p[1] for p in pts], styles[i % 5] + "-"))
        pts = [(r["wall_s"], abs(r[key])) for r in data]
        _fig(
            figures / fname,
            "nonlinear vortex (Ro = 1): compositions x time step",
            "wall time of the run [s]",
            label,
            series,
            [pts[i] for i in pareto(pts)],
        )
    return data, rows(out / "stability.csv")


def _g(x):
    return f"{x:.2g}"


def analytic_lines(rows_):
    """The table of the cases with an exact solution."""
    if not rows_:
        return []
    for r in rows_:
        m = re.match(r"(\w+)-n(\d+)-(.*)", name_of(r))
        r["case"], r["N"], r["setting"] = m.group(1), int(m.group(2)), m.group(3)
    lines = [
        "",
        "The cases with an exact solution (`analytic.sh`, `--reference analytic`, to "
        "t = 1): the linear inertia-gravity wave (mode 1, amplitude 1e-5 of the depth; "
        "its own nonlinearity departs from the linear solution by about 5e-5 at t = 1, "
        "the floor the defaults reach) and the gradient-wind vortex of the demo "
        "(steady, so persistence is exact):",
        "",
        "| case | kernel setting | N | depth error | persistence | velocity error | wall s |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in sorted(rows_, key=lambda r: (r["case"], r["N"], r["depth_err"])):
        lines.append(
            f"| {r['case']} | {r['setting']} | {r['N']} | {_g(r['depth_err'])} | "
            f"{_g(r['depth_err_persistence'])} | {_g(r['velocity_err'])} | "
            f"{r['wall_s']:.2g} |"
        )
    by = {(r["case"], r["setting"], r["N"]): r for r in rows_}
    g = [by.get(("wave", "default", n)) for n in (4096, 16384)]
    old = by.get(("wave", "gauss-w1.5-s6", 16384))
    c2 = by.get(("wave", "c2-s2.5", 16384))
    v = [by.get(("vortex", "default", n)) for n in (4096, 16384)]
    if all(g) and c2 and old and all(v):
        lines += [
            "",
            f"* The defaults follow the wave to {_g(g[1]['depth_err'])} at "
            f"16,384 particles ({_g(g[0]['depth_err'])} at 4,096: the wave's own "
            f"nonlinearity, which more particles do not remove), the former default, "
            f"whose error is the kernel's dispersion `omega^2 = f0^2 + c0 H k^2 "
            f"What(k)`, to {_g(old['depth_err'])} and Wendland C2 at 2.5 only to "
            f"{_g(c2['depth_err'])}; they keep the steady vortex to "
            f"{_g(v[1]['depth_err'])} ({_g(v[0]['depth_err'])} at 4,096).",
        ]
    return lines


def orders(out, figures):
    """The order x width x composition front (orders.sh) and the reference solver's own
    work-precision (reference_cost.py): figure and rows, or ``([], [])``."""
    if not (out / "orders.csv").exists():
        return [], []
    data = rows(out / "orders.csv")
    for r in data:
        m = re.match(r"n(\d+)-(.*)", name_of(r))
        r["N"], r["setting"] = int(m.group(1)), m.group(2)
    ref = rows(out / "reference_cost.csv") if (out / "reference_cost.csv").exists() else []
    styles = "os^vD<>ph*x+"
    series = []
    for i, s in enumerate(sorted({r["setting"] for r in data})):
        pts = sorted((r["wall_s"], r["depth_err"]) for r in data if r["setting"] == s)
        series.append(
            (
                s,
                [p[0] for p in pts],
                [p[1] for p in pts],
                styles[i % 12] + ("-" if s == "default" else "--"),
            )
        )
    if ref:
        series.append(
            (
                "pseudo-spectral solver (n = " + ", ".join(str(int(r["n"])) for r in ref) + ")",
                [r["wall_s"] for r in ref],
                [r["depth_err"] for r in ref],
                "k.-",
            )
        )
    pts = [(r["wall_s"], r["depth_err"]) for r in data]
    _fig(
        figures / "orders.png",
        "balanced vortex, t = 10/f0: order x width x composition",
        "wall time [s]",
        "depth error (relative L2)",
        series,
        [pts[i] for i in pareto(pts)],
    )
    return data, ref


def orders_lines(data, ref, figures_rel):
    if not data:
        return []
    lines = [
        "",
        "### Order, width and composition",
        "",
        "`orders.sh`: the same vortex against a 128 x 128 pseudo-spectral solution; "
        "every run at the default's step; `default` is sphswe's default (periodic "
        "Gaussian of order 8, width 3.5 spacings, lattice masses, `blanes_moan4`). The "
        "black curve is the pseudo-spectral solver itself at 16 to 96 points a side, "
        "against its own 192 x 192 solve (`reference_cost.py`): the cost of the same "
        "accuracy by a method that conserves nothing the particles do.",
        "",
        f"![orders]({figures_rel}/orders.png)",
        "",
        "| setting | N | depth | velocity | vorticity | gridded depth | wall s |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in sorted(data, key=lambda r: (r["setting"] != "default", r["setting"], r["N"])):
        lines.append(
            f"| {r['setting']} | {r['N']:,} | {_g(r['depth_err'])} | "
            f"{_g(r['velocity_err'])} | {_g(r['vorticity_err'])} | "
            f"{_g(r['grid_depth_err'])} | {r['wall_s']:.2g} |"
        )
    by = {(r["setting"], r["N"]): r for r in data}
    d = [by.get(("default", n)) for n in (4096, 16384, 65536)]
    if all(d[:2]):
        order = math.log(d[0]["depth_err"] / d[1]["depth_err"]) / math.log(2.0)
        text = (
            f"* The defaults: {_g(d[1]['depth_err'])} at 16,384 particles in "
            f"{d[1]['wall_s']:.2g} s, order {order:.2g} in the spacing from 4,096"
        )
        if d[2]:
            text += f", {_g(d[2]['depth_err'])} at 65,536 in {d[2]['wall_s']:.2g} s"
        lines += ["", text + "."]
        if ref:
            hit = [r for r in ref if r["depth_err"] <= d[1]["depth_err"]]
            if hit:
                r = min(hit, key=lambda r: r["wall_s"])
                lines.append(
                    f"* The pseudo-spectral solver reaches that error ({_g(r['depth_err'])}) "
                    f"at {int(r['n'])} x {int(r['n'])} points in {r['wall_s']:.2g} s: on a "
                    "smooth periodic flow it is the cheaper way to an accurate answer; "
                    "sphswe's particles are for what it cannot give (Lagrangian transport, "
                    "exact conservation of E, circulation and PV)."
                )
    return lines


def section(
    kern,
    front,
    persistence,
    comp,
    stab,
    threads,
    figures_rel,
    analytic=(),
    order_rows=(),
    ref_rows=(),
):
    by = {(r["setting"], r["N"]): r for r in kern}
    d16 = by.get(("default", 16384))
    old16 = by.get(("gauss-w1.5-s6", 16384))
    lines = [
        "## Choosing speed or accuracy",
        "",
        "Generated by `make tradeoff` (`experiments/tradeoff/`: shell scripts over "
        "`sphswe run --set`, one `sphswe analyze --reference ... --format csv` each, and "
        "`plot.py`); the CSV files and figures are in `experiments/tradeoff/results/`. The "
        "accuracy case is `experiments/tradeoff/vortex.yaml`: a geostrophically balanced "
        "Gaussian low, depth anomaly 1% of the mean depth, Rossby number (zeta_max/f0) 0.1, "
        "a box of six deformation radii, run to t = 10/f0 and compared with a pseudo-spectral "
        "solution (`spectral.py`, 128 x 128 modes). The kernel table compares the kernels at one "
        "composition, Verlet, beside the default (`blanes_moan4`). Errors are relative L2 "
        "norms of the depth anomaly at the particles; *persistence*, the error of keeping the "
        f"initial state, is {_g(persistence)}. Times are the runs' wall times on this 2-core "
        "machine (set-up excluded).",
        "",
        f"![kernels]({figures_rel}/kernels.png)",
        "",
        "| kernel setting (spacings) | N | depth error | x better than persistence | "
        "velocity error | wall s | on the front |",
        "|---|---|---|---|---|---|---|",
    ]
    fronts = {(r["setting"], r["N"]) for r in front}
    for r in sorted(kern, key=lambda r: (r["N"], r["depth_err"])):
        lines.append(
            f"| {r['setting']} | {r['N']} | {_g(r['depth_err'])} | "
            f"{persistence / r['depth_err']:.2g} | {_g(r['velocity_err'])} | "
            f"{r['wall_s']:.2g} | {'yes' if (r['setting'], r['N']) in fronts else ''} |"
        )
    lines += ["", "What the table says:", ""]
    if d16:
        lines.append(
            f"* The defaults (`periodic_gaussian` of order 8, width 3.5 spacings, lattice "
            f"masses, `blanes_moan4`) give {_g(d16['depth_err'])} at 16,384 particles, "
            f"{persistence / d16['depth_err']:.2g} times better than persistence, in "
            f"{d16['wall_s']:.2g} s" + _convergence(by, "default") + "."
        )
    if old16:
        lines.append(
            f"* The former default (`gaussian`, support 6 spacings, width 1.5 = support/4, "
            f"masses `interpolate`, Verlet) gives {_g(old16['depth_err'])} at 16,384 "
            f"particles in {old16['wall_s']:.2g} s"
            + _convergence(by, "gauss-w1.5-s6")
            + ": second order, the kernel's smoothing bias."
        )
    best = min(front, key=lambda r: r["depth_err"])
    lines.append(
        f"* The most accurate point measured: {best['setting']} at {best['N']} "
        f"particles, {_g(best['depth_err'])} "
        f"({persistence / best['depth_err']:.2g} x persistence) in "
        f"{best['wall_s']:.2g} s."
    )
    fast = [r for r in front if r["depth_err"] < persistence / 3]
    if fast:
        f = min(fast, key=lambda r: r["wall_s"])
        lines.append(
            f"* The cheapest point at least 3 times better than persistence: "
            f"{f['setting']} at {f['N']} particles ({_g(f['depth_err'])}, "
            f"{f['wall_s']:.2g} s)."
        )
    floor = [by.get(("gauss-w1.5-s4.5", n)) for n in (16384, 65536)]
    if all(floor):
        lines.append(
            f"* A Gaussian cut at 3 widths (support 4.5, width 1.5) stalls: "
            f"{_g(floor[0]['depth_err'])} at 16,384 and {_g(floor[1]['depth_err'])} at "
            f"65,536 particles. Its cut-off (exp(-9) = 1.2e-4 of the peak) changes the "
            f"physics; cut at 4 widths (exp(-16)) the same width converges. `sphswe` warns "
            f"above 1e-5."
        )
    narrow = [by.get((s, 16384)) for s in ("c2-s2.5", "gauss-w1-s4")]
    if all(narrow):
        lines.append(
            f"* Narrow kernels cannot hold a 1% anomaly on moving particles: Wendland C2 at "
            f"2.5 spacings ({_g(narrow[0]['depth_err'])}) and a Gaussian of width 1 "
            f"({_g(narrow[1]['depth_err'])}) are worse than doing nothing at 16,384 "
            f"particles, though they are the fastest and Wendland C2 conserves E to "
            f"{_g(abs(narrow[0]['E_max_rel_change']))} (the former default: "
            f"{_g(abs(old16['E_max_rel_change'])) if old16 else '?'}): conservation says nothing "
            f"about accuracy."
        )
    imq = by.get(("imq-s5", 16384))
    if imq:
        lines.append(
            f"* The truncated inverse multiquadric at its default (support 5, R = support/2.5, "
            f"cut at 0.37 of its peak) scores {_g(imq['depth_err'])} at 16,384 particles: the "
            f"cut changes the physics, as the truncation warning says."
        )
    lines += _spectral_lines(by, fronts, old16)
    lat = by.get(("gauss-w1.5-s6-lattice", 16384))
    if lat and old16:
        lines.append(
            f"* For the second-order Gaussian, masses `lattice` instead of `interpolate` cost "
            f"accuracy ({_g(lat['depth_err'])} against {_g(old16['depth_err'])}): the SPH "
            f"depth then starts as the smoothed initial depth, whose bias is O((k l)^2). "
            f"At order 8 that bias is O((k l)^8), and the defaults take lattice masses."
        )
    lines += orders_lines(list(order_rows), list(ref_rows), figures_rel)
    lines += analytic_lines(list(analytic))
    lines += [
        "",
        f"![compositions]({figures_rel}/compositions.png)",
        "",
        "| composition | forces per step | largest stable dt | velocity error at the "
        "largest cfl run | E error there | wall s |",
        "|---|---|---|---|---|---|",
    ]
    for s in stab:
        mine = [r for r in comp if r["scheme"] == s["scheme"]]
        if not mine:
            continue
        r = max(mine, key=lambda r: r["cfl"] if isinstance(r["cfl"], float) else float(r["cfl"]))
        lines.append(
            f"| {s['scheme']} | {int(s['force_evaluations_per_step'])} | "
            f"{_g(s['largest_stable_dt'])} | {_g(r['velocity_err'])} | "
            f"{_g(abs(r['E_max_rel_change']))} | {r['wall_s']:.2g} |"
        )
    lines += [
        "",
        "* " + _at_cost(comp),
        "* "
        + _energy(comp)
        + " Per force evaluation Verlet's stable step is the largest; where stability "
        "limits the step, it is the cheapest.",
    ]
    if threads:
        t1 = next(r for r in threads if name_of(r).endswith("1"))
        t2 = next(r for r in threads if name_of(r).endswith("2"))
        lines.append(
            f"* Two threads ran the default vortex in {t2['wall_s']:.2g} s against "
            f"{t1['wall_s']:.2g} s for one ({t1['wall_s'] / t2['wall_s']:.2g} x) with the "
            f"same error ({_g(t2['depth_err'])} and {_g(t1['depth_err'])}). The precision "
            "trade (float32 against float64) is measured by `make precision`: see "
            "[performance.md](performance.md)."
        )
    return "\n".join(lines)


def _spectral_lines(by, fronts, d16):
    """What the spectral settings (``spec-...``, docs/spectral.md) say, beside the direct
    default."""
    lines = []
    sp = [by.get(("spec-gauss-w1.5-t1e-6", n)) for n in (4096, 16384, 65536)]
    if all(sp) and d16:
        on = [n for n in (4096, 16384, 65536) if ("spec-gauss-w1.5-t1e-6", n) in fronts]
        lines.append(
            f"* The same Gaussian summed spectrally, with no cut (`periodic_gaussian`, width "
            f"1.5, `kernel.tolerance` 1e-6): {_g(sp[1]['depth_err'])} at 16,384 particles in "
            f"{sp[1]['wall_s']:.2g} s against the direct one's {_g(d16['depth_err'])} in "
            f"{d16['wall_s']:.2g} s, and {_g(sp[2]['depth_err'])} at 65,536 in "
            f"{sp[2]['wall_s']:.2g} s. "
            + (
                f"It is on the front at N = {', '.join(f'{n:,}' for n in on)}."
                if on
                else "It is not on the front."
            )
        )
    d65, s65 = by.get(("gauss-w1.5-s6", 65536)), by.get(("spec-gauss-w1.5-t1e-4", 65536))
    if d65 and s65:
        lines.append(
            f"* At 65,536 particles the spectral sums at tolerance 1e-4 take "
            f"{s65['wall_s']:.2g} s against the direct one's {d65['wall_s']:.2g} s, for "
            f"the same depth error ({_g(s65['depth_err'])} and {_g(d65['depth_err'])}) and a "
            f"velocity error of {_g(s65['velocity_err'])} against {_g(d65['velocity_err'])}: "
            "the cut at 4 widths, below the error at fewer particles, starts to show in the "
            "velocity here."
        )
    tol = {t: by.get((f"spec-gauss-w1.5-t{t}", 16384)) for t in ("1e-4", "1e-6", "1e-8")}
    if all(tol.values()):
        errs = ", ".join(_g(r["depth_err"]) for r in tol.values())
        walls = ", ".join(f"{r['wall_s']:.2g}" for r in tol.values())
        spread = (
            max(r["depth_err"] for r in tol.values()) / min(r["depth_err"] for r in tol.values())
            - 1.0
        )
        lines.append(
            f"* Its tolerance, 1e-4, 1e-6 or 1e-8, gives {errs} at 16,384 particles in "
            f"{walls} s: the errors differ by {100 * spread:.2g}%, since even 1e-4 of the "
            "mean depth is far below the particles' own error; a tighter tolerance only "
            "costs modes."
        )
    widths = {w: by.get((f"spec-gauss-w{w}-t1e-6", 16384)) for w in ("1.25", "1.5", "2")}
    if all(widths.values()):
        lines.append(
            "* Widths 1.25, 1.5 and 2 spacings, spectrally: "
            f"{', '.join(_g(r['depth_err']) for r in widths.values())} at 16,384 particles "
            "(directly, cut at 4 widths: "
            + ", ".join(
                _g(by[(f"gauss-w{w}-s{4 * float(w):g}", 16384)]["depth_err"])
                if (f"gauss-w{w}-s{4 * float(w):g}", 16384) in by
                else "?"
                for w in ("1.25", "1.5", "2")
            )
            + ")."
        )
    imq, imq_lattice = (by.get((name, 16384)) for name in ("spec-imq", "spec-imq-lattice"))
    if imq and imq_lattice:
        lines.append(
            f"* The paper's kernel itself (`periodic_imq`, summed spectrally) scores "
            f"{_g(imq['depth_err'])} at 16,384 particles with its default, interpolated "
            f"masses and {_g(imq_lattice['depth_err'])} with lattice masses, whose depth its "
            "transform scales wave by wave (the plan warns): its global weight, which "
            "cannot be normalised, gives the dispersion `omega^2 ~ k`, another model than "
            "the shallow water equations this case is measured against, and its velocity "
            "interpolant is no partition of unity, so its vorticity on the grid means "
            "little (docs/model.md §8)."
        )
    return lines


def _convergence(by, setting):
    e = [by.get((setting, n)) for n in (4096, 16384, 65536)]
    if not all(e):
        return ""
    return (
        f"; the error falls {e[0]['depth_err'] / e[1]['depth_err']:.2g} x from 4,096 to "
        f"16,384 particles and {e[1]['depth_err'] / e[2]['depth_err']:.2g} x to 65,536 "
        f"({_g(e[2]['depth_err'])}, {e[2]['wall_s']:.2g} s)"
    )


def _at_cost(comp):
    """Each scheme's velocity error at one common cost (log-log interpolation between its
    runs), the cost being the cheapest at which every scheme has a stable run."""
    schemes = sorted({r["scheme"] for r in comp})
    runs = {
        s: sorted((r["wall_s"], r["velocity_err"]) for r in comp if r["scheme"] == s)
        for s in schemes
    }
    cost = max(pts[0][0] for pts in runs.values())
    at = {}
    for s, pts in runs.items():
        for (c0, e0), (c1, e1) in zip(pts, pts[1:]):
            if c0 <= cost <= c1:
                w = math.log(cost / c0) / math.log(c1 / c0) if c1 > c0 else 0.0
                at[s] = math.exp(math.log(e0) + w * (math.log(e1) - math.log(e0)))
                break
        else:
            at[s] = pts[0][1] if abs(pts[0][0] - cost) < 1e-12 else float("nan")
    ranked = sorted(at.items(), key=lambda kv: kv[1])
    return (
        f"At a common cost of {cost:.2g} s of wall time the velocity errors were "
        + ", ".join(f"{s} {_g(e)}" for s, e in ranked)
        + f": at equal cost {ranked[0][0]} is the most accurate here."
    )


def _energy(comp):
    """The energy error at the smallest step of each scheme (bounded for the symplectic
    ones: it falls with the step at the scheme's order)."""
    out = []
    for s in sorted({r["scheme"] for r in comp}):
        mine = sorted((float(r["cfl"]), r) for r in comp if r["scheme"] == s)
        lo, hi = mine[0][1], mine[-1][1]
        out.append(
            f"{s} {_g(abs(lo['E_max_rel_change']))} (at cfl {mine[0][0]:g}) to "
            f"{_g(abs(hi['E_max_rel_change']))} (at cfl {mine[-1][0]:g})"
        )
    return "Energy errors (max relative change of E over the run): " + "; ".join(out) + "."


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="the directory the scripts wrote")
    ap.add_argument("--readme", type=Path, default=None, help="rewrite this README section")
    ap.add_argument("--figures", type=Path, default=None, help="where the PNGs go")
    args = ap.parse_args(argv)
    figures = args.figures or args.out
    figures.mkdir(parents=True, exist_ok=True)
    kern, front, persistence = kernels(args.out, figures)
    comp, stab = compositions(args.out, figures)
    threads = rows(args.out / "threads.csv") if (args.out / "threads.csv").exists() else []
    analytic = rows(args.out / "analytic.csv") if (args.out / "analytic.csv").exists() else []
    order_rows, ref_rows = orders(args.out, figures)
    if args.readme:
        text = section(
            kern,
            front,
            persistence,
            comp,
            stab,
            threads,
            markers.link(figures, args.readme),
            analytic,
            order_rows,
            ref_rows,
        )
        markers.rewrite(args.readme, BEGIN, END, text)
    for f in sorted(figures.glob("*.png")):
        print(f)


if __name__ == "__main__":
    sys.exit(main())
