"""The cost model: its constants are the fit of the last `make bench`, and it prices runs."""

import json
import pathlib

import pytest

from sphswe_cli import core, cost
from sphswe_cli.plan import make_plan
from sphswe_cli.scenario.resolve import resolve

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_stored_constants_are_the_fit_of_the_stored_benchmark():
    results = json.loads((ROOT / "benchmarks" / "results.json").read_text())
    fitted = json.loads(json.dumps(cost.fit(results)))
    assert fitted == cost.load()


def seconds(**sets):
    data = {"particles": {"count": sets.pop("count", 4096)}, "time": {"steps": 100}}
    data["initial"] = {"preset": "balanced_vortex"}
    for key, value in sets.items():
        section, name = key.split("__")
        data.setdefault(section, {})[name] = value
    sc, params = resolve(data)
    plan = make_plan(sc, params)
    forces = core.SCHEMES[sc.time.scheme].force_evaluations
    return cost.seconds(plan, forces, 2, sc.precision)


def test_the_price_follows_particles_forces_neighbours_and_precision():
    base = seconds()
    assert seconds(count=16384) == pytest.approx(4 * base, rel=0.1)
    verlet = seconds(time__scheme="verlet")
    forces = core.SCHEMES["blanes_moan4"].force_evaluations
    assert base == pytest.approx(forces * verlet, rel=1e-9)
    wide = seconds(kernel__type="gaussian", kernel__support=8.0)
    narrow = seconds(kernel__type="gaussian", kernel__support=5.0)
    assert wide > 2 * narrow

    sc, params = resolve({"particles": {"count": 4096}, "initial": {"preset": "balanced_vortex"}})
    plan = make_plan(sc, params)
    f64 = cost.seconds(plan, 1, 2, "float64")
    assert cost.seconds(plan, 1, 2, "float32") == pytest.approx(
        f64 / cost.load()["float32_speedup"]
    )
