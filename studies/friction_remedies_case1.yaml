# Study 3b: the remedies for friction (control.friction_compensation, our extension; docs/modelling.md) at
# mu = 0, 0.1, 0.3, 0.5, the paper's controllers, Case 1. The paper's law (none) at these mu is in
# friction_fine.yaml. 18 s runs: the steady window [5, 18] s covers more than a full turn of the circle.
case: 1
controllers: [ltasmc, asmc, pvfc]
duration_s: 18.0
seeds: 1
grid:
  surface.friction: [0.5, 0.1, 0.3, 0.0]
  control.friction_compensation: [measured_wrench, observer]
