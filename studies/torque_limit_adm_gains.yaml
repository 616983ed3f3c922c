# Study 4b: why the ADM fails at +-6 Nm.  The ADM adds a PD on the saturation error (eqs. 27-28); with
# h1 + h2 = lambda + phi and h1 h2 = lambda phi (h1 = 5, h2 = 10 under the paper's lambda = 5, phi = 10) its terms
# cancel (docs/modelling.md, "Auxiliary dynamic model"), so at +-6 Nm this run must converge as the run without the
# ADM does.  The paper's h1 = 13, h2 = 50 is torque_limit.yaml's.
case: 2
controllers: [ltasmc]
duration_s: 10.0
seeds: 1
set:
  saturation.enabled: true
  saturation.tau_max_Nm: [6, 6, 6, 6, 6, 6]
  saturation.tau_min_Nm: [-6, -6, -6, -6, -6, -6]
grid:
  auxiliary_dynamics.h1: [[5, 5, 5, 5, 5, 5, 5, 5]]
  auxiliary_dynamics.h2: [[10, 10, 10, 10, 10, 10, 10, 10]]
