within Cosim.ParameterSets;
model RCRPaperHepaticArtery "RCR terminal of the hepatic artery with the paper's rules (Table tab:alg_input_liver, Algorithm alg:blood)"
  // C = 4e-5 cm5/dyn = 4e-10 m3/Pa (Table tab:alg_input_liver);
  // R_p = 0.1 R_tot, R_d = 0.9 R_tot, venous pressure P_out = 0 (Algorithm alg:blood);
  // the paper estimates R_tot per individual as mean pressure / mean flow; here it follows
  // from an illustrative P = 12000 Pa and Q = 6.25e-6 m3/s: R_tot = 1.92e9 Pa.s/m3.
  // Time constant R_d C = 0.69 s: several cycles to a periodic state (ERRATA item 8).
  extends Cosim.Terminals.RCR(R_p = 1.92e8, R_d = 1.728e9, C = 4.0e-10, P_out = 0, P_C_0 = 0);
end RCRPaperHepaticArtery;
