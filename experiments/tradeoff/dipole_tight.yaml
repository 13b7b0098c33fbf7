# The hard dipole: Gaussians exp(-r^2 / R^2) of R = 0.08, 0.2 apart (Rossby number about
# 0.35): its strain pulls the particles apart fastest. Otherwise as dipole.yaml.
name: tight balanced dipole
physics:
  c0: 1.0
  f0: 6.0
particles:
  count: 16384
initial:
  depth: "1 + 0.02*exp(-((x-0.4)**2 + (y-0.5)**2)/0.08**2) - 0.02*exp(-((x-0.6)**2 + (y-0.5)**2)/0.08**2)"
  u: "-(c0/f0)*0.02*(-2*(y-0.5)/0.08**2)*(exp(-((x-0.4)**2 + (y-0.5)**2)/0.08**2) - exp(-((x-0.6)**2 + (y-0.5)**2)/0.08**2))"
  v: "(c0/f0)*0.02*(-2/0.08**2)*((x-0.4)*exp(-((x-0.4)**2 + (y-0.5)**2)/0.08**2) - (x-0.6)*exp(-((x-0.6)**2 + (y-0.5)**2)/0.08**2))"
time:
  steps: null
  t_end: 4.0
