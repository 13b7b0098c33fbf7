"""Only what the scene requires: what the plan leaves out, and the sums it skips."""

import numpy as np

from sphswe_cli import core
from sphswe_cli.plan import make_plan
from sphswe_cli.scenario.resolve import resolve
from tests.helpers import bumpy_mass, make_scene, swirl


def left_out(data):
    sc, params = resolve(data)
    return make_plan(sc, params).left_out


def test_the_plan_lists_what_the_scene_does_not_ask_for():
    base = {"particles": {"count": 1024}, "initial": {"depth": "1 + 0.01*cos(2*pi*x)"}}
    listed = " | ".join(left_out(base))
    assert "rotation" in listed and "circulation loops" in listed and "remeshing" in listed
    rotating = dict(base, physics={"f0": 1.0})
    assert not any(s.startswith("rotation") for s in left_out(rotating))
    quiet = dict(base, diagnostics={"enstrophy": False, "quality": False})
    listed = " | ".join(left_out(quiet))
    assert "enstrophy" in listed and "flow-quality" in listed
    equal = dict(base, particles={"count": 1024, "placement": "equal_mass"})
    assert any("number density" in s for s in left_out(equal))


def test_equal_masses_take_the_number_density_from_the_depth():
    # the number density is not summed a second time: it is the depth over the mass
    for mass, summed in ((None, False), (bumpy_mass(), True)):
        model, state = make_scene(16, 16, vel=swirl())
        if mass is not None:
            model, state = make_scene(16, 16, vel=swirl(), mass=mass)
        stepper = core.Stepper(model, state, 0.01, scheme="verlet")
        stepper.prime()
        expected = stepper.sums.number_density()
        np.testing.assert_allclose(stepper._ndens, expected, rtol=1e-12)
        assert np.all(state.mass == state.mass[0]) != summed


def test_equal_masses_make_37_the_36_sum():
    # (3.7)'s (m_k + m_j) / 2 is m_j when the masses are equal: the same force as (3.6)
    for tolerance, kernel, support in (
        (None, "wendland_c4", 5.0),
        (1e-10, "periodic_gaussian", None),
    ):
        kw = {} if support is None else {"support": support}
        f = {}
        for form in ("3.6", "3.7"):
            model, state = make_scene(
                16,
                16,
                kernel=kernel,
                momentum=form,
                vel=swirl(),
                jitter=0.1,
                tolerance=tolerance,
                **kw,
            )
            f[form] = core.acceleration(model=model, state=state)
        np.testing.assert_allclose(f["3.7"][0], f["3.6"][0], rtol=0, atol=1e-14)
        np.testing.assert_allclose(f["3.7"][1], f["3.6"][1], rtol=0, atol=1e-14)
