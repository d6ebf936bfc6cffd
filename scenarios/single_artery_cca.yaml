# The common carotid artery of Boileau et al. (2015), benchmark 2: one artery, measured inflow,
# three-element Windkessel outlet. Parameters as in openBF's models/boileau2015/cca/cca.yaml.
name: common carotid artery (Boileau et al. 2015, benchmark 2)
description: >
  Single elastic artery driven by the measured carotid inflow, RCR outlet, run to a periodic
  state. Waveforms at x = 0, L/4, L/2, 3L/4, L are written for the last cycle.
blood:
  rho: 1060 kg/m^3
  mu: 4 mPa*s
  profile_order: 2          # gamma_profile of openBF: K_f = 2 (2 + 2) pi mu / rho
vessels:
  - name: common_carotid_artery
    law: artery
    length: 126 mm
    radius: 2.6485 mm
    E: 700 kPa
    h0: 0.24 mm
    dx: 1 mm
inlet:
  type: flow
  flow:
    table: data/cca_inlet.dat   # t [s], Q [m^3/s], one period of 1.1 s
    unit: m^3/s
outlet:
  type: rcr
  R_p: 2.4875e8 Pa*s/m^3
  R_d: 1.8697e9 Pa*s/m^3
  C: 1.7529e-10 m^3/Pa
  P_out: 0 Pa
numerics:
  order: 2
  limiter: mc
probes:
  - name: mid
    x: 63 mm
run:
  periodic:
    tolerance: 1e-3           # max |P_k - P_(k-1)| / pulse pressure
    max_cycles: 30
  sample_interval: 1 ms
