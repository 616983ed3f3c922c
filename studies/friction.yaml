# Study 3: Coulomb friction of the tool on the surface while it polishes the circle (from t = 3 s).
case: 1
controllers: [ltasmc, asmc, pvfc]
duration_s: 10.0
seeds: 1
grid:
  surface.friction: [0.0, 0.1, 0.3, 0.5]
