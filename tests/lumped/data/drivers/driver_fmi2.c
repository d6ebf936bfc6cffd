/* Drives a cosim FMI 2.0 FMU compiled from its sources (statically linked), through a
 * normal run and through wrong calls; prints OK if every status is the expected one.
 * Built by tests/lumped/test_fmu_sources.py with -fsanitize=address,undefined. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "cm_model_data.h"

static int failures = 0;
#define EXPECT(call, status)                                                       \
  do {                                                                             \
    int s_ = (int)(call);                                                          \
    if (s_ != (status)) {                                                          \
      printf("FAIL line %d: %s returned %d, expected %d\n", __LINE__, #call, s_, status); \
      failures++;                                                                  \
    }                                                                              \
  } while (0)

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
  (void)env; (void)name; (void)status; (void)category; (void)message;
}

int main(void) {
  fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
  fmi2Component c;
  fmi2ValueReference vr_all[CM_NP + CM_NU + 2 * CM_NX + CM_NY];
  fmi2Real val[CM_NP + CM_NU + 2 * CM_NX + CM_NY];
  fmi2ValueReference bad = 100000, vr_in = CM_NP + 1, vr_out = CM_NP + CM_NU + CM_NX + 1;
  fmi2Real v = -1.0, dv, seed = 1.0;
  fmi2FMUstate st = NULL, st2 = NULL;
  size_t n = CM_NP + CM_NU + 2 * CM_NX + CM_NY, size, i;
  fmi2Byte* buf;

  for (i = 0; i < n; i++) vr_all[i] = (fmi2ValueReference)(i + 1);
  EXPECT(fmi2Instantiate("x", fmi2CoSimulation, "{wrong}", "", &cb, 0, 0) == NULL, 1);
  c = fmi2Instantiate("x", fmi2CoSimulation, CM_GUID, "", &cb, 0, 1);
  EXPECT(c != NULL, 1);
  EXPECT(fmi2DoStep(c, 0.0, 1e-3, 1), fmi2Error);          /* before initialization */
  EXPECT(fmi2SetReal(c, &bad, 1, &v), fmi2Error);          /* unknown reference */
  EXPECT(fmi2GetReal(c, &bad, 1, &v), fmi2Error);
  EXPECT(fmi2SetReal(c, vr_all, 1, NULL), fmi2Error);      /* NULL array */
  EXPECT(fmi2SetReal(c, vr_all, 1, &v), fmi2Error);        /* first parameter negative */
  EXPECT(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
  EXPECT(fmi2EnterInitializationMode(c), fmi2OK);
  EXPECT(fmi2ExitInitializationMode(c), fmi2OK);
  EXPECT(fmi2GetReal(c, vr_all, n, val), fmi2OK);
  EXPECT(fmi2GetFMUstate(c, &st), fmi2OK);
  for (i = 0; i < 1000; i++) EXPECT(fmi2DoStep(c, i * 1e-3, 1e-3, 1), fmi2OK);
  EXPECT(fmi2GetReal(c, &vr_out, 1, &v), fmi2OK);
  EXPECT(fmi2GetDirectionalDerivative(c, &vr_out, 1, &vr_in, 1, &seed, &dv), fmi2OK);
  EXPECT(fmi2GetDirectionalDerivative(c, &vr_in, 1, &vr_out, 1, &seed, &dv), fmi2Error);
  EXPECT(fmi2SerializedFMUstateSize(c, st, &size), fmi2OK);
  buf = (fmi2Byte*)malloc(size);
  EXPECT(fmi2SerializeFMUstate(c, st, buf, size), fmi2OK);
  EXPECT(fmi2DeSerializeFMUstate(c, buf, size - 1, &st2), fmi2Error);
  EXPECT(fmi2DeSerializeFMUstate(c, buf, size, &st2), fmi2OK);
  EXPECT(fmi2SetFMUstate(c, st2), fmi2OK);
  EXPECT(fmi2FreeFMUstate(c, &st), fmi2OK);
  EXPECT(fmi2FreeFMUstate(c, &st2), fmi2OK);
  free(buf);
  EXPECT(fmi2DoStep(c, 0.0, -1.0, 1), fmi2Error);
  EXPECT(fmi2SetContinuousStates(c, val, CM_NX), fmi2Error); /* ME call on a CS instance */
  EXPECT(fmi2Terminate(c), fmi2OK);
  EXPECT(fmi2DoStep(c, 1.0, 1e-3, 1), fmi2Error);
  EXPECT(fmi2Reset(c), fmi2OK);
  fmi2FreeInstance(c);
  EXPECT(fmi2DoStep(NULL, 0.0, 1e-3, 1), fmi2Error);
  /* model exchange */
  c = fmi2Instantiate("me", fmi2ModelExchange, CM_GUID, "", &cb, 0, 0);
  EXPECT(fmi2EnterInitializationMode(c), fmi2OK);
  EXPECT(fmi2ExitInitializationMode(c), fmi2OK);
  EXPECT(fmi2EnterContinuousTimeMode(c), fmi2OK);
  EXPECT(fmi2GetContinuousStates(c, val, CM_NX), fmi2OK);
  EXPECT(fmi2SetContinuousStates(c, val, CM_NX), fmi2OK);
  EXPECT(fmi2GetDerivatives(c, val, CM_NX), fmi2OK);
  EXPECT(fmi2GetDerivatives(c, val, CM_NX + 1), fmi2Error);
  EXPECT(fmi2DoStep(c, 0.0, 1e-3, 1), fmi2Error);            /* CS call on an ME instance */
  fmi2FreeInstance(c);
  printf(failures ? "FAILED %d\n" : "OK\n", failures);
  return failures != 0;
}
