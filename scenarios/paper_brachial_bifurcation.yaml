# Algorithm 1's geometry (Wu et al., section "Algorithm to estimate parameters in blood
# vessels"): the brachial artery bifurcating into two identical branches, radial and ulnar,
# 10 cm each (paper). Calibrated to a healthy adult (tests/clinical/test_paper_scenarios.py
# checks the pressures against data/physiology/reference_values_literature.csv):
# * inlet: the paper's velocity cycle with a brachial PS of 55 cm/s and ED of -8 cm/s (the
#   bundled synthetic cohort's brachial readings are 60 +- 15 and -8 +- 3 cm/s);
# * sizes: brachial radius 2.2 mm (4.4 mm diameter), radial/ulnar 1.1 mm (2.2 mm; radial
#   2.03-2.3 mm in the reference table);
# * stiffness: wave speeds of 5 m/s in all three (beta = 2 rho c^2 / sqrt(A0));
# * RCR ends: R_tot = 2.0e10 Pa s/m^3 per branch, so that the mean brachial pressure is about
#   98 mmHg with the inflow of 1.2 ml/s (73 ml/min; reference 85 +- 10), R_p = 10 % and R_d = 90 % of it (paper); C = 6e-11
#   m^3/Pa (ADAN56's radial terminal, 4.9e-6 cm^5/dyn, rounded up).
# Result (periodic state): brachial about 130/79 mmHg, radial end about 113/75 mmHg. The
# systolic pressure still falls toward the radial end: with 10-cm segments, the paper's
# flat-profile friction (22 pi mu / rho) and a velocity-prescribed inlet, this geometry has
# no room for the wave amplification that builds over the whole arm in vivo
# (docs/clinical.md). The earlier stiffer set (8 m/s radial, C = 2.4e-11) gave 153/52.
name: brachial -> radial + ulnar (paper, Algorithm 1 geometry)
description: >
  The paper's triphasic velocity cycle prescribed at the brachial inlet (site h), RCR terminals
  with R_p = 10 % and R_d = 90 % of the total resistance (paper), run to a periodic state.
blood:
  rho: 1.05 g/cm^3            # Algorithm 1
  mu: 0.04 P                  # ERRATA item 5: poise
  profile_order: 9            # K_f = 22 pi mu / rho
vessels:
  - {name: brachial, from: h, to: elbow, length: 10 cm, radius: 2.2 mm, beta: 1.347e7 Pa/m,
     P0: 1e5 dyn/cm^2, dx: 1 mm}
  - {name: radial, from: elbow, to: g, length: 10 cm, radius: 1.1 mm, beta: 2.693e7 Pa/m,
     P0: 1e5 dyn/cm^2, dx: 1 mm}
  - {name: ulnar, from: elbow, to: ulnar_end, length: 10 cm, radius: 1.1 mm, beta: 2.693e7 Pa/m,
     P0: 1e5 dyn/cm^2, dx: 1 mm}
nodes:
  h:
    type: velocity
    velocity: {paper_cycle: {period: 0.8 s, peak: 55 cm/s, lowest: -8 cm/s}}
  g: {type: rcr, R_p: 2.0e9 Pa*s/m^3, R_d: 1.8e10 Pa*s/m^3, C: 6e-11 m^3/Pa}
  ulnar_end: {type: rcr, R_p: 2.0e9 Pa*s/m^3, R_d: 1.8e10 Pa*s/m^3, C: 6e-11 m^3/Pa}
numerics: {order: 2, limiter: mc}
probes:
  - {name: site_h, vessel: brachial, x: 0 cm}
  - {name: site_g, vessel: radial, x: 10 cm}
run:
  periodic: {tolerance: 1e-3, max_cycles: 60}
  sample_interval: 1 ms
