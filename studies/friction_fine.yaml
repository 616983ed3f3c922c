# Study 3a: where friction breaks force regulation. Coulomb friction of the tool on the surface, mu from 0 to 0.3,
# finer near the boundary the friction loop predicts (docs/modelling.md, "Friction"), and 0.5 (the remedies
# study's largest mu, whose paper-law runs these are); the paper's controllers, Case 1, the paper's law
# (control.friction_compensation: none). 18 s runs: the circle (12.6 s a turn) starts at 3 s, so the steady
# window [5, 18] s covers more than one full turn. Run in the order listed: the predicted boundary first.
case: 1
controllers: [ltasmc, asmc, pvfc]
duration_s: 18.0
seeds: 1
grid:
  surface.friction: [0.1, 0.05, 0.2, 0.15, 0.02, 0.3, 0.5, 0.0, 0.005]
