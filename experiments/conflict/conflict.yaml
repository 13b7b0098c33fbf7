# The paper's conflict (Frank & Reich 2001, section 4): (3.6) keeps Kelvin's circulation,
# (3.7) keeps the symplectic form; with equal masses they coincide. run.sh runs this flow with
# momentum 3.6 and 3.7, with unequal masses (lattice rows alternate between masses in the
# ratio 4, a pattern the kernel averages out, so the depth and the flow are the same) and with
# equal masses, then analyses the four runs into one table.
#
# The kernel is wide (Wendland C4, support 7 spacings) because a particle loop is only as fine
# as the particles: the lattice's spurious shear elasticity makes a chain's circulation
# oscillate at the lattice's transverse frequency, which narrow kernels make large.
name: circulation conflict
physics:
  c0: 1.0
  f0: 0.0
particles:
  count: 2304
  placement: lattice
  masses: alternating
  mass_ratio: 4.0
kernel:
  type: wendland_c4
  support: 7.0
momentum: '3.6'
initial:
  preset: null
  depth: '2.5'
  u: 0.05*(sin(2*pi*y/Ly) + 0.5*cos(2*pi*x/Lx))
  v: 0.05*(cos(2*pi*x/Lx) + 0.3*sin(4*pi*y/Ly))
time:
  dt: 0.004
  cfl: null
  steps: 100
output:
  every_steps: 20
diagnostics:
  every_steps: 5
loops:
  - kind: particles
    name: ring
    shape: circle
    radius: 0.25
