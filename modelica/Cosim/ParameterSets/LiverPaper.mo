within Cosim.ParameterSets;
model LiverPaper "Liver: the paper's values (Algorithms 'alg:liver' and 'alg:inferiorVC'); C_l is implausible, ERRATA item 13"
  // Printed values: C_l = 1.5 cm5/dyn (Algorithm alg:inferiorVC) = 1.5e-5 m3/Pa, read as the
  //   total liver compliance C_l M (the notation table calls C_l the 'total circuit
  //   capacitance'); with M = 1.5 kg, C_l = 1.0e-5 m3/(Pa.kg). This is about 2000 ml/mmHg,
  //   not plausible (ERRATA item 13): the value is kept only to reproduce the paper.
  //   P_pv = CVP estimate 0.4-1.2 kPa -> 800 Pa; P_v = IVC estimate 0.4-0.5 kPa -> 450 Pa;
  //   P_t = P_pv - 0.8 (P_pv - P_v) = 520 Pa. HA:PV = 1:3 (ERRATA item 11).
  //   The paper estimates the resistances per individual; here they follow from an
  //   illustrative Q_a = 6.25e-6 m3/s and P_a = 12000 Pa by eq:liver_resistance:
  //   R_ha = (12000 - 520)/6.25e-6, R_pv = (800 - 520)/1.875e-5, R_l = (520 - 450)/2.5e-5.
  extends Cosim.Organs.Liver(
    R_ha = 1.8368e9, R_pv = 1.4933333333333334e7, R_l = 2.8e6,
    C_l = 1.0e-5, M = 1.5, M_1 = 0.9, M_2 = 0.45, M_3 = 0.15,
    P_t_1_0 = 520, P_t_2_0 = 520, P_t_3_0 = 520);
end LiverPaper;
