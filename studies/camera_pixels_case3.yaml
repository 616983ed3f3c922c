# Real pixels against the analytic camera, Case 3 (the rendered camera's noise is its detector's own error; the
# analytic camera keeps Case 3's 0.025 px), LTASMC and PVFC, one seed.
case: 3
controllers: [ltasmc, pvfc]
duration_s: 6.0
seeds: 1
grid:
  camera.mode: [analytic, rendered]
  camera.sample_period_s: [0.0333333, 0.001]
