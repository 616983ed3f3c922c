# Case 3 of the paper (Section 5.3): saturation tau in [-12, 12] Nm, the controllers' inertia model
# M_hat = M + 0.05 diag(M) (eq. 54), white Gaussian noise on the image features and the force feedback
# (sigma = 10^(-32/20) = 0.025 px and 0.025 N, docs/modelling.md, 'Noise levels') and a 1 % random torque disturbance
# tau_d = 0.01 |tau| N(0, 1) per joint per tick.  All draws come from `seed`.
case: case3
controller: ltasmc
seed: 0
saturation:
  enabled: true
  tau_max_Nm: [12.0, 12.0, 12.0, 12.0, 12.0, 12.0]
  tau_min_Nm: [-12.0, -12.0, -12.0, -12.0, -12.0, -12.0]
  disturbance_fraction: 0.01
control:
  inertia_uncertainty: 0.05
camera:
  pixel_noise_std_px: 0.025118864315095794
force_sensor:
  noise_std_N: 0.025118864315095794
simulation:
  duration_s: 20.0
