"""What a planned run will cost, in seconds of wall time, from constants `make bench` measures.

A step costs its scheme's force evaluations, each of them:

* direct sums: ``N * neighbours / pairs_per_s`` (the kernel's pair throughput) and
  ``N * per_particle_s`` (the gathers, the drift and the neighbour search);
* spectral sums: ``N * a * log10(1 / tolerance) + b * M`` for ``M`` Fourier modes (the
  spreading to and from the grid, whose width grows with the digits asked, and the FFTs);

at the thread count the run will use (1, or 2 and more), float32 faster by the measured
factor; a remesh costs one force evaluation's sums (two when corrected).
``benchmarks/bench_core.py`` fits the constants (:func:`fit`) to its own measurements and
writes them to ``cost_model.json`` beside this module.
"""

import json
import math
from importlib import resources

import numpy as np

FILE = "cost_model.json"


def load():
    """The constants measured by the last `make bench` (``cost_model.json``)."""
    return json.loads(resources.files(__package__).joinpath(FILE).read_text())


def _threads(threads):
    return "2" if threads >= 2 else "1"


def seconds(plan, scheme_forces, threads, precision="float64", constants=None):
    """The wall time of the whole run a :class:`~.plan.RunPlan` describes."""
    c = constants or load()
    t = c[_threads(threads)]
    n = plan.particles
    if plan.evaluation == "spectral":
        digits = math.log10(1.0 / plan.tolerance)
        force = n * t["spectral_digit_s"] * digits + math.prod(plan.modes) * t["spectral_mode_s"]
    else:
        pairs = t["pairs_per_s"].get(plan.kernel, t["pairs_per_s"]["default"])
        force = n * plan.neighbours / pairs + n * t["per_particle_s"]
    step = scheme_forces * force
    if precision == "float32":
        step /= c["float32_speedup"]
    total = plan.steps * step
    if plan.remesh_every:  # a remesh sums the old particles' fields at the sites, and a
        # corrected one the new particles' own (measured: 0.2 to 1 step's cost each)
        sums = 2 if plan.remesh_masses == "corrected" else 1
        total += plan.steps // plan.remesh_every * sums * force
    return total


def fit(results):
    """The constants from ``benchmarks/results.json``'s measurements."""
    out = {"measured": results.get("date"), "machine": results.get("machine")}
    for threads in ("1", "2"):
        rows = results["variants"][threads]
        pairs = {
            r["kernel"]: r["pairs_per_s"] for r in rows if r["momentum"] == "3.6" and r["f0"] == 0.0
        }
        pairs["default"] = float(np.median(list(pairs.values())))
        core = [r for r in results["core"] if r["threads"] == int(threads)]
        per = [1.0 / r["core"] - r["mean_neighbours"] / pairs["wendland_c2"] for r in core]
        spec = [
            dict(r, tolerance=r.get("tolerance", 1e-6))
            for r in results["spectral"]["by_tolerance"] + results["spectral"]["by_width"]
            if r["threads"] == int(threads)
        ]
        A = np.array(
            [[math.log10(1.0 / r["tolerance"]), math.prod(r["modes"]) / r["n"]] for r in spec]
        )
        y = np.array([1.0 / r["spectral"] for r in spec])
        coef = np.maximum(np.linalg.lstsq(A, y, rcond=None)[0], 0.0)
        out[threads] = {
            "pairs_per_s": pairs,
            "per_particle_s": max(float(np.median(per)), 0.0),
            "spectral_digit_s": float(coef[0]),
            "spectral_mode_s": float(coef[1]),
        }
    ratios = [r["ratio"] for r in results["precision"]]
    out["float32_speedup"] = float(np.median(ratios))
    return out
