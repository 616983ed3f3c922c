# Case 1 with the paper's literal vision-admittance parameters (docs/modelling.md, 'Stiffness ratio ρ'): the admittance is the
# environment itself, K_a = K_e (rho = 1), D_a = D_e = 0.57 N s/m, B_a = B_e = 0.001 kg.
case: case1_literal
controller: ltasmc
seed: 0
admittance:
  rho: 1.0
  damping_N_s_per_m: 0.57
  inertia_kg: 0.001
simulation:
  duration_s: 20.0
