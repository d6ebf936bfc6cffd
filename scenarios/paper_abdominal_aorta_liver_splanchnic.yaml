# The network of paper_abdominal_aorta_liver.yaml with the portal vein fed by the gut: the
# abdominal aorta A also gives off the superior mesenteric and splenic arteries (1-D), which
# end in the splanchnic beds (Cosim.Organs.Splanchnic: gut and spleen, arterial, capillary and
# venous compartments; healthy-adult defaults, docs/organ-models.md); the beds drain into a
# 1-D portal vein (vein tube law) that delivers its flow to the liver
# (Cosim.Organs.LiverPortalFlow: the portal flow Q_pv is an input, the portal pressure P_pv an
# output). The hepatic-vein pressure P_v is held at the inferior vena cava's 3.4 mmHg (this is
# the small open-loop case; scenarios/closed_loop/ closes the circulation).
#
# Arteries (Poiseuille-sized as the 0-D stand-ins of cosim/lumped/closed_loop.py): superior
# mesenteric 6 cm, 3.0 mm radius; splenic 8 cm, 2.5 mm; beta scaled from the hepatic artery's
# as 1/radius (the same wall strain per pressure). Portal vein: 7 cm, 12 mm diameter, wave
# speed 2.0 m/s at its reference area (as in the closed loop).
name: abdominal aorta A -> hepatic, superior mesenteric and splenic arteries + abdominal aorta B; gut and spleen -> portal vein -> liver
blood:
  rho: 1.06 g/cm^3
  mu: 0.04 P
  profile_order: 9
vessels:
  - {name: abdominal_aorta_A, from: o, to: bifurcation, length: 5 cm, radius: 8.5 mm,
     beta: 3.5e6 Pa/m, P0: 1e5 dyn/cm^2, dx: 1 mm}
  - {name: hepatic_artery, from: bifurcation, to: i, length: 5 cm, radius: 2.2 mm,
     beta: 2.66e7 Pa/m, P0: 1e5 dyn/cm^2, dx: 1 mm}
  - {name: superior_mesenteric, from: bifurcation, to: sma, length: 6 cm, radius: 3.0 mm,
     beta: 1.95e7 Pa/m, P0: 1e5 dyn/cm^2, dx: 1 mm}
  - {name: splenic, from: bifurcation, to: spl, length: 8 cm, radius: 2.5 mm,
     beta: 2.34e7 Pa/m, P0: 1e5 dyn/cm^2, dx: 1 mm}
  - {name: abdominal_aorta_B, from: bifurcation, to: t, length: 5 cm, A0: 1.135 cm^2,
     beta: 4.95e6 Pa/m, P0: 1e5 dyn/cm^2, dx: 1 mm}
  - {name: portal_vein, law: vein, from: portal_in, to: portal_liver, length: 7 cm,
     radius: 6 mm, K: 370 Pa, P0: 8 mmHg, dx: 1 cm}
nodes:
  o:
    type: velocity
    velocity: {paper_cycle: {period: 0.8 s, peak: 80 cm/s, lowest: -15 cm/s}}
  i: {type: component, component: liver, flow: Q_a, pressure: P_a}
  sma: {type: component, component: splanchnic, flow: Q_sma, pressure: P_sma}
  spl: {type: component, component: splanchnic, flow: Q_spl, pressure: P_spl}
  portal_in: {type: component, component: splanchnic, flow: Q_pv_out, pressure: P_pv_in,
              flow_direction: out, volume: V_port_pv}
  portal_liver: {type: component, component: liver, flow: Q_pv, pressure: P_pv}
  t: {type: nonreflecting}
components:
  # start values: the periodic state at the start of a cycle (a run from the models' own
  # start values, 60 cycles); from there the slow mode of the gut's veins (25 ml/mmHg
  # draining through the liver) has little left to do
  splanchnic:
    fmu: Cosim.Organs.Splanchnic
    parameters: {P_a_gut_0: 8209.7, P_v_gut_0: 1088.8, P_a_spl_0: 8207.2, P_v_spl_0: 1088.3}
    inputs: {dR_baro: 0, dV_baro: 0 ml}   # no baroreflex (no heart) in the open loop
  liver:
    fmu: Cosim.Organs.LiverPortalFlow
    parameters: {P_t_1_0: 532.83, P_t_2_0: 532.83, P_t_3_0: 532.83}
    inputs: {P_v: 3.4 mmHg}
numerics: {order: 2, limiter: mc}
run:
  periodic: {tolerance: 1e-3, max_cycles: 60}
  sample_interval: 1 ms
