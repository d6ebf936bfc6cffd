/* Loads a shipped FMI 2.0 binary (dlopen / LoadLibrary) and runs the RCR terminal, stiff
 * (R_p C = 1e-6 s), for 200 steps of 1 ms with a varying inflow, printing the bits of P_in
 * after each step. "save FILE" writes the serialized state after 100 steps; "load FILE"
 * restores it and runs the last 100 steps. Compiled natively, with MinGW (run under wine)
 * and for aarch64 (run under qemu) by tests/lumped/test_fmu_platforms.py. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2FunctionTypes.h"
#ifdef _WIN32
#include <windows.h>
#define LOAD(p) ((void*)LoadLibraryA(p))
#define SYM(h, n) ((void*)GetProcAddress((HMODULE)(h), n))
#else
#include <dlfcn.h>
#define LOAD(p) dlopen(p, RTLD_NOW | RTLD_LOCAL)
#define SYM(h, n) dlsym(h, n)
#endif

static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c,
                   fmi2String m, ...) {
  (void)e; (void)n; (void)s; (void)c;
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
  fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
  fmi2Component c;
  fmi2ValueReference vp[4] = {1, 2, 3, 6}, vq = 6, vout = 8;
  fmi2Real pv[4] = {1e6, 9e6, 1e-12, 0.0}, q, p;
  fmi2FMUstate st = NULL;
  int k, k0 = 0, k1 = 200;
  const char* mode = argc > 3 ? argv[3] : "run";
  if (argc < 3) return 2;
  h = LOAD(argv[1]);
  if (!h) { printf("FAIL cannot load %s\n", argv[1]); return 1; }
  {
    GET(fmi2InstantiateTYPE*, fmi2Instantiate)
    GET(fmi2SetupExperimentTYPE*, fmi2SetupExperiment)
    GET(fmi2EnterInitializationModeTYPE*, fmi2EnterInitializationMode)
    GET(fmi2ExitInitializationModeTYPE*, fmi2ExitInitializationMode)
    GET(fmi2SetRealTYPE*, fmi2SetReal)
    GET(fmi2GetRealTYPE*, fmi2GetReal)
    GET(fmi2DoStepTYPE*, fmi2DoStep)
    GET(fmi2GetFMUstateTYPE*, fmi2GetFMUstate)
    GET(fmi2SetFMUstateTYPE*, fmi2SetFMUstate)
    GET(fmi2FreeFMUstateTYPE*, fmi2FreeFMUstate)
    GET(fmi2SerializedFMUstateSizeTYPE*, fmi2SerializedFMUstateSize)
    GET(fmi2SerializeFMUstateTYPE*, fmi2SerializeFMUstate)
    GET(fmi2DeSerializeFMUstateTYPE*, fmi2DeSerializeFMUstate)
    GET(fmi2FreeInstanceTYPE*, fmi2FreeInstance)
    c = fmi2Instantiate("x", fmi2CoSimulation, argv[2], "", &cb, 0, 0);
    if (!c || fmi2SetupExperiment(c, 0, 0, 0, 0, 0) || fmi2SetReal(c, vp, 4, pv) ||
        fmi2EnterInitializationMode(c) || fmi2ExitInitializationMode(c)) {
      printf("FAIL init\n");
      return 1;
    }
    if (strcmp(mode, "load") == 0) {
      unsigned char buf[4096];
      FILE* f = fopen(argv[4], "rb");
      size_t n = f ? fread(buf, 1, sizeof buf, f) : 0;
      if (f) fclose(f);
      if (fmi2DeSerializeFMUstate(c, (fmi2Byte*)buf, n, &st) || fmi2SetFMUstate(c, st)) {
        printf("FAIL restore\n");
        return 1;
      }
      k0 = 100;
    }
    if (strcmp(mode, "save") == 0) k1 = 100;
    for (k = k0; k < k1; k++) {
      q = 1e-6 * (1 + cos(k / 7.0));
      if (fmi2SetReal(c, &vq, 1, &q) || fmi2DoStep(c, k * 1e-3, 1e-3, 1) ||
          fmi2GetReal(c, &vout, 1, &p)) {
        printf("FAIL step %d\n", k);
        return 1;
      }
      print_bits(p);
    }
    if (strcmp(mode, "save") == 0) {
      unsigned char buf[4096];
      size_t n;
      FILE* f = fopen(argv[4], "wb");
      if (!f || fmi2GetFMUstate(c, &st) || fmi2SerializedFMUstateSize(c, st, &n) ||
          fmi2SerializeFMUstate(c, st, (fmi2Byte*)buf, n) || fwrite(buf, 1, n, f) != n) {
        printf("FAIL save\n");
        return 1;
      }
      fclose(f);
    }
    if (st) fmi2FreeFMUstate(c, &st);
    fmi2FreeInstance(c);
  }
  printf("OK\n");
  return 0;
}
