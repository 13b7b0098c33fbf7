# A geostrophically balanced double shear layer on the f-plane (f0 = 6, c0 = H = 1): jets
# of U = 0.1 with layers of thickness 0.05 (Rossby number U / (f0 d) = 0.33), seeded by 5 %
# of U in the first four x-modes, run to t = 8 (48/f0), through the layers' roll-up. The
# long-horizon shear case of `make tradeoff` (experiments/tradeoff/remesh.sh), against the
# pseudo-spectral solver.
name: double shear layer
physics:
  c0: 1.0
  f0: 6.0
particles:
  count: 16384
initial:
  preset: shear_layer
  params:
    U: 0.1
    thickness: 0.05
    perturbation: 0.05
time:
  steps: null
  t_end: 8.0
