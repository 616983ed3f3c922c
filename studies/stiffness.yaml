# Study 2: the surface 10x softer or stiffer than the model. The admittance keeps the paper's tuning for
# K_e = 1e4 N/m (admittance.model_stiffness_N_per_m stays at 1e4: K_a = 1e4 / rho).
case: 1
controllers: [ltasmc, asmc, pvfc]
duration_s: 10.0
seeds: 1
grid:
  surface.stiffness_N_per_m: [1.0e3, 1.0e4, 1.0e5]
