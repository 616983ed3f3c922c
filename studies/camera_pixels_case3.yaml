# Real pixels against the analytic camera, Case 3 (the rendered camera's noise is its detector's own error; the
# analytic camera keeps Case 3's 0.025 px), LTASMC and PVFC, one seed, at 30 Hz: rendering at 1 kHz (Case 1's
# spec) costs about 10 min per run, and Case 3 adds nothing to what it shows there.
case: 3
controllers: [ltasmc, pvfc]
duration_s: 6.0
seeds: 1
grid:
  camera.mode: [analytic, rendered]
  camera.sample_period_s: [0.0333333]
