# Algorithm 3's setting (Wu et al., sections "Modeling a liver" and "Algorithm on liver
# parameters"): the network of paper_abdominal_aorta_hepatic.yaml with the hepatic artery ending
# in the three-lobe liver FMU instead of the RCR FMU. The swap is one line (node i) plus the
# liver's own inputs: the portal-vein pressure P_pv and the hepatic-vein pressure P_v, given as
# physiological means (portal 5-10 mmHg, inferior vena cava 3-4 mmHg; ERRATA item 12 of the
# paper's reading notes, docs/errata.md). The vessel gives the liver its pressure P_a and
# receives the liver's hepatic-artery inflow Q_a. Liver parameters: the physiological set
# (docs/organ-models.md).
name: abdominal aorta A -> hepatic artery + abdominal aorta B, hepatic artery into the three-lobe liver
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
  i: {type: component, component: liver}
  t: {type: nonreflecting}
components:
  liver:
    fmu: Cosim.Organs.Liver
    parameter_set: Cosim.ParameterSets.LiverPhysiological
    inputs: {P_pv: 7.5 mmHg, P_v: 3.4 mmHg}
numerics: {order: 2, limiter: mc}
run:
  periodic: {tolerance: 1e-3, max_cycles: 40}
  sample_interval: 1 ms
