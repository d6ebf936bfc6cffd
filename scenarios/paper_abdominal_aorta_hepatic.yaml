# Algorithm 2's geometry (Wu et al., section "Algorithm on liver parameters", Table
# tab:alg_input_liver): abdominal aorta A bifurcating into the hepatic artery (HA) and abdominal
# aorta B. Lengths 5 cm, P0 = 1e5 dyn/cm^2, rho = 1.06 g/cm^3, mu = 0.04 P, K_f = 22 pi mu/rho
# and the HA terminal capacitance C = 4e-5 cm^5/dyn are the paper's. Abdominal aorta B has half
# the area of A (paper) and an absorbing end (paper). The HA area uses the brachial artery as
# proxy (ERRATA item 14: we take a brachial diameter of 4.4 mm). Diameters, flows and wave speeds
# are healthy-adult values (docs/scenario-format.md lists the sources).
name: abdominal aorta A -> hepatic artery + abdominal aorta B (paper, Algorithm 2 geometry)
blood:
  rho: 1.06 g/cm^3
  mu: 0.04 P
  profile_order: 9
vessels:
  - {name: abdominal_aorta_A, from: o, to: bifurcation, length: 5 cm, radius: 8.5 mm,
     beta: 3.5e6 Pa/m, P0: 1e5 dyn/cm^2, dx: 1 mm}
  - {name: hepatic_artery, from: bifurcation, to: i, length: 5 cm, radius: 2.2 mm,
     beta: 2.66e7 Pa/m, P0: 1e5 dyn/cm^2, dx: 1 mm}
  - {name: abdominal_aorta_B, from: bifurcation, to: t, length: 5 cm, A0: 1.135 cm^2,
     beta: 4.95e6 Pa/m, P0: 1e5 dyn/cm^2, dx: 1 mm}
nodes:
  o:
    type: velocity
    velocity: {paper_cycle: {period: 0.8 s, peak: 80 cm/s, lowest: -15 cm/s}}
  i: {type: rcr, R_p: 2.06e8 Pa*s/m^3, R_d: 1.85e9 Pa*s/m^3, C: 4e-5 cm^5/dyn}
  t: {type: nonreflecting}
numerics: {order: 2, limiter: mc}
run:
  periodic: {tolerance: 1e-3, max_cycles: 40}
  sample_interval: 1 ms
