within Cosim.ParameterSets;
model LiverPhysiological "Liver: physiological adult values (the defaults of Cosim.Organs.Liver)"
  // Derivation (rules of the paper's Algorithm 'alg:liver', with physiological inputs):
  //   total liver flow Q_v = 1.5 l/min = 2.5e-5 m3/s, HA:PV = 1:3 (ERRATA item 11):
  //   Q_a = 6.25e-6 m3/s, Q_pv = 1.875e-5 m3/s;
  //   P_a = 12000 Pa (90 mmHg), P_pv = 1000 Pa (7.5 mmHg), P_v = 450 Pa (3.4 mmHg) (ERRATA item 12);
  //   P_t = P_pv - 0.8 (P_pv - P_v) = 560 Pa;
  //   R_ha = (P_a - P_t)/Q_a, R_pv = (P_pv - P_t)/Q_pv, R_l = (P_t - P_v)/Q_v (eq:liver_resistance);
  //   C_l = 7.5e-9 m3/(Pa.kg), i.e. a total compliance C_l M = 1.125e-8 m3/Pa = 1.5 ml/mmHg
  //   for M = 1.5 kg (ERRATA item 13);
  //   lobe masses 0.9/0.45/0.15 kg (60/30/10 %, an illustrative split).
  extends Cosim.Organs.Liver(
    R_ha = 1.8304e9, R_pv = 2.346666666666667e7, R_l = 4.4e6,
    C_l = 7.5e-9, M = 1.5, M_1 = 0.9, M_2 = 0.45, M_3 = 0.15,
    P_t_1_0 = 560, P_t_2_0 = 560, P_t_3_0 = 560);
end LiverPhysiological;
