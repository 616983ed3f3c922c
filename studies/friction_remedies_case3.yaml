# Study 3c: friction and its remedies with Case 3's noise, disturbance, inertia error and +-12 Nm saturation:
# mu = 0, 0.1, 0.3, 0.5 x the paper's law (none) and each remedy, the paper's controllers, one seed (run in the
# order the grid lists: the headline mu = 0.5 and the remedies first). 18 s runs: the steady window [5, 18] s
# covers more than a full turn of the circle.
case: 3
controllers: [ltasmc, asmc, pvfc]
duration_s: 18.0
seeds: 1
grid:
  surface.friction: [0.5, 0.1, 0.3, 0.0]
  control.friction_compensation: [measured_wrench, observer, none]
