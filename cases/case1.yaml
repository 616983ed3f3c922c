# Case 1 of the paper (Section 5.3): no uncertainty, no disturbance, no input saturation.
# Everything not set here is the paper's default (drake_vsadmit/config/).
case: case1
controller: ltasmc
seed: 0
saturation:
  enabled: false
camera:
  pixel_noise_std_px: 0.0
force_sensor:
  noise_std_N: 0.0
simulation:
  duration_s: 20.0
