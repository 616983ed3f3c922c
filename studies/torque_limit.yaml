# Study 4: what the auxiliary dynamic model buys at each torque limit: +-6, 8, 10, 12 Nm and none, LTASMC with
# and without the ADM, Case 2's setting otherwise (no noise, exact model).
case: 2
controllers: [ltasmc, ltasmc-noadm]
duration_s: 10.0
seeds: 1
zip:
  saturation.enabled: [true, true, true, true, false]
  saturation.tau_max_Nm: [[6, 6, 6, 6, 6, 6], [8, 8, 8, 8, 8, 8], [10, 10, 10, 10, 10, 10], [12, 12, 12, 12, 12, 12], [12, 12, 12, 12, 12, 12]]
  saturation.tau_min_Nm: [[-6, -6, -6, -6, -6, -6], [-8, -8, -8, -8, -8, -8], [-10, -10, -10, -10, -10, -10], [-12, -12, -12, -12, -12, -12], [-12, -12, -12, -12, -12, -12]]
