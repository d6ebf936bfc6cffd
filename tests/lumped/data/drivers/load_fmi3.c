/* Loads a shipped FMI 3.0 binary (dlopen / LoadLibrary) and runs the RCR terminal, stiff
 * (R_p C = 1e-6 s), for 200 steps of 1 ms with a varying inflow, printing the bits of P_in
 * after each step. "save FILE" writes the serialized state after 100 steps; "load FILE"
 * restores it and runs the last 100 steps. Compiled natively, with MinGW (run under wine)
 * and for aarch64 (run under qemu) by tests/lumped/test_fmu_platforms.py. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3FunctionTypes.h"
#ifdef _WIN32
#include <windows.h>
#define LOAD(p) ((void*)LoadLibraryA(p))
#define SYM(h, n) ((void*)GetProcAddress((HMODULE)(h), n))
#else
#include <dlfcn.h>
#define LOAD(p) dlopen(p, RTLD_NOW | RTLD_LOCAL)
#define SYM(h, n) dlsym(h, n)
#endif

static void logger(fmi3InstanceEnvironment e, fmi3Status s, fmi3String c, fmi3String m) {
  (void)e; (void)s; (void)c;
  printf("log: %s\n", m);
}

static void print_bits(double x) {
  unsigned char b[8];
  int i;
  memcpy(b, &x, 8);
  for (i = 7; i >= 0; i--) printf("%02x", b[i]);
  printf("\n");
}

#define GET(T, name) T name = (T)SYM(h, #name); if (!name) { printf("FAIL no %s\n", #name); return 1; }

int main(int argc, char** argv) {
  void* h;
  fmi3Instance c;
  fmi3ValueReference vp[4] = {1, 2, 3, 6}, vq = 6, vout = 8;
  fmi3Float64 pv[4] = {1e6, 9e6, 1e-12, 0.0}, q, p, last;
  fmi3Boolean ev, term, early;
  fmi3FMUState st = NULL;
  int k, k0 = 0, k1 = 200;
  const char* mode = argc > 3 ? argv[3] : "run";
  if (argc < 3) return 2;
  h = LOAD(argv[1]);
  if (!h) { printf("FAIL cannot load %s\n", argv[1]); return 1; }
  {
    GET(fmi3InstantiateCoSimulationTYPE*, fmi3InstantiateCoSimulation)
    GET(fmi3EnterInitializationModeTYPE*, fmi3EnterInitializationMode)
    GET(fmi3ExitInitializationModeTYPE*, fmi3ExitInitializationMode)
    GET(fmi3SetFloat64TYPE*, fmi3SetFloat64)
    GET(fmi3GetFloat64TYPE*, fmi3GetFloat64)
    GET(fmi3DoStepTYPE*, fmi3DoStep)
    GET(fmi3GetFMUStateTYPE*, fmi3GetFMUState)
    GET(fmi3SetFMUStateTYPE*, fmi3SetFMUState)
    GET(fmi3FreeFMUStateTYPE*, fmi3FreeFMUState)
    GET(fmi3SerializedFMUStateSizeTYPE*, fmi3SerializedFMUStateSize)
    GET(fmi3SerializeFMUStateTYPE*, fmi3SerializeFMUState)
    GET(fmi3DeserializeFMUStateTYPE*, fmi3DeserializeFMUState)
    GET(fmi3FreeInstanceTYPE*, fmi3FreeInstance)
    c = fmi3InstantiateCoSimulation("x", argv[2], "", 0, 0, 0, 0, NULL, 0, NULL, logger, NULL);
    if (!c || fmi3SetFloat64(c, vp, 4, pv, 4) ||
        fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0) || fmi3ExitInitializationMode(c)) {
      printf("FAIL init\n");
      return 1;
    }
    if (strcmp(mode, "load") == 0) {
      unsigned char buf[4096];
      FILE* f = fopen(argv[4], "rb");
      size_t n = f ? fread(buf, 1, sizeof buf, f) : 0;
      if (f) fclose(f);
      if (fmi3DeserializeFMUState(c, (fmi3Byte*)buf, n, &st) || fmi3SetFMUState(c, st)) {
        printf("FAIL restore\n");
        return 1;
      }
      k0 = 100;
    }
    if (strcmp(mode, "save") == 0) k1 = 100;
    for (k = k0; k < k1; k++) {
      q = 1e-6 * (1 + cos(k / 7.0));
      if (fmi3SetFloat64(c, &vq, 1, &q, 1) ||
          fmi3DoStep(c, k * 1e-3, 1e-3, 1, &ev, &term, &early, &last) ||
          fmi3GetFloat64(c, &vout, 1, &p, 1)) {
        printf("FAIL step %d\n", k);
        return 1;
      }
      print_bits(p);
    }
    if (strcmp(mode, "save") == 0) {
      unsigned char buf[4096];
      size_t n;
      FILE* f = fopen(argv[4], "wb");
      if (!f || fmi3GetFMUState(c, &st) || fmi3SerializedFMUStateSize(c, st, &n) ||
          fmi3SerializeFMUState(c, st, (fmi3Byte*)buf, n) || fwrite(buf, 1, n, f) != n) {
        printf("FAIL save\n");
        return 1;
      }
      fclose(f);
    }
    if (st) fmi3FreeFMUState(c, &st);
    fmi3FreeInstance(c);
  }
  printf("OK\n");
  return 0;
}
