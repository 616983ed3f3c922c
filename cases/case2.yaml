# Case 2 of the paper (Section 5.3): input saturation tau in [-8, 8] Nm on every joint, no noise, no
# uncertainty.  The paper evaluates the approach phase (t in [0, 3] s) with LTASMC with and without the
# auxiliary dynamic model (controllers ltasmc and ltasmc-noadm).
case: case2
controller: ltasmc
seed: 0
saturation:
  enabled: true
  tau_max_Nm: [8.0, 8.0, 8.0, 8.0, 8.0, 8.0]
  tau_min_Nm: [-8.0, -8.0, -8.0, -8.0, -8.0, -8.0]
simulation:
  duration_s: 20.0
