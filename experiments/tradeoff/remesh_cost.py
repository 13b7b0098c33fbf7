"""What one remesh costs, in steps of the run it belongs to.

    python experiments/tradeoff/remesh_cost.py [SCENARIO] [--set KEY=VALUE ...]

builds the scenario's initial state (by default the tight dipole, dipole_tight.yaml, with
sphswe's defaults), warms the core, times five steps and five remeshes of each mass rule
alternately, best of three rounds, and prints the remesh's cost over the step's. Both are
timed on the same stepper, in one process, so the ratio holds on a shared machine.
"""

import argparse
import time
from pathlib import Path

from sphswe_cli import core
from sphswe_cli.build import build
from sphswe_cli.plan import make_plan
from sphswe_cli.remesh import MASSES, Remesher
from sphswe_cli.scenario.resolve import load

HERE = Path(__file__).resolve().parent


def best(f, rounds=3, repeat=5):
    out = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(repeat):
            f()
        out.append((time.perf_counter() - t0) / repeat)
    return min(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default=str(HERE / "dipole_tight.yaml"))
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    a = ap.parse_args(argv)
    sc, params, _ = load(a.scenario, a.overrides)
    plan = make_plan(sc, params)
    scene = build(plan, sc, params)
    stepper = core.Stepper(scene.model, scene.state, plan.dt, scheme=sc.time.scheme)
    stepper.step(2)
    step = best(lambda: stepper.step(1))
    print(
        f"{plan.particles:,} particles, {sc.kernel.type}, {sc.time.scheme}: "
        f"one step {step * 1e3:.0f} ms"
    )
    for masses in MASSES:
        remesh = Remesher(scene.model, plan.lattice, plan.lattice_shape, masses)
        try:
            remesh(stepper)  # (the lattice's systems, built once)
            cost = best(lambda r=remesh: r(stepper))
        except ValueError as exc:
            print(f"  remesh, masses {masses}: refused ({exc})")
            continue
        print(f"  remesh, masses {masses}: {cost * 1e3:.0f} ms = {cost / step:.2f} steps")


if __name__ == "__main__":
    main()
