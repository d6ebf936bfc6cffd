/* Drives a cosim FMI 3.0 FMU compiled from its sources (statically linked), through a
 * normal run and through wrong calls; prints OK if every status is the expected one.
 * Built by tests/lumped/test_fmu_sources.py with -fsanitize=address,undefined. */
#include <stdio.h>
#include <stdlib.h>
#include "fmi3Functions.h"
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

static void log_message(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                        fmi3String message) {
  (void)env; (void)status; (void)category; (void)message;
}

int main(void) {
  fmi3Instance c;
  fmi3ValueReference vr_all[1 + CM_NP + CM_NU + 2 * CM_NX + CM_NY];
  fmi3Float64 val[1 + CM_NP + CM_NU + 2 * CM_NX + CM_NY];
  fmi3ValueReference bad = 100000, vr_in = CM_NP + 1, vr_out = CM_NP + CM_NU + 1;
  fmi3Float64 v = -1.0, dv, seed = 1.0, last;
  fmi3Boolean ev, term, early;
  fmi3FMUState st = NULL, st2 = NULL;
  size_t n = 1 + CM_NP + CM_NU + 2 * CM_NX + CM_NY, size, i;
  fmi3Byte* buf;

  for (i = 0; i < n; i++) vr_all[i] = (fmi3ValueReference)i;
  EXPECT(fmi3InstantiateCoSimulation("x", "{wrong}", "", 0, 0, 0, 0, NULL, 0, NULL, log_message,
                                     NULL) == NULL, 1);
  c = fmi3InstantiateCoSimulation("x", CM_GUID, "", 0, 1, 0, 0, NULL, 0, NULL, log_message, NULL);
  EXPECT(c != NULL, 1);
  EXPECT(fmi3DoStep(c, 0.0, 1e-3, 1, &ev, &term, &early, &last), fmi3Error);
  EXPECT(fmi3SetFloat64(c, &bad, 1, &v, 1), fmi3Error);
  EXPECT(fmi3GetFloat64(c, &bad, 1, &v, 1), fmi3Error);
  EXPECT(fmi3SetFloat64(c, vr_all + 1, 1, &v, 1), fmi3Error); /* negative first parameter */
  EXPECT(fmi3SetFloat64(c, vr_all, 1, &v, 1), fmi3Error);     /* time cannot be set */
  EXPECT(fmi3SetInt32(c, vr_all, 1, NULL, 1), fmi3Error);
  EXPECT(fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
  EXPECT(fmi3ExitInitializationMode(c), fmi3OK);
  EXPECT(fmi3GetFloat64(c, vr_all, n, val, n), fmi3OK);
  EXPECT(fmi3GetFloat64(c, vr_all, n, val, n - 1), fmi3Error);
  EXPECT(fmi3GetFMUState(c, &st), fmi3OK);
  for (i = 0; i < 1000; i++)
    EXPECT(fmi3DoStep(c, i * 1e-3, 1e-3, 1, &ev, &term, &early, &last), fmi3OK);
  EXPECT(fmi3GetDirectionalDerivative(c, &vr_out, 1, &vr_in, 1, &seed, 1, &dv, 1), fmi3OK);
  EXPECT(fmi3GetDirectionalDerivative(c, &vr_out, 1, &vr_in, 1, &seed, 2, &dv, 1), fmi3Error);
  EXPECT(fmi3SerializedFMUStateSize(c, st, &size), fmi3OK);
  buf = (fmi3Byte*)malloc(size);
  EXPECT(fmi3SerializeFMUState(c, st, buf, size), fmi3OK);
  EXPECT(fmi3DeserializeFMUState(c, buf, size + 1, &st2), fmi3Error);
  EXPECT(fmi3DeserializeFMUState(c, buf, size, &st2), fmi3OK);
  EXPECT(fmi3SetFMUState(c, st2), fmi3OK);
  EXPECT(fmi3FreeFMUState(c, &st), fmi3OK);
  EXPECT(fmi3FreeFMUState(c, &st2), fmi3OK);
  free(buf);
  EXPECT(fmi3UpdateDiscreteStates(c, NULL, NULL, NULL, NULL, NULL, NULL), fmi3Error);
  EXPECT(fmi3EnterConfigurationMode(c), fmi3Error);
  EXPECT(fmi3Terminate(c), fmi3OK);
  EXPECT(fmi3DoStep(c, 1.0, 1e-3, 1, &ev, &term, &early, &last), fmi3Error);
  EXPECT(fmi3Reset(c), fmi3OK);
  fmi3FreeInstance(c);
  EXPECT(fmi3ExitInitializationMode(NULL), fmi3Error);
  EXPECT(fmi3InstantiateScheduledExecution("s", CM_GUID, "", 0, 0, NULL, log_message, NULL, NULL,
                                           NULL) == NULL, 1);
  /* model exchange */
  c = fmi3InstantiateModelExchange("me", CM_GUID, "", 0, 0, NULL, log_message);
  EXPECT(fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
  EXPECT(fmi3ExitInitializationMode(c), fmi3OK);
  EXPECT(fmi3UpdateDiscreteStates(c, &ev, &term, &ev, &ev, &ev, &v), fmi3OK);
  EXPECT(fmi3EnterContinuousTimeMode(c), fmi3OK);
  EXPECT(fmi3GetContinuousStates(c, val, CM_NX), fmi3OK);
  EXPECT(fmi3SetContinuousStates(c, val, CM_NX), fmi3OK);
  EXPECT(fmi3GetContinuousStateDerivatives(c, val, CM_NX), fmi3OK);
  EXPECT(fmi3DoStep(c, 0.0, 1e-3, 1, &ev, &term, &early, &last), fmi3Error);
  fmi3FreeInstance(c);
  printf(failures ? "FAILED %d\n" : "OK\n", failures);
  return failures != 0;
}
