within Cosim.ParameterSets;
model LiverPortalFlowRegulated "Portal-flow liver with the hepatic arterial buffer response (buffer capacity 30 %) and a distensible portal bed"
  // k_habr = 1.8: buffer capacity k_habr Q_a/(2 Q_pv) = 0.3 at Q_pv = 3 Q_a, within Lautt's
  // 25-60 % (Lautt 1985; Eipel et al. 2010); alpha_rec = 1.5e-4 1/Pa (0.02 1/mmHg, the
  // distensibility of Linehan et al. 1992 for the pulmonary vessels, no hepatic value is
  // established), with the law of the lobe pressure it was written for (law_rec = 1); reference
  // 560 Pa (the lobe pressure of the physiological set).
  extends Cosim.Organs.LiverPortalFlow(k_habr = 1.8, q_pv_ref = 1.25e-5, law_rec = 1, alpha_rec = 1.5e-4, P_t_ref = 560);
end LiverPortalFlowRegulated;
