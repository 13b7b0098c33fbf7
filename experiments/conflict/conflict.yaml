# The paper's conflict (Frank & Reich 2001, section 4): (3.6) keeps Kelvin's circulation,
# (3.7) keeps the symplectic form; with equal masses they coincide. run.sh runs this flow with
# momentum 3.6 and 3.7, with unequal masses (lattice placement, masses = h0 * area: ratio 4)
# and with equal masses (particles placed by a transport map so that their density follows
# h0), then analyses the four runs into one table.
name: circulation conflict
physics:
  c0: 1.0
  f0: 0.0
particles:
  count: 4096
  placement: lattice
  masses: lattice
kernel:
  type: gaussian
  support: 4.0
momentum: '3.6'
initial:
  preset: null
  depth: 2.5 + 1.5*sin(2*pi*x/Lx)*cos(2*pi*y/Ly)
  u: 0.05*(sin(2*pi*y/Ly) + 0.5*cos(2*pi*x/Lx))
  v: 0.05*(cos(2*pi*x/Lx) + 0.3*sin(4*pi*y/Ly))
time:
  dt: 0.001
  cfl: null
  steps: 1000
output:
  every_steps: 100
diagnostics:
  every_steps: 10
loops:
  - kind: particles
    name: ring
    shape: circle
    radius: 0.25
