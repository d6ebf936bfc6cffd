# Algorithm 1's geometry (Wu et al., section "Algorithm to estimate parameters in blood
# vessels"): the brachial artery bifurcating into two identical branches, radial and ulnar.
# Sizes and flows are healthy-adult values (docs/scenario-format.md lists the sources); the
# stiffness gives wave speeds of about 6 m/s (brachial) and 8 m/s (radial), not the paper's
# beta range 1e5-1e6 dyn/cm^3, which gives 1-3 m/s (ERRATA item 6).
name: brachial -> radial + ulnar (paper, Algorithm 1 geometry)
description: >
  The paper's triphasic velocity cycle prescribed at the brachial inlet (site h), RCR terminals
  with R_p = 10 % and R_d = 90 % of the total resistance (paper), run to a periodic state.
blood:
  rho: 1.05 g/cm^3            # Algorithm 1
  mu: 0.04 P                  # ERRATA item 5: poise
  profile_order: 9            # K_f = 22 pi mu / rho
vessels:
  - {name: brachial, from: h, to: elbow, length: 10 cm, radius: 2.2 mm, beta: 1.96e7 Pa/m,
     P0: 1e5 dyn/cm^2, dx: 1 mm}
  - {name: radial, from: elbow, to: g, length: 10 cm, radius: 1.0 mm, beta: 7.66e7 Pa/m,
     P0: 1e5 dyn/cm^2, dx: 1 mm}
  - {name: ulnar, from: elbow, to: ulnar_end, length: 10 cm, radius: 1.0 mm, beta: 7.66e7 Pa/m,
     P0: 1e5 dyn/cm^2, dx: 1 mm}
nodes:
  h:
    type: velocity
    velocity: {paper_cycle: {period: 0.8 s, peak: 70 cm/s, lowest: -10 cm/s}}
  g: {type: rcr, R_p: 1.38e9 Pa*s/m^3, R_d: 1.24e10 Pa*s/m^3, C: 2.4e-11 m^3/Pa}
  ulnar_end: {type: rcr, R_p: 1.38e9 Pa*s/m^3, R_d: 1.24e10 Pa*s/m^3, C: 2.4e-11 m^3/Pa}
numerics: {order: 2, limiter: mc}
probes:
  - {name: site_h, vessel: brachial, x: 0 cm}
  - {name: site_g, vessel: radial, x: 10 cm}
run:
  periodic: {tolerance: 1e-3, max_cycles: 40}
  sample_interval: 1 ms
