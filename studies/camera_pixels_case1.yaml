# Real pixels against the analytic camera at the same frame rate (30 Hz and 1 kHz), LTASMC and PVFC, Case 1.
# 1 kHz rendering draws 1000 frames per simulated second (tens of ms each): the slow part of `make studies`,
# hence 6 s runs (the steady window is [5, 6] s).
case: 1
controllers: [ltasmc, pvfc]
duration_s: 6.0
seeds: 1
grid:
  camera.mode: [analytic, rendered]
  camera.sample_period_s: [0.0333333, 0.001]
