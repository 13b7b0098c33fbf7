# The balanced vortex of the accuracy experiments: a geostrophically balanced Gaussian low
# with a depth anomaly of 1% of the mean depth, Rossby number zeta_max / f0 = 0.1, in a box
# of six deformation radii (sqrt(c0 H) / f0 = 1/6), run for ten inertial periods / 2 pi
# (t = 10 / f0). Only the domain, the physics, the particle count and the initial fields
# are set: everything else is sphswe's default.
name: balanced vortex, Ro 0.1
domain:
  Lx: 1.0
  Ly: 1.0
physics:
  c0: 1.0
  f0: 6.0
particles:
  count: 16384
initial:
  preset: balanced_vortex
  params:
    H: 1.0
    amplitude: -0.01
    radius: 0.10540925533894598
    balance: geostrophic
time:
  steps: null
  t_end: 1.6666666666666667
