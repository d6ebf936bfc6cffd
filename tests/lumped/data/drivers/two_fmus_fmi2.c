/* Two cosim source FMUs (FMI 2.0), each compiled with FMI2_FUNCTION_PREFIX=<model id>_, in
 * one program: the RCR and the Resistance terminal, both fed Q_in = 2e-6 m3/s for one step.
 * Prints "P_in RCR Resistance" (Pa). Built by tests/lumped/test_fmu_symbols.py. */
#include <stdio.h>
#include <stdlib.h>
#include "fmi2FunctionTypes.h"

#define DECLARE(id)                                                        \
  fmi2InstantiateTYPE id##_fmi2Instantiate;                                \
  fmi2SetupExperimentTYPE id##_fmi2SetupExperiment;                        \
  fmi2EnterInitializationModeTYPE id##_fmi2EnterInitializationMode;        \
  fmi2ExitInitializationModeTYPE id##_fmi2ExitInitializationMode;          \
  fmi2SetRealTYPE id##_fmi2SetReal;                                        \
  fmi2GetRealTYPE id##_fmi2GetReal;                                        \
  fmi2DoStepTYPE id##_fmi2DoStep;                                          \
  fmi2FreeInstanceTYPE id##_fmi2FreeInstance;

DECLARE(Cosim_Terminals_RCR)
DECLARE(Cosim_Terminals_Resistance)

static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c,
                   fmi2String m, ...) {
  (void)e; (void)n; (void)s; (void)c;
  printf("log: %s\n", m);
}

#define RUN(id, guid, vr_q, vr_p, out)                                                    \
  do {                                                                                    \
    fmi2Component c = id##_fmi2Instantiate("x", fmi2CoSimulation, guid, "", &cb, 0, 0);   \
    fmi2ValueReference q = vr_q, p = vr_p;                                                \
    fmi2Real v = 2e-6;                                                                    \
    if (!c || id##_fmi2SetupExperiment(c, 0, 0, 0, 0, 0) ||                               \
        id##_fmi2EnterInitializationMode(c) || id##_fmi2SetReal(c, &q, 1, &v) ||          \
        id##_fmi2ExitInitializationMode(c) || id##_fmi2DoStep(c, 0.0, 1e-3, 1) ||         \
        id##_fmi2GetReal(c, &p, 1, &(out))) {                                             \
      printf("FAIL %s\n", #id);                                                           \
      return 1;                                                                           \
    }                                                                                     \
    id##_fmi2FreeInstance(c);                                                             \
  } while (0)

int main(int argc, char** argv) {
  fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
  double p_rcr = -1, p_res = -1;
  if (argc < 3) return 2;
  RUN(Cosim_Terminals_RCR, argv[1], 6, 8, p_rcr);
  RUN(Cosim_Terminals_Resistance, argv[2], 3, 4, p_res);
  printf("%.17g %.17g\n", p_rcr, p_res);
  return 0;
}
