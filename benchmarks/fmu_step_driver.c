/* The FMU's own cost per communication step, without cosim: a C program that loads an FMI 2.0
 * co-simulation binary, initializes it and times N cycles of fmi2SetReal (one input),
 * fmi2DoStep and fmi2GetReal (one output). `cosim benchmark` compiles and runs it.
 *
 * usage: fmu_step_driver BINARY.so GUID RESOURCE_URI VR_IN VR_OUT N H
 * prints: the wall time per cycle in nanoseconds (best of 5 repetitions). */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef void *Component;
typedef unsigned int VR;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void *stepFinished;
    void *componentEnvironment;
} Callbacks;

static void quiet(void *env, const char *name, int status, const char *cat, const char *msg, ...) {
    (void)env; (void)name; (void)status; (void)cat; (void)msg;
}

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

#define LOAD(name) name##_t name = (name##_t)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }

typedef Component (*fmi2Instantiate_t)(const char *, int, const char *, const char *,
                                       const Callbacks *, int, int);
typedef int (*fmi2SetupExperiment_t)(Component, int, double, double, int, double);
typedef int (*fmi2EnterInitializationMode_t)(Component);
typedef int (*fmi2ExitInitializationMode_t)(Component);
typedef int (*fmi2SetReal_t)(Component, const VR *, size_t, const double *);
typedef int (*fmi2GetReal_t)(Component, const VR *, size_t, double *);
typedef int (*fmi2DoStep_t)(Component, double, double, int);
typedef void (*fmi2FreeInstance_t)(Component);

int main(int argc, char **argv) {
    if (argc != 8) {
        fprintf(stderr, "usage: %s BINARY GUID RESOURCE_URI VR_IN VR_OUT N H\n", argv[0]);
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal) LOAD(fmi2GetReal) LOAD(fmi2DoStep)
    LOAD(fmi2FreeInstance)
    Callbacks cb = {quiet, calloc, free, NULL, NULL};
    Component c = fmi2Instantiate("bench", 1, argv[2], argv[3], &cb, 0, 0);
    if (!c) { fprintf(stderr, "instantiate failed\n"); return 2; }
    fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
    fmi2EnterInitializationMode(c);
    fmi2ExitInitializationMode(c);
    VR in = (VR)atoi(argv[4]), out = (VR)atoi(argv[5]);
    long n = atol(argv[6]);
    double h = atof(argv[7]), t = 0.0, x = 1e-5, y = 0.0, best = 1e30;
    for (int rep = 0; rep < 5; rep++) {
        double t0 = now();
        for (long k = 0; k < n; k++) {
            fmi2SetReal(c, &in, 1, &x);
            if (fmi2DoStep(c, t, h, 1) > 1) { fprintf(stderr, "doStep failed\n"); return 1; }
            fmi2GetReal(c, &out, 1, &y);
            t += h;
        }
        double dt = (now() - t0) / n;
        if (dt < best) best = dt;
    }
    printf("%.1f\n", best * 1e9);
    fmi2FreeInstance(c);
    return y != y;  /* NaN output: failure */
}
