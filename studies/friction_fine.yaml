# Study 3a: where friction breaks force regulation. Coulomb friction of the tool on the surface, mu from 0 to 0.3
# (and 0.5, the remedies study's largest, whose paper-law runs are these)
# (fine near the boundary the tip-compliance loop predicts, docs/modelling.md "Friction: why the paper's controller
# loses the force"), the paper's controllers, Case 1. 20 s runs: the circle (12.6 s a turn) starts at 3 s, so the
# steady window [5, 20] s covers more than one full turn. The paper's law (control.friction_compensation: none).
case: 1
controllers: [ltasmc, asmc, pvfc]
duration_s: 20.0
seeds: 1
grid:
  surface.friction: [0.0, 0.005, 0.01, 0.02, 0.03, 0.05, 0.1, 0.2, 0.3, 0.5]
