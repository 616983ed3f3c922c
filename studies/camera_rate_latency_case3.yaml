# Study 1 (Case 3: saturation, inertia error, noise, disturbance): camera rate x latency, 2 seeds
# (3 would add 8 min to `make studies`; its budget is about an hour on 2 cores).
case: 3
controllers: [ltasmc, asmc, pvfc]
duration_s: 10.0
seeds: 2
grid:
  camera.sample_period_s: [0.001, 0.004, 0.0166667, 0.0333333]
  camera.latency_s: [0.0, 0.010, 0.033, 0.066]
