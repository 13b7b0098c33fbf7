# A vortex dipole in gradient-wind balance: two Gaussian vortices of opposite sign,
# added to a rest state of depth 1, their velocity derived from the total depth.
name: dipole
physics: {c0: 1.0, f0: 6.0}
initial:
  constants: {A: 0.03, d: 0.12}
  superpose:
    - {preset: balanced_vortex, params: {amplitude: -A, x0: 0.5 - d}}
    - {preset: balanced_vortex, params: {amplitude: A, x0: 0.5 + d}}
  balance: gradient_wind
time: {t_end: 2.0}
output: {every_time: 0.5}
loops:
  - {name: cyclone, kind: tracer, shape: circle, center: [0.38, 0.5], radius: 0.08}
