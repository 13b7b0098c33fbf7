"""Initial particle states: lattices, jitter, equal-mass placement, masses and PV labels.

docs/model.md §6. Given the initial depth ``h0(x, y)`` and velocity ``U0(x, y)`` as functions:

* placement: a square or hexagonal lattice fitted to the box (optionally jittered with a
  seed), or the lattice carried by a triangular (Knothe–Rosenblatt) transport map so that the
  particle density follows ``h0`` (``equal_mass``);
* masses: ``lattice`` (``m_k = h0(X_k) * area / N``), ``equal`` (``integral(h0) / N``),
  ``alternating`` (the lattice masses times ``2/(1+r)`` on even rows and ``2r/(1+r)`` on odd
  rows: masses in the ratio ``r`` whose pattern the kernel averages out, so the depth stays
  ``h0``; the paper's conflict needs unequal masses on an undisturbed flow), or
  ``interpolate``: solve ``sum_j m_j W(X_k - X_j) = h0(X_k)``: exactly by FFT on an
  unjittered lattice (:func:`lattice_mass_solve`), by MINRES elsewhere and to polish (the
  matrix is symmetric, and indefinite for some kernels and supports; the matrix-vector
  product is the core's depth sum); non-positive masses are refused;
* PV labels ``q_k = (zeta0(X_k) + f0) / h(X_k)`` with ``h`` the SPH depth (3.2) and ``zeta0``
  the curl of ``U0`` by central differences (relative error about 1e-10).
"""

import math

import numpy as np

from . import balance, core
from .errors import InputError
from .presets import PRESETS
from .presets._common import curl
from .scenario import culprits, expressions
from .scenario.resolve import initial_constants

# Points per side of the fine grid that integrates h0 (periodic trapezoid: spectral for
# smooth fields) and builds the transport map.
QUADRATURE_POINTS = 512
#: a mass solve that stalls below this relative residual has met float64 rounding, not a
#: singular matrix: the tolerance asked for is what cannot be reached
ROUNDING_FLOOR = 1e-12


class InitialStateError(ValueError):
    """The initial state cannot be built; the message names the setting."""


def lattice_shape(kind, Lx, Ly, count=None, spacing=None):
    """``(nx, ny)`` of a lattice with about ``count`` points or mean spacing ``spacing``."""
    n = count if count is not None else Lx * Ly / spacing**2
    if kind == "hex":
        dx = math.sqrt(Lx * Ly / (n * math.sqrt(3.0) / 2.0))
        nx = max(2, int(round(Lx / dx)))
        ny = max(2, 2 * int(round(Ly / (dx * math.sqrt(3.0) / 2.0) / 2.0)))
    else:
        d = math.sqrt(Lx * Ly / n)
        nx, ny = max(2, int(round(Lx / d))), max(2, int(round(Ly / d)))
    return nx, ny


def lattice_points(kind, nx, ny, Lx, Ly):
    return (
        core.hex_lattice(nx, ny, Lx, Ly) if kind == "hex" else core.square_lattice(nx, ny, Lx, Ly)
    )


def box_integral(f, Lx, Ly, n=QUADRATURE_POINTS):
    """``∫∫ f dx dy`` over the periodic box by the trapezoid rule on ``n x n`` points."""
    x = (np.arange(n) + 0.5) * Lx / n
    y = (np.arange(n) + 0.5) * Ly / n
    X, Y = np.meshgrid(x, y)
    return float(np.mean(f(X, Y))) * Lx * Ly


def transport_map(uniform, depth, Lx, Ly, n=QUADRATURE_POINTS // 2, chunk=4096):
    """Map points distributed uniformly to points distributed like ``depth``.

    Triangular map: ``x = Fx^-1(xi)`` with ``Fx`` the cumulative of the y-integrated depth,
    then ``y = F_{y|x}^-1(eta)`` with the conditional cumulative at that ``x``.
    """
    xi = np.mod(uniform[:, 0], Lx) / Lx
    eta = np.mod(uniform[:, 1], Ly) / Ly
    xg = (np.arange(n) + 0.5) * Lx / n
    yg = (np.arange(n) + 0.5) * Ly / n
    X, Y = np.meshgrid(xg, yg, indexing="ij")
    marginal = depth(X, Y).mean(axis=1)
    edges_x = np.linspace(0.0, Lx, n + 1)
    cdf_x = np.concatenate([[0.0], np.cumsum(marginal)])
    cdf_x /= cdf_x[-1]
    x = np.interp(xi, cdf_x, edges_x)
    y = np.empty_like(x)
    edges_y = np.linspace(0.0, Ly, n + 1)
    for s in range(0, x.size, chunk):
        xs = x[s : s + chunk]
        rows = depth(np.repeat(xs[:, None], n, axis=1), np.broadcast_to(yg, (xs.size, n)))
        cdf = np.concatenate([np.zeros((xs.size, 1)), np.cumsum(rows, axis=1)], axis=1)
        cdf /= cdf[:, -1:]
        e = eta[s : s + chunk]
        j = np.clip((cdf < e[:, None]).sum(axis=1) - 1, 0, n - 1)
        c0, c1 = cdf[np.arange(xs.size), j], cdf[np.arange(xs.size), j + 1]
        t = np.where(c1 > c0, (e - c0) / np.where(c1 > c0, c1 - c0, 1.0), 0.0)
        y[s : s + chunk] = edges_y[j] + t * (edges_y[j + 1] - edges_y[j])
    return np.column_stack([x, y])


def interpolated_masses(model, pos, target, start, tol, maxiter=2000):
    """Solve ``A m = target``, ``A_kj = W(|X_k - X_j|)``, by MINRES (Paige & Saunders).

    ``A`` is symmetric, but positive definite only where the kernel's Fourier transform is
    positive at the lattice's wavenumbers: not for the cubic spline at supports of 3
    spacings and more, whose transform changes sign, and where conjugate gradients have
    no footing. MINRES needs symmetry alone and minimises the residual at every iteration.
    The product ``A m`` is the core's depth sum with ``m`` as weights; the particles do not
    move, so the cell list is built once and only the weights change. Returns ``(m,
    iterations, relative residual)``, the residual recomputed from ``m``.
    """
    state = core.State.from_arrays(
        pos, np.zeros_like(pos), np.ones(pos.shape[0]), box=(model.Lx, model.Ly)
    )
    sums = core.make_sums(model=model, state=state)
    out = np.empty(state.n)

    def A(weights):
        return sums.depth_at_particles(out=out, weights=weights).copy()

    norm = float(np.linalg.norm(target))
    if not (math.isfinite(norm) and norm > 0):
        raise InitialStateError(
            f"particles.masses 'interpolate': the initial depth's norm at "
            f"the particles is {norm:g} (a depth so small it underflows, "
            "or overflows); bring the depth to a physical range"
        )
    m = start.copy()
    r1 = target - A(m)
    beta1 = float(np.linalg.norm(r1))
    if beta1 <= tol * norm:
        return m, 0, beta1 / norm
    r2, y = r1, r1
    oldb, beta, dbar, epsln, phibar = 0.0, beta1, 0.0, 0.0, beta1
    cs, sn = -1.0, 0.0
    w, w2 = np.zeros_like(m), np.zeros_like(m)
    for it in range(1, maxiter + 1):
        v = y / beta  # the Lanczos step
        y = A(v)
        if it >= 2:
            y = y - (beta / oldb) * r1
        alfa = float(v @ y)
        y = y - (alfa / beta) * r2
        r1, r2 = r2, y
        oldb, beta = beta, float(np.linalg.norm(y))
        oldeps = epsln  # the previous rotation, then the next one
        delta = cs * dbar + sn * alfa
        gbar = sn * dbar - cs * alfa
        epsln, dbar = sn * beta, -cs * beta
        gamma = max(math.hypot(gbar, beta), np.finfo(float).eps)
        cs, sn = gbar / gamma, beta / gamma
        phi, phibar = cs * phibar, sn * phibar
        w1, w2 = w2, w
        w = (v - oldeps * w1 - delta * w2) / gamma
        m = m + phi * w
        if phibar <= tol * norm or beta == 0.0:  # phibar is the residual's norm
            break
    res = float(np.linalg.norm(target - A(m))) / norm
    if res <= 10.0 * tol:
        return m, it, res
    if res <= ROUNDING_FLOOR:
        reachable = 10.0 ** math.ceil(math.log10(res))
        raise InitialStateError(
            f"particles.interpolate_tolerance={tol:g}: the 'interpolate' mass solve (MINRES) "
            f"stopped at the relative residual {res:.2e} after {it} iterations, the rounding "
            f"floor of float64 arithmetic on {target.size:,} particles, and cannot reach "
            f"{tol:g}; raise particles.interpolate_tolerance to {reachable:g} or more (the "
            "default is 1e-10)"
        )
    raise InitialStateError(
        f"particles.masses 'interpolate': MINRES did not reach the relative residual "
        f"particles.interpolate_tolerance={tol:g} in {it} iterations (reached {res:.2e}): "
        "the kernel matrix is nearly singular on this lattice; use another kernel.support or "
        "masses 'lattice'"
    )


def lattice_mass_solve(model, lattice, nx, ny, pos, target, systems=None):
    """Solve ``A m = target``, ``A_kj = W(X_k - X_j)``, exactly on an unjittered periodic
    lattice (``pos`` as :func:`lattice_points` builds it), in O(N log N).

    The lattice's translations map it onto itself, so ``A`` commutes with them. Split by
    rows into the classes that pure index shifts preserve (one for the square lattice; even
    and odd rows for the hexagonal one, whose rows are offset by half a spacing), each an
    ``nx x (ny / classes)`` periodic grid: every block ``A_pq`` (targets of class ``p``,
    sources of class ``q``) is a circulant, diagonalised by the grid's 2-D FFT, and ``A``
    becomes one ``classes x classes`` system per wave vector. The blocks' entries are the
    depth that a unit mass on the first site of each class gives at every site, by the
    model's own sums (direct or spectral). Returns ``(m, conditioning)``: the smallest
    over the largest ``|eigenvalue|`` of those systems (the lattice sums of ``What``).
    ``systems``: ``(a, conditioning)`` of :func:`lattice_systems` for this lattice and
    model, to solve for several targets at the cost of their FFTs alone."""
    classes = 2 if lattice == "hex" else 1
    a, conditioning = (
        systems if systems is not None else lattice_systems(model, lattice, nx, ny, pos)
    )
    grid = np.asarray(target, dtype=float).reshape(ny, nx)
    h = np.stack([np.fft.fft2(grid[p::classes]) for p in range(classes)], axis=-1)
    if not conditioning > 0.0:
        raise InitialStateError(
            "particles.masses 'interpolate': the kernel matrix is "
            "singular on this lattice (a lattice sum of the kernel's "
            "transform vanishes); use another kernel.support or width, "
            "or masses 'lattice'"
        )
    mhat = np.linalg.solve(a, h[..., None])[..., 0]
    m = np.empty((ny, nx))
    for p in range(classes):
        m[p::classes] = np.real(np.fft.ifft2(mhat[..., p]))
    return m.ravel(), conditioning


def lattice_systems(model, lattice, nx, ny, pos):
    """``(a, conditioning)``: the kernel matrix's systems on the unjittered lattice ``pos``
    and their conditioning, for :func:`lattice_mass_solve`."""
    a = _lattice_systems(model, lattice, nx, ny, pos)
    return a, _conditioning(a)


def _conditioning(a):
    """The smallest over the largest ``|eigenvalue|`` of the lattice's systems ``a``."""
    eig = np.abs(np.linalg.eigvalsh(a))  # each system is Hermitian: A is real, symmetric
    return float(eig.min() / eig.max()) if eig.max() > 0 else 0.0


def _lattice_systems(model, lattice, nx, ny, pos):
    """The ``classes x classes`` systems, one per lattice wave vector, that the kernel
    matrix of the unjittered lattice ``pos`` splits into (:func:`lattice_mass_solve`)."""
    classes = 2 if lattice == "hex" else 1
    rows = ny // classes
    a = np.empty((rows, nx, classes, classes), dtype=complex)
    if model.kernel.periodic:
        offsets = [pos[p * nx] - pos[q * nx] for p in range(classes) for q in range(classes)]
        blocks = _periodic_blocks(model, offsets, nx, rows)
        for i, block in enumerate(blocks):
            a[:, :, i // classes, i % classes] = block
    for q in range(classes if not model.kernel.periodic else 0):
        src = core.State.from_arrays(
            pos[q * nx : q * nx + 1], np.zeros((1, 2)), np.ones(1), box=(model.Lx, model.Ly)
        )
        col = core.make_sums(model=model, state=src).depth_at(pos[:, 0], pos[:, 1])
        col = np.asarray(col, dtype=float).reshape(ny, nx)
        for p in range(classes):
            a[:, :, p, q] = np.fft.fft2(col[p::classes])
    return a


def lattice_conditioning(kernel, lattice, spacing, n=24, **evaluation):
    """The conditioning of the interpolated-mass solve on a perfect lattice of mean spacing
    ``spacing`` (a cell of about ``n x n`` sites): the smallest over the largest lattice
    sum of the kernel's transform. Round-off in the target depth reaches the masses
    amplified by its inverse."""
    model, state, shape = _perfect_lattice(kernel, lattice, spacing, n, **evaluation)
    pos = np.column_stack([state.x, state.y]).astype(float)
    return _conditioning(_lattice_systems(model, lattice, *shape, pos))


def _periodic_blocks(model, offsets, nx, rows):
    """The 2-D FFTs of the circulant blocks of a periodic kernel's matrix on a lattice
    class (``rows x nx`` sites, spacings ``Lx/nx`` and ``Ly/rows``), one per target offset
    from the source in ``offsets``, from the kernel's transform: ``(rows nx / (Lx Ly))
    sum What(kappa) e^{i kappa . offset}`` over the box's wave vectors ``kappa`` that alias
    onto each of the grid's, out to where ``What`` is below 1e-17 of its peak. Exact to
    rounding, where real-space values would carry the spectral sums' tolerance."""
    Lx, Ly = model.Lx, model.Ly
    reach = core.fourier_reach(model.kernel)
    ax = int(math.ceil(reach * Lx / (2.0 * math.pi * nx))) + 1
    ay = int(math.ceil(reach * Ly / (2.0 * math.pi * rows))) + 1
    k1 = np.fft.fftfreq(nx, 1.0 / nx)
    k2 = np.fft.fftfreq(rows, 1.0 / rows)
    out = [np.zeros((rows, nx), dtype=complex) for _ in offsets]
    for i in range(-ax, ax + 1):
        kx = 2.0 * math.pi * (k1 + i * nx) / Lx
        for j in range(-ay, ay + 1):
            ky = 2.0 * math.pi * (k2 + j * rows) / Ly
            w = core.spectral.transform(model.kernel, np.hypot(kx[None, :], ky[:, None]))
            for block, (ox, oy) in zip(out, offsets):
                if ox == 0.0 and oy == 0.0:
                    block += w
                else:  # a separable phase
                    block += w * np.exp(1j * ky * oy)[:, None] * np.exp(1j * kx * ox)[None, :]
    scale = rows * nx / (Lx * Ly)
    return [block * scale for block in out]


class InitialState:
    """What :func:`build_particles` produced: the model, the state and how it was made."""

    def __init__(self, **kw):
        self.__dict__.update(kw)


def build_particles(plan, scenario, depth, velocity):
    """The model and the initial particle state of a :class:`~.plan.RunPlan`.

    Returns an :class:`InitialState` with ``model``, ``state``, ``spacing``, the initial
    depth at the particles ``depth0``, their SPH depth ``sph_depth``, the vorticity ``zeta0``
    and the diagnostics of the mass construction.
    """
    sc = scenario
    p = sc.particles
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    nx, ny = plan.lattice_shape
    pos = lattice_points(plan.lattice, nx, ny, Lx, Ly)
    n = pos.shape[0]
    row = np.arange(n) // nx  # both lattices are built row by row
    if p.jitter:
        rng = np.random.default_rng(sc.seed)
        pos = pos + p.jitter * plan.spacing * rng.uniform(-1.0, 1.0, pos.shape)
    if p.placement == "equal_mass":
        pos = transport_map(pos, depth, Lx, Ly)
    pos[:, 0] = np.mod(pos[:, 0], Lx)
    pos[:, 1] = np.mod(pos[:, 1], Ly)

    h0 = depth(pos[:, 0], pos[:, 1])
    if not np.all(h0 > 0):
        k = int(np.argmin(h0))
        raise InitialStateError(
            f"initial depth must be positive; it is {h0[k]:.3g} at "
            f"(x, y) = ({pos[k, 0]:.4g}, {pos[k, 1]:.4g})"
        )
    model = plan.model(sc)
    total = box_integral(depth, Lx, Ly)
    info = {
        "integral_h0": total,
        "solve_iterations": 0,
        "solve_residual": 0.0,
        "solve_method": "minres",
        "solve_conditioning": None,
    }
    if plan.masses == "lattice":
        m = h0 * (Lx * Ly / n)
    elif plan.masses == "alternating":
        r = float(p.mass_ratio)
        m = h0 * (Lx * Ly / n) * np.where(row % 2 == 0, 2.0 / (1.0 + r), 2.0 * r / (1.0 + r))
    elif plan.masses == "equal":
        m = np.full(n, total / n)
    else:
        start = h0 * (Lx * Ly / n)
        tol = p.interpolate_tolerance
        if not p.jitter and p.placement == "lattice":  # the exact solve, then its residual
            start, info["solve_conditioning"] = lattice_mass_solve(
                model, plan.lattice, nx, ny, pos, h0
            )
            info["solve_method"] = "fft"
            if model.kernel.periodic:
                # the solve used the exact transform; the spectral sums that measure its
                # residual are accurate to their tolerance, and no closer
                tol = max(tol, plan.tolerance)
        m, it, res = interpolated_masses(model, pos, h0, start, tol)
        info.update(solve_iterations=it, solve_residual=res)
        if not np.all(m > 0):
            k = int(np.argmin(m))
            raise InitialStateError(
                f"particles.masses 'interpolate' gives a non-positive mass ({m[k]:.3g} at "
                f"(x, y) = ({pos[k, 0]:.4g}, {pos[k, 1]:.4g})): the depth varies too fast for "
                "this kernel; use masses 'lattice' or a smoother initial depth"
            )
    u0, v0 = velocity(pos[:, 0], pos[:, 1])
    vel = np.column_stack([u0 * np.ones(n), v0 * np.ones(n)])
    if not np.all(np.isfinite(vel)):
        raise InitialStateError("initial velocity is not finite everywhere")
    state = core.State.from_arrays(pos, vel, m, box=(Lx, Ly))
    h_sph = core.make_sums(model=model, state=state).depth_at_particles()
    zeta = (
        velocity.curl(state.x, state.y)
        if hasattr(velocity, "curl")
        else curl(velocity, state.x, state.y, 1e-5 * min(Lx, Ly))
    )
    # the particles again, now with their PV labels (a State is not changed from outside)
    state = core.State.from_arrays(pos, vel, m, pv=(zeta + sc.physics.f0) / h_sph, box=(Lx, Ly))
    if sc.precision != "float64":  # built in float64, rounded once
        state = state.astype(sc.precision, box=(Lx, Ly))
    return InitialState(
        model=model,
        state=state,
        spacing=plan.spacing,
        lattice_shape=plan.lattice_shape,
        depth0=h0,
        sph_depth=h_sph,
        zeta0=zeta,
        **info,
    )


def _perfect_lattice(kernel, lattice, spacing, n=24, evaluation="direct", tolerance=None):
    """A perfect lattice of mean spacing ``spacing`` at rest with depth 1, big enough for
    ``kernel`` (summed as ``evaluation`` says, to ``tolerance``): ``(model, state,
    (nx, ny))``."""
    side = max(n * spacing, 2.5 * kernel.support)
    nx, ny = lattice_shape(lattice, side, side, spacing=spacing)
    Lx, Ly = side, side
    if lattice == "hex":
        Lx, Ly = core.hex_box(nx, ny, side / nx)
    pos = lattice_points(lattice, nx, ny, Lx, Ly)
    area = Lx * Ly / pos.shape[0]
    model = core.Model(
        Lx=Lx, Ly=Ly, kernel=kernel, c0=1.0, evaluation=evaluation, tolerance=tolerance
    )
    state = core.State.from_arrays(
        pos, np.zeros_like(pos), np.full(pos.shape[0], area), box=(Lx, Ly)
    )
    return model, state, (nx, ny)


def lattice_ripple(kernel, lattice, spacing, n=24, samples=512, seed=0, **evaluation):
    """``max |grad h| * spacing / H`` between the sites of a perfect lattice: the depth
    gradient a tracer feels where the fluid is at rest and uniform (0 for an ideal kernel).

    ``kernel`` is the run's kernel (its support in box units); the lattice has mean spacing
    ``spacing``; ``evaluation`` and ``tolerance`` (keywords) as the run's.
    """
    model, state, shape = _perfect_lattice(kernel, lattice, spacing, n, **evaluation)
    rng = np.random.default_rng(seed)
    px, py = rng.uniform(0, model.Lx, samples), rng.uniform(0, model.Ly, samples)
    gx, gy = core.grad_depth_at(px, py, model=model, state=state)
    return float(np.max(np.hypot(gx, gy)) * core.mean_spacing(state.n, model.Lx, model.Ly))


def lattice_depth_ripple(kernel, lattice, spacing, n=24, samples=2000, seed=0, **evaluation):
    """``(ripple, bias)`` of the SPH depth (3.2) of a perfect lattice at uniform depth 1:
    ``(max h - min h) / mean h`` between its sites (at random points; the ripple a depth
    anomaly must stand above) and ``|h(X_k) - 1|`` at its particles (the lattice sum's
    error of the depth itself)."""
    model, state, shape = _perfect_lattice(kernel, lattice, spacing, n, **evaluation)
    rng = np.random.default_rng(seed)
    px, py = rng.uniform(0, model.Lx, samples), rng.uniform(0, model.Ly, samples)
    d = core.depth_at(px, py, model=model, state=state)
    at = core.make_sums(model=model, state=state).depth_at_particles()
    return float(np.ptp(d) / np.mean(d)), float(np.max(np.abs(at - 1.0)))


def initial_fields(scenario, params):
    """``(depth, velocity)`` functions of the scene's initial state: a preset's, or the
    scenario's expressions; then each of ``initial.superpose`` added as an anomaly, and the
    velocity balanced to the total depth if ``initial.balance`` asks. An
    :class:`~.errors.InputError` names a bad parameter."""
    init = scenario.initial
    if init.preset is not None:
        depth, velocity = _preset_fields(
            PRESETS[init.preset], params, scenario, "initial.preset", init.preset, "initial.params"
        )
    else:
        depth, velocity = _expression_fields(init, initial_constants(scenario))
    for i, item in enumerate(init.superpose):
        module = PRESETS[item.preset]
        p = module.Params.model_validate(item.params)
        d, vel = _preset_fields(
            module,
            p,
            scenario,
            f"initial.superpose[{i}].preset",
            item.preset,
            f"initial.superpose[{i}].params",
        )
        depth, velocity = _added(depth, velocity, d, vel, p.H)
    if init.balance is not None:
        with np.errstate(all="ignore"):
            velocity = balance.balanced_velocity(
                depth,
                init.balance,
                scenario.domain.Lx,
                scenario.domain.Ly,
                scenario.physics.c0,
                scenario.physics.f0,
            )
    return depth, velocity


def _preset_fields(module, params, scenario, what, name, params_key):
    try:
        with np.errstate(all="ignore"):
            return module.fields(params, scenario)
    except (ValueError, ArithmeticError, MemoryError) as exc:
        msg = str(exc) if not isinstance(exc, MemoryError) else "it needs more memory than there is"
        msg = msg.replace("initial.params", params_key)
        if params_key not in msg:  # name the parameter most likely at fault
            keys = culprits.name(scenario, (params_key, "physics", "domain"), fallback=params_key)
            msg = f"{what} {name} with {keys}: {msg}"
        raise InputError(msg) from None


def _added(depth, velocity, d, vel, background):
    """The fields plus a preset's anomaly: its depth less its background, its velocity."""

    def total_depth(x, y):
        return depth(x, y) + (d(x, y) - background)

    def total_velocity(x, y):
        (u, v), (du, dv) = velocity(x, y), vel(x, y)
        return u + du, v + dv

    return total_depth, total_velocity


def _expression_fields(init, consts):
    exprs = {}
    for key in ("depth", "u", "v"):
        text = getattr(init, key)
        if text is None:
            text = "0"
        try:
            exprs[key] = expressions.Expression(str(text), consts)
        except expressions.ExpressionError as exc:
            raise InputError(f"initial.{key}: {exc}") from None

    def checked(key, x, y):
        try:
            return exprs[key](x, y)
        except expressions.ExpressionError as exc:
            raise InputError(f"initial.{key}: {exc}") from None

    return (
        lambda x, y: checked("depth", x, y),
        lambda x, y: (checked("u", x, y), checked("v", x, y)),
    )
