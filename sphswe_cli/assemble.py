"""Assembling a run: from its scenario, plan and stepper to a
:class:`~.simulation.Simulation` whose activities are the writers, the callbacks and the
checkpointer, each on its schedule (:mod:`.schedules`). Nothing is opened here.

:func:`output_spec` makes the :class:`~.writers.OutputSpec` the writers are built from (the
units, the global attributes of :mod:`.attributes`, the run's identity, dtype and
compression); :func:`simulation` builds the rest. A resumed run passes the checkpoint it
continues from (``restored``) to the constructors of what takes back its state: the
diagnostics, the checkpointer and the simulation.
"""

import numpy as np

from . import checkpoint, core
from .attributes import global_attributes, resumed_attributes, threads
from .health import HealthWatch
from .io import netcdf
from .remesh import Remesher
from .scenario.resolve import to_yaml
from .schedules import Every
from .simulation import (
    Diagnostics,
    EnergyCheck,
    Grid,
    ProgressReport,
    Remesh,
    Simulation,
    ThreadGovernor,
    WallClockLimit,
)
from .writers import DiagnosticsWriter, GridWriter, LoopsWriter, OutputSpec, TrajectoryWriter


def output_spec(sc, plan, *, command_line, run_id, resumed=False):
    """The :class:`~.writers.OutputSpec` of a run's files: a new run's global attributes,
    or (``resumed``) those a resumed run sets over its files'."""
    scenario_yaml = to_yaml(sc)
    if resumed:
        attrs = resumed_attributes(
            plan, command_line=command_line, scenario_yaml=scenario_yaml, run_id=run_id
        )
    else:
        attrs = global_attributes(
            sc, plan, command_line=command_line, scenario_yaml=scenario_yaml, run_id=run_id
        )
    return OutputSpec(
        units=netcdf.units(
            sc.domain.length_unit,
            sc.domain.time_unit,
            calendar=sc.output.time_coordinate == "calendar",
        ),
        attrs=attrs,
        run_id=run_id,
        dtype="f4" if sc.output.dtype == "float32" else "f8",
        compress=sc.output.compress,
    )


def _writers(sc, plan, stepper, loops, spec, grid, diagnostics):
    """The run's writers, the diagnostics writer first."""
    st = stepper.state
    diag_every, out_every = Every(plan.diagnostics_every), Every(plan.output_every)
    writers = [DiagnosticsWriter(diag_every, spec, optional=diagnostics.optional, loops=plan.loops)]
    if loops is not None:
        writers.append(LoopsWriter(out_every, spec, loops=loops, specs=plan.loops))
    if sc.output.trajectories:
        writers.append(
            TrajectoryWriter(
                out_every,
                spec,
                fields=sc.output.particle_fields,
                ids=np.arange(st.n),
                mass=st.masses(),
                pv=st.pv_labels(),
            )
        )
    if sc.output.grid:
        writers.append(GridWriter(out_every, spec, grid=grid, fields=sc.output.grid_fields))
    return writers


def _callbacks(sc, plan, stepper, loops, health, *, progress, max_wall, adaptive_threads):
    """The run's callbacks, in the order they run: the checks, the report and the health
    warnings read the frame; the remesh follows them, and what may pause the run comes
    last (its checkpoint must hold the remeshed state)."""
    diag_every = Every(plan.diagnostics_every)
    energy = "E" if sc.momentum == core.MOMENTUM_MASS else "H"
    callbacks = [
        EnergyCheck(diag_every, energy, sc.diagnostics.energy_tolerance),
        ProgressReport(progress),
    ]
    if loops is not None or health.quality_tolerance is not None:
        callbacks.append(health)
    if plan.remesh_every is not None:
        # not at the start, nor at a stop step between multiples (so a run extended from
        # its end remeshes where the longer run would)
        callbacks.append(
            Remesh(
                Every(plan.remesh_every, at_start=False, at_stop=False),
                Remesher(stepper.model, plan.lattice, plan.lattice_shape, plan.remesh_masses),
            )
        )
    if max_wall is not None:
        callbacks.append(WallClockLimit(60.0 * max_wall))
    if adaptive_threads:
        callbacks.append(ThreadGovernor(threads(), note=progress.note))
    return callbacks


def simulation(
    sc,
    plan,
    stepper,
    loops,
    spec,
    *,
    files,
    progress,
    started,
    max_wall=None,
    adaptive_threads=False,
    restored=None,
):
    """The simulation of a plan, its files to go in ``files`` (nothing opened yet).

    ``progress``: the display, whose ``warn`` also gets the loops' health warnings;
    ``started``: when this session of the run began (``time.perf_counter``); ``max_wall``:
    minutes before the run pauses; ``adaptive_threads``: a
    :class:`~.simulation.ThreadGovernor` may change the thread count; ``restored``: the
    checkpoint a resumed run continues from."""
    grid = Grid(sc.domain.Lx, sc.domain.Ly, plan.grid_shape)
    health = HealthWatch(
        Every(plan.diagnostics_every),
        progress.warn,
        model=stepper.model,
        depth_ref=plan.depth_max0,
        grid=grid,
        loops=loops,
        loop_names=[name for _, name in plan.loops],
        area_tolerance=[lp.area_tolerance for lp in sc.loops],
        quality=sc.diagnostics.quality,
        quality_tolerance=sc.diagnostics.quality_tolerance,
        restored=restored,
    )
    diagnostics = Diagnostics(
        stepper.model,
        depth_ref=plan.depth_max0,
        omega_max_dt=plan.stability.omega_max_dt,
        enstrophy=sc.diagnostics.enstrophy,
        quality=sc.diagnostics.quality,
        grid=grid,
        loops=loops,
        health=health,
        restored=restored,
    )
    writers = _writers(sc, plan, stepper, loops, spec, grid, diagnostics)
    callbacks = _callbacks(
        sc,
        plan,
        stepper,
        loops,
        health,
        progress=progress,
        max_wall=max_wall,
        adaptive_threads=adaptive_threads,
    )
    ck, specs = sc.checkpoint, (loops.specs if loops else [])
    checkpointer = checkpoint.Checkpointer(
        files,
        every_steps=ck.every_steps,
        every_minutes=ck.every_minutes,
        keep=ck.keep,
        extra={
            "scenario": to_yaml(sc),
            "plan": plan.to_json(),
            "run_id": spec.run_id,
            "loop_specs_kind": [k for k, _ in specs],
            "loop_specs_index": [j for _, j in specs],
        },
        last_step=None if restored is None else int(restored["state_nstep"]),
        started=started,
        wall_offset=0.0 if restored is None else float(restored.get("timers_wall_s", 0.0)),
    )
    return Simulation(
        stepper,
        stop_step=plan.steps,
        diagnostics=diagnostics,
        writers=writers,
        callbacks=callbacks,
        checkpointer=checkpointer,
        restored=restored,
    )
