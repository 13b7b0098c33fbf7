# sphswe scenario: preset gaussian_bump — Gaussian bump of depth at rest (gravity waves; geostrophic adjustment if f0 != 0)
# Run it with: sphswe run <this file> -o RUN
# A title for the run (written to the files).
name: ''
# The periodic box.
domain:
  # Side of the box along x (length unit).
  Lx: 1.0
  # Side of the box along y (length unit).
  Ly: 1.0
  # Length unit written to the files: one UDUNITS symbol or name convertible to metres (m, km, ft), or '1' for a dimensionless model.
  length_unit: m
  # Time unit written to the files: one UDUNITS symbol or name convertible to seconds (s, min, hours, day), or '1' for a dimensionless model (the time coordinate then has no reference date).
  time_unit: s
# Physical constants.
physics:
  # Gravity-like constant: wave speed is sqrt(c0 H).
  c0: 1.0
  # Coriolis parameter; 0 means not rotating (no rotation code runs).
  f0: 0.0
# Particles.
particles:
  # Lattice the particles start on (hex avoids the square lattice's shear instability).
  lattice: hex
  # Approximate number of particles (the lattice is fitted to the box); null if spacing is given.
  count: 4096
  # Mean spacing sqrt(area/N) instead of a count; null if count is given.
  spacing: null
  # Seeded random displacement of each particle, as a fraction of the mean spacing.
  jitter: 0.0
  # 'lattice': uniform lattice; 'equal_mass': lattice mapped so that the particle density follows the initial depth (transport map).
  placement: lattice
  # 'auto': 'interpolate' on an unjittered lattice (the accurate choice, measured), 'lattice' on a jittered one, 'equal' with placement 'equal_mass'; 'lattice': m = h0(X) times the area per particle; 'equal': all equal, total mass = integral of h0; 'interpolate': solve sum_j m_j W_kj = h0(X_k) by MINRES (the matrix may be indefinite); 'alternating': the lattice masses times a factor that alternates from row to row, in the ratio mass_ratio (the kernel averages it out: the depth stays h0, the masses are unequal).
  masses: auto
  # 'alternating' only: ratio of the masses of odd and even lattice rows.
  mass_ratio: 4.0
  # Relative residual at which the 'interpolate' solve stops.
  interpolate_tolerance: 1.0e-10
# Smoothing kernel.
kernel:
  # Kernel: wendland_c2, wendland_c4, cubic_spline, gaussian, imq, periodic_gaussian, periodic_imq (default periodic_gaussian, of order 8).
  type: periodic_gaussian
  # Support (cut-off for gaussian and imq) in mean spacings; below half the shorter box side. Default per kernel: wendland_c2 2.5, wendland_c4 5, cubic_spline 2.4, gaussian 6, imq 5, periodic_gaussian 6, periodic_imq 5.
  support: null
  # gaussian and periodic_gaussian only: width l of exp(-(r/l)^2) in mean spacings. Default: support/4 for gaussian (a cut at four widths); for periodic_gaussian the measured width of its order (order 4: 2, order 6: 2.5, order 8: 3.5, order 2: support/4).
  width: null
  # gaussian and periodic_gaussian only: the order of the kernel's smoothing bias, 1 - What(k) = O((k l)^order): 2 (the Gaussian), 4, 6 or 8 (the Gaussian times a Laguerre polynomial, What = exp(-a) sum_{n<order/2} a^n/n!, a = (k l)^2/4: positive, with negative lobes in r; docs/model.md §9). Default: gaussian 2, periodic_gaussian 8.
  order: null
  # imq and periodic_imq only: length R of ((r/R)^2 + c^2)^(-1/2) in mean spacings (default support/2.5).
  R: null
  # imq and periodic_imq only: the dimensionless c.
  c: 1.0
  # How the sums are evaluated: 'direct' over the neighbours in cells, or 'spectral', the kernel's Fourier series on the periodic box by non-uniform FFTs (docs/spectral.md). Default: spectral for periodic_gaussian and periodic_imq (which have no other), direct for the rest.
  evaluation: null
  # spectral only: the accuracy target of the sums (depth within tolerance * mean depth, acceleration within tolerance * c0 * mean depth * max_k k What(k)), from 1e-14 to 1e-2 (default 1e-08); the Fourier modes and the NUFFT tolerance follow from it.
  tolerance: null
  # Refuse a support that holds fewer neighbours than this (pi support^2 - 1).
  min_neighbours: 6.0
# Momentum equation of the paper: '3.6' conserves E and Kelvin circulation, '3.7' conserves H.
momentum: '3.6'
# Arithmetic and storage of the particles and their sums: 'float64', or 'float32' (faster, less accurate: see docs/performance.md). Diagnostics, grids and loops are summed in float64 either way.
precision: float64
# Initial state.
initial:
  # Named numbers that every expression and every preset parameter may use, e.g. {A: 0.1, R: 0.08 * Lx}; each may use the ones before it and Lx, Ly, c0, f0, pi, e.
  constants: {}
  # Named initial state (sphswe presets); null when depth/u/v expressions are given.
  preset: gaussian_bump
  # Parameters of the preset (see the preset tables below); a number may be an expression of initial.constants, such as '-A'.
  params:
    # Background depth.
    H: 1.0
    # Height of the bump (H + amplitude at the centre; must keep the depth positive).
    amplitude: 0.1
    # Standard deviation of the bump, as a fraction of the shorter box side.
    width: 0.1
    # Centre x, as a fraction of Lx.
    x0: 0.5
    # Centre y, as a fraction of Ly.
    y0: 0.5
  # Expression for h0(x, y); names x, y, Lx, Ly, c0, f0, pi, e, initial.constants and numpy functions.
  depth: null
  # Expression for the initial u(x, y).
  u: null
  # Expression for the initial v(x, y).
  v: null
  # Presets added to the state above as anomalies: each adds its depth minus its background params.H, and its velocity. Their scenario defaults are not applied (only initial.preset's are).
  # e.g. superpose: [{preset: balanced_vortex, params: {amplitude: 0.05, x0: 0.3}}]
  superpose: []
  # Derive u and v from the total depth, spectrally on the periodic box, replacing every other velocity: 'geostrophic' (f0 u = -c0 dh/dy, f0 v = c0 dh/dx) or 'gradient_wind' (the nonlinear balance f0 lap(psi) + 2 (psi_xx psi_yy - psi_xy^2) = c0 lap(h), exact gradient-wind balance for a round vortex); needs physics.f0 != 0; null: the velocities as given.
  balance: null
# An accuracy to reach instead of settings.
accuracy:
  # The depth anomaly's relative L2 error wanted at the end: the plan then chooses the particle count, the kernel, the composition and its step, the precision, and for a flow that mixes its particles within the run a remesh cadence (keys --set gives, and those the file sets to other than their defaults, stay fixed) for the cheapest predicted run that reaches it; null to run the settings as given.
  target_error: null
  # target_error only: the most memory a chosen run may take, in GiB (default: the machine's physical memory).
  max_memory_gib: null
  # Written by sphswe: what target_error chose (the settings, their predicted error and cost, the runner-up). Leave it unset.
  choice: null
# Time stepping.
time:
  # Composition: verlet, verlet_aba, yoshida4, blanes_moan4, blanes_moan4_nystrom, rk4 (default blanes_moan4: order 4, time-converged at the default step where Verlet's error is 30 times the kernel's; docs/model.md §3).
  scheme: blanes_moan4
  # Time step; null to derive it from cfl.
  dt: null
  # dt = cfl * support / (sqrt(c0 max h) + max|U|) when dt is null.
  cfl: 0.25
  # Number of steps; null if t_end given (giving t_end in a layer clears the steps of the layers below).
  steps: 400
  # End time (steps = ceil(t_end/dt); the step is never shortened); null if steps given (giving steps clears it likewise).
  t_end: null
# Output files.
output:
  # Write trajectories.nc (CF trajectory file of the particles).
  trajectories: true
  # Write grid.nc (SPH-interpolated fields on a regular grid).
  grid: true
  # [nx, ny] of the grid; default about one point per two particles.
  grid_size: null
  # Per-particle fields in trajectories.nc: x, y, u, v, depth (mass and pv are always written).
  particle_fields:
  - x
  - y
  - u
  - v
  - depth
  # Fields in grid.nc: depth, depth_sph, u, v, vorticity, hq.
  grid_fields:
  - depth
  - depth_sph
  - u
  - v
  - vorticity
  - hq
  # Output cadence in steps (giving every_time in a layer clears it in the layers below).
  every_steps: 50
  # Output cadence in model time (giving every_steps clears it likewise): under time.cfl the step is shortened to divide it (the plan says by how much); with time.dt it must be a whole number of steps.
  every_time: null
  # Storage precision of output fields. float32 halves the files, but its 24 bits round a depth of order H to 6e-8 H, which is 1e-5 of a 1 % anomaly: more than the default kernel's error at 65,536 particles.
  dtype: float64
  # 'plain': the time coordinate is model time in domain.time_unit, numbers that xarray leaves as they are (ds.sel(time=3.7) works). 'calendar': a CF time counted from 2000-01-01 00:00:00, which CF tools and xarray decode to dates (the CF checker's name rule for a 'time' coordinate is then met; see docs/running.md, 'Time').
  time_coordinate: plain
  # 'zlib': when the run completes, rewrite its files as netCDF-4, deflated with shuffle and chunked per frame (a run is written as netCDF-3, which a crash cannot corrupt; a stopped run stays so). docs/running.md has the sizes.
  compress: none
# Diagnostics.
diagnostics:
  # Diagnostic cadence in steps.
  every_steps: 10
  # Generalised enstrophies Q_f = sum m f(q) for f(q) = q and q^2 (exactly conserved; a check).
  enstrophy: true
  # The paper's quality measures: rms of U_k - u(X_k) relative to rms U, and rms of hq - (curl u + f0) on the grid relative to rms curl u (each costs an SPH sum per diagnostic). For a run without a reference they are the only measure of its accuracy: they grow when particle noise enters the flow.
  quality: true
  # When u_U_rms_rel or hq_rms_rel has grown by more than this over its initial value (the kernel's interpolation error of the initial state), a warning names the step and time on stderr, the run ends 'complete_with_warnings' and analyze reports when (null: no check). The default 0.01 is 100 times what the default kernel keeps on the demo's vortex after 30 inertial times and a fiftieth of what the noisy runs of a narrow kernel reach (docs/model.md §10).
  quality_tolerance: 0.01
  # Stop the run (exit 3) when the relative change of the conserved energy (E for 3.6, H for 3.7) exceeds this.
  energy_tolerance: 0.05
# Checkpoints for resuming a run.
checkpoint:
  # Checkpoint cadence in steps (null: by wall-clock time only).
  every_steps: null
  # Checkpoint cadence in wall-clock minutes (null: by steps only). A run also checkpoints when it ends or is stopped.
  every_minutes: 30.0
  # How many of the latest checkpoints to keep.
  keep: 2
# Noise control by remeshing (off by default).
remesh:
  # Model time between remeshes (rounded to the nearest whole number of steps); null with every_steps null: never.
  every_time: null
  # Steps between remeshes, instead of every_time.
  every_steps: null
  # The new masses: 'lattice' (the depth at the site times the site's area, which smooths the depth once more by the kernel), 'corrected' (that, and the velocities, improved by one Richardson step towards the interpolation: the second smoothing's bias squared, and round-off amplified at most twofold), 'interpolate' (the masses whose SPH depth equals the depth at every site, solved exactly on the lattice), or 'auto' (interpolate where the kernel matrix is well conditioned, as for particles.masses, else corrected). The total mass and momentum are kept exactly.
  masses: auto
# Circulation loops (a scene without loops pays nothing for them).
# e.g. loops: [{kind: particles, shape: circle, radius: 0.2}]
loops: []
# Seed of every random choice (jitter, random presets, perturbations).
seed: 0
