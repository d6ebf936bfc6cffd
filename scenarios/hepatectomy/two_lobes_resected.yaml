# Partial hepatectomy: paper_abdominal_aorta_liver.yaml with lobe(s) resected (the clinical
# question that opens the paper). A resected lobe has M_i = 0; the remaining lobes keep their
# own resistances (R_ha M/M_i, R_pv M/M_i, R_l M/M_i with the intact M = 1.5 kg) and their own
# compliance C_l M_i, so the liver's total resistances grow as 1.5 kg / remaining mass:
# R_total' = R_total * 1.5 / M'. Portal and hepatic-vein pressures are held at their intact
# values (the portal flow then falls with the remnant's conductance).
# Compare with: cosim compare (see scenarios/hepatectomy/README.md).
name: hepatic network with the three-lobe liver, lobes 1 and 2 (1.35 kg) resected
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
    parameters: {M_1: 0 kg, M_2: 0 kg, M_3: 0.15 kg, M: 0.15 kg,
                 R_ha: 1.8304e+10 Pa*s/m^3, R_pv: 2.34667e+08 Pa*s/m^3, R_l: 4.4e+07 Pa*s/m^3}
    inputs: {P_pv: 7.5 mmHg, P_v: 3.4 mmHg}
numerics: {order: 2, limiter: mc}
run:
  periodic: {tolerance: 1e-3, max_cycles: 40}
  sample_interval: 1 ms
