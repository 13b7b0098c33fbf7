# The demo (make demo): a vortex in exact gradient-wind balance on the f-plane, a steady
# state of the continuous equations, so its exact solution is the initial state and
# `sphswe analyze --reference analytic` measures the solution error; a tracer loop around
# it follows Kelvin's circulation. Everything else is sphswe's default.
# The vortex is that of the accuracy experiments (experiments/tradeoff/vortex.yaml): a 1%
# low, Rossby number 0.1, a box of six deformation radii, run for thirty inertial times
# (t = 30/f0), long enough for particle noise to rot a narrow kernel's flow
# (docs/accuracy.md, "The long horizon"): with the defaults it keeps its vorticity to 5e-5.
name: demo, a balanced vortex with a circulation loop
physics:
  f0: 6.0
particles:
  count: 16384
initial:
  preset: balanced_vortex
  params:
    amplitude: -0.01
    radius: 0.10540925533894598
    balance: gradient_wind
time:
  steps: null
  t_end: 5.0
diagnostics:
  quality: true
loops:
  - kind: tracer
    name: ring
    radius: 0.15
