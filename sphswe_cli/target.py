"""``accuracy.target_error``: the cheapest run the error model predicts reaches a target.

The search plans candidate settings (nothing is built): the particle count on a ladder of
doublings, a few kernels, two compositions, two CFL numbers, then single precision for the
winner. For each combination of the others, the smallest count whose predicted depth error
(:mod:`.predict`) meets the target is found by bisection (the error falls with the count);
each is priced by :mod:`.cost`. Keys the scenario sets are not searched. A flow that mixes
its particles within the run (:data:`.predict.MIXING_CAVEAT`), or strains its lattice past
rearranging them (:data:`.predict.STRAIN_CAVEAT`), whose particle noise the prediction does
not hold, is remeshed often enough that it does neither between remeshes (every candidate
alike; trajectories.nc is then off, as a remesh requires). The winner's
keys are written into the scenario, and ``accuracy.choice`` records what was chosen, its
predicted error and cost, and the runner-up.
"""

import itertools
import os

from . import core, cost, predict
from .errors import InputError
from .plan import _physical_memory, make_plan
from .scenario.schema import Time

#: the counts tried: 4,096 doubled up to about a million
COUNTS = tuple(4096 * 2**j for j in range(9))
#: the kernels tried, each a label and the kernel section it sets
KERNELS = (
    ("periodic_gaussian, order 8, width 3.5 (the default)", {}),
    (
        "periodic_gaussian, order 6, width 2.5",
        {"type": "periodic_gaussian", "order": 6, "width": 2.5},
    ),
    (
        "periodic_gaussian, order 4, width 2",
        {"type": "periodic_gaussian", "order": 4, "width": 2.0},
    ),
    ("gaussian, width 1.5, support 6, direct sums", {"type": "gaussian"}),
)
#: the compositions tried: the default (of order 4) and Stormer-Verlet
SCHEMES = (Time.model_fields["scheme"].default, "verlet")
CFLS = (0.25, 0.125)
#: the tightest spectral tolerance the search sets (the schema's least)
TOLERANCE_MIN = 1e-14
#: the mixing index between two remeshes the search aims at, where a flow mixes its
#: particles within the run: half the index above which the prediction says it would (on
#: the random balanced preset, 16,384 particles, remeshes at mixing 0.12 and 0.23 measure
#: 1.4 and 1.5 times the noise-free prediction; at 0.46, 2.8 times)
REMESH_MIXING = predict.MIXING_CAVEAT / 2
#: the lattice strain between two remeshes the search aims at, where the flow strains its
#: lattice past :data:`.predict.STRAIN_CAVEAT` within the run: half of it (the balanced_vortex
#: preset to t = 1, strain 2.2, at 16,384 particles: 8.3e-3 unremeshed, 9.5e-6 remeshed
#: every 0.1, the noise-free prediction 1.3e-5)
REMESH_STRAIN = predict.STRAIN_CAVEAT / 2


def _given(sc, section=None):
    """The keys of ``sc.<section>`` (of ``sc`` itself without one) set to other than null:
    by ``--set``, at any value; by the file, at other than their defaults (a key written
    at its default, as `sphswe init` writes them all, is free to be chosen)."""
    obj = sc if section is None else getattr(sc, section)
    prefix = "" if section is None else f"{section}."
    fields = type(obj).model_fields
    out = set()
    for k in obj.model_fields_set & set(fields):
        v = getattr(obj, k)
        if v is None:
            continue
        if prefix + k in sc._overridden or v != fields[k].get_default(call_default_factory=True):
            out.add(k)
    return out


def _threads():
    return min(os.cpu_count() or 1, 2)


def _candidate(sc, kernel, scheme, cfl, precision, count):
    update = {}
    if kernel is not None:
        update["kernel"] = (
            sc.kernel.model_copy(update=kernel, deep=True) if kernel else type(sc.kernel)()
        )
    t = {}
    if scheme is not None:
        t["scheme"] = scheme
    if cfl is not None:
        t["cfl"] = cfl
    if t:
        update["time"] = sc.time.model_copy(update=t)
    if count is not None:
        update["particles"] = sc.particles.model_copy(update={"count": count, "spacing": None})
    if precision is not None:
        update["precision"] = precision
    return sc.model_copy(update=update)


def _remeshed(sc, every_time):
    """``sc`` remeshed every ``every_time`` (trajectories.nc off, which a remesh requires),
    with corrected masses unless the scenario chooses them: the fields a remesh samples
    from disordered particles carry their noise, which the interpolation's deconvolution
    amplifies by up to ``1 / What`` and the Richardson correction by at most 2 (the
    balanced_vortex preset, order 6 at width 2.5, 16,384 particles, remeshed every 0.1 to
    t = 1: 9.4e-3 interpolated, 5.6e-7 corrected)."""
    remesh = {"every_time": every_time, "every_steps": None}
    if "masses" not in _given(sc, "remesh"):
        remesh["masses"] = "corrected"
    return sc.model_copy(
        update={
            "remesh": sc.remesh.model_copy(update=remesh),
            "output": sc.output.model_copy(update={"trajectories": False}),
        }
    )


def _remesh_time(scenario, params, counts):
    """``{"every_time", "mixing_run", "mixing_between", "strain_run", "strain_between"}``:
    the model time between remeshes that every candidate gets, and the flow's mixing index
    and lattice strain over the run and between remeshes; or None: where the flow neither
    mixes its particles nor strains its lattice past rearranging them within the run, where
    the scenario sets a remesh cadence itself, or where the run cannot be remeshed (a chain
    of particles among its loops)."""
    if {"every_time", "every_steps"} & _given(scenario, "remesh"):
        return None
    probe = _candidate(scenario, None, None, None, None, counts[0])
    try:
        plan = make_plan(probe, params)
    except InputError:
        return None
    pred = plan.accuracy.predicted_error
    if pred is None:
        return None
    over = max(pred["mixing"] / REMESH_MIXING, pred["strain"] / REMESH_STRAIN)
    if not (pred["mixing"] > predict.MIXING_CAVEAT or pred["strain"] > predict.STRAIN_CAVEAT):
        return None
    every = plan.dt * plan.steps / over
    for _ in range(8):  # the excursion of the waves is not linear in time: check it
        try:
            between = make_plan(_remeshed(probe, every), params).accuracy.predicted_error
        except InputError:
            return None
        if (
            between is not None
            and between["mixing"] <= REMESH_MIXING * 1.05
            and between["strain"] <= REMESH_STRAIN * 1.05
        ):
            return {
                "every_time": every,
                "mixing_run": pred["mixing"],
                "mixing_between": between["mixing"],
                "strain_run": pred["strain"],
                "strain_between": between["strain"],
            }
        every /= 2
    return None


def _price(sc, params, cap, target=None):
    """``(plan, predicted depth error, seconds, scenario)``, or None where the plan refuses
    it or it needs more memory than ``cap``. With ``target``, spectral sums whose floor
    would take more than a third of it get a tighter ``kernel.tolerance``."""
    try:
        plan = make_plan(sc, params)
    except InputError:
        return None
    if plan.accuracy.predicted_error is None:
        raise InputError(
            f"accuracy.target_error={sc.accuracy.target_error:g}: the initial depth is uniform, "
            "so its anomaly's relative error (what the target asks for) has nothing to be "
            "relative to; give the settings instead"
        )
    sums = plan.accuracy.predicted_error["depth"]["terms"]["sums"]
    if target is not None and plan.evaluation == "spectral" and sums > target / 3:
        tol = max(plan.tolerance * target / (3.0 * sums), TOLERANCE_MIN)
        if tol < plan.tolerance:
            tight = sc.model_copy(
                update={"kernel": sc.kernel.model_copy(update={"tolerance": tol})}
            )
            return _price(tight, params, cap)
    if plan.memory_bytes > cap:
        return None
    forces = core.SCHEMES[sc.time.scheme].force_evaluations
    err = plan.accuracy.predicted_error["depth"]["total"]
    return plan, err, cost.seconds(plan, forces, _threads(), sc.precision), sc


def _smallest(price, counts, target):
    """Bisection on the count ladder: ``(best priced point meeting target or None, the
    lowest-error point seen)``."""
    lo, hi = 0, len(counts) - 1
    seen = {}

    def at(i):
        if i not in seen:
            seen[i] = price(counts[i])
        return seen[i]

    best = None
    while lo <= hi:
        mid = (lo + hi) // 2
        p = at(mid)
        if p is not None and p[1] <= target:
            best, hi = p, mid - 1
        else:
            lo = mid + 1
    reach = [p for p in seen.values() if p is not None]
    return best, min(reach, key=lambda p: p[1]) if reach else None


def _settings(sc):
    k = sc.kernel
    return {
        "particles.count": sc.particles.count,
        "kernel.type": k.type,
        "kernel.order": k.order,
        "kernel.width": k.width,
        "kernel.support": k.support,
        "kernel.tolerance": k.tolerance,
        "time.scheme": sc.time.scheme,
        "time.cfl": sc.time.cfl,
        "precision": sc.precision,
        "remesh.every_time": sc.remesh.every_time,
        "remesh.masses": sc.remesh.masses if sc.remesh.every_time is not None else None,
        # (shown where a remesh turned it off)
        "output.trajectories": None if sc.output.trajectories else False,
    }


def _record(sc, p):
    plan, err, seconds = p
    return {
        "settings": _settings(sc),
        "particles": plan.particles,
        "predicted_error": err,
        "predicted_seconds": seconds,
        "terms": plan.accuracy.predicted_error["depth"]["terms"],
    }


def settle(scenario, params):
    """The scenario with the target's choices written in (unchanged without a target, or
    where ``accuracy.choice`` already records one); refuses an unreachable target."""
    acc = scenario.accuracy
    if acc.target_error is None or acc.choice is not None:
        return scenario
    target = acc.target_error
    cap = acc.max_memory_gib * 2**30 if acc.max_memory_gib else _physical_memory()
    counts = (None,) if {"count", "spacing"} & _given(scenario, "particles") else COUNTS
    kernels = [(None, "as given")] if _given(scenario, "kernel") else [(k, n) for n, k in KERNELS]
    time_keys = _given(scenario, "time")
    schemes = (None,) if "scheme" in time_keys else SCHEMES
    cfls = (None,) if {"dt", "cfl"} & time_keys else CFLS
    fixed_precision = "precision" in _given(scenario)
    remesh = _remesh_time(scenario, params, counts)
    base = scenario if remesh is None else _remeshed(scenario, remesh["every_time"])
    found, reachable = [], []
    for (kernel, _label), scheme, cfl in itertools.product(kernels, schemes, cfls):

        def price(count, kernel=kernel, scheme=scheme, cfl=cfl):
            sc = _candidate(base, kernel, scheme, cfl, None, count)
            return _price(sc, params, cap, None if kernel is None else target)

        best, low = _smallest(price, counts, target)
        if low is not None:
            reachable.append(low)
        if best is not None:
            found.append(best)
    if not found:
        if not reachable:
            raise InputError(
                f"accuracy.target_error={target:g}: no candidate setting could be planned "
                "within the memory (accuracy.max_memory_gib); raise it or fix fewer keys"
            )
        low = min(reachable, key=lambda q: q[1])
        terms = low[0].accuracy.predicted_error["depth"]["terms"]
        floor = max(terms, key=terms.get)
        raise InputError(
            f"accuracy.target_error={target:g}: no setting tried (up to {COUNTS[-1]:,} "
            f"particles, within {cap / 2**30:.3g} GiB of memory: accuracy.max_memory_gib) "
            f"is predicted to reach it; the best reachable is {low[1]:.3g}, with "
            f"{_describe(low[3])}, where the {floor} term ({terms[floor]:.2g}) dominates; "
            f"ask for {low[1]:.2g} or more, or allow more memory"
        )
    found.sort(key=lambda q: q[2])
    if not fixed_precision:  # single precision for the winner, where its floor allows
        sc32 = found[0][3].model_copy(update={"precision": "float32"})
        p32 = _price(sc32, params, cap)
        if p32 is not None and p32[1] <= target and p32[2] < found[0][2]:
            found.insert(0, p32)
    chosen = found[0][3]
    choice = {
        "target_error": target,
        "chosen": _record(chosen, found[0][:3]),
        "runner_up": _record(found[1][3], found[1][:3]) if len(found) > 1 else None,
        "fixed": sorted(_fixed(scenario)),
        # (what the prediction leaves out for this scene: the chosen run may miss the target)
        "caveats": list(found[0][0].accuracy.predicted_error["caveats"]),
        "candidates": len(found),
        # (why every candidate is remeshed: the mixing index and the lattice's strain over
        # the run and between remeshes; None where they are not)
        "remesh": remesh,
    }
    return chosen.model_copy(update={"accuracy": acc.model_copy(update={"choice": choice})})


def _describe(sc):
    s = _settings(sc)
    return ", ".join(f"{k}={v}" for k, v in s.items() if v is not None)


def _fixed(sc):
    out = [f"particles.{k}" for k in ("count", "spacing") if k in _given(sc, "particles")]
    out += [f"kernel.{k}" for k in sorted(_given(sc, "kernel"))]
    out += [f"time.{k}" for k in ("scheme", "cfl", "dt") if k in _given(sc, "time")]
    if "precision" in _given(sc):
        out.append("precision")
    out += [f"remesh.{k}" for k in sorted(_given(sc, "remesh"))]
    return out
