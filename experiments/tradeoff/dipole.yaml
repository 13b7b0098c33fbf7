# A geostrophically balanced dipole: a high and a low of 2 % of the mean depth, Gaussians
# exp(-r^2 / (2 R^2)) of radius R = 0.08, 0.3 apart in the unit box on the f-plane (f0 = 6,
# c0 = H = 1: deformation radius 1/6; Rossby number about 0.2), run to t = 4 (24/f0). The
# velocity is the geostrophic one, (u, v) = (c0/f0) (-h_y, h_x). The long-horizon case of
# `make tradeoff` (experiments/tradeoff/longhorizon.sh).
name: balanced dipole
physics:
  c0: 1.0
  f0: 6.0
particles:
  count: 16384
initial:
  depth: "1 + 0.02*exp(-((x-0.35)**2 + (y-0.5)**2)/(2*0.08**2)) - 0.02*exp(-((x-0.65)**2 + (y-0.5)**2)/(2*0.08**2))"
  u: "-(c0/f0)*0.02*(-2*(y-0.5)/(2*0.08**2))*(exp(-((x-0.35)**2 + (y-0.5)**2)/(2*0.08**2)) - exp(-((x-0.65)**2 + (y-0.5)**2)/(2*0.08**2)))"
  v: "(c0/f0)*0.02*(-2/(2*0.08**2))*((x-0.35)*exp(-((x-0.35)**2 + (y-0.5)**2)/(2*0.08**2)) - (x-0.65)*exp(-((x-0.65)**2 + (y-0.5)**2)/(2*0.08**2)))"
time:
  steps: null
  t_end: 4.0
