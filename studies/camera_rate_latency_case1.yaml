# Study 1 (Case 1): how slow and how late may the camera be? Camera rate 1000, 250, 60, 30 Hz x latency
# 0, 10, 33, 66 ms, the three controllers. Case 1 has no random draw: one seed is the whole story.
case: 1
controllers: [ltasmc, asmc, pvfc]
duration_s: 10.0
seeds: 1
grid:
  camera.sample_period_s: [0.001, 0.004, 0.0166667, 0.0333333]
  camera.latency_s: [0.0, 0.010, 0.033, 0.066]
