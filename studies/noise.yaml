# Study 5: pixel and force noise x0, x1, x4, x16 the paper's (sigma = 10^(-32/20) = 0.0251 px and N, Case 3),
# on Case 1 otherwise; 5 seeds.
case: 1
controllers: [ltasmc, asmc, pvfc]
duration_s: 10.0
seeds: 5
zip:
  camera.pixel_noise_std_px: [0.0, 0.025118864315095794, 0.10047545726038318, 0.4019018290415327]
  force_sensor.noise_std_N: [0.0, 0.025118864315095794, 0.10047545726038318, 0.4019018290415327]
