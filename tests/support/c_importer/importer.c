/* A minimal FMI 2.0 co-simulation importer in C, as fmusim or the FMU Compliance Checker load an
 * FMU: dlopen the binary, instantiate, step, read one output. No Python in this process unless the
 * environment preloads it.
 *
 *   importer BINARY GUID RESOURCES_URI VR_IN VALUE_IN VR_OUT STEPS H
 *
 * prints the output after each step; exit 2 when the binary does not load (dlerror on stderr),
 * 1 when an FMI call fails. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env; (void)status; (void)category;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "%s: ", name);
    vfprintf(stderr, message, args);
    fprintf(stderr, "\n");
    va_end(args);
}

#define LOAD(type, name) type name = (type)dlsym(lib, #name); if (!name) { fprintf(stderr, "no %s\n", #name); return 2; }

int main(int argc, char **argv) {
    if (argc != 9) { fprintf(stderr, "usage: importer BINARY GUID URI VR_IN VALUE VR_OUT STEPS H\n"); return 2; }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    LOAD(fmi2InstantiateTYPE *, fmi2Instantiate)
    LOAD(fmi2SetupExperimentTYPE *, fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationModeTYPE *, fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationModeTYPE *, fmi2ExitInitializationMode)
    LOAD(fmi2SetRealTYPE *, fmi2SetReal)
    LOAD(fmi2GetRealTYPE *, fmi2GetReal)
    LOAD(fmi2DoStepTYPE *, fmi2DoStep)
    LOAD(fmi2TerminateTYPE *, fmi2Terminate)
    LOAD(fmi2FreeInstanceTYPE *, fmi2FreeInstance)
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("importer", fmi2CoSimulation, argv[2], argv[3], &callbacks, fmi2False, fmi2False);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 1; }
    fmi2ValueReference in = (fmi2ValueReference)atol(argv[4]), out = (fmi2ValueReference)atol(argv[6]);
    fmi2Real value = atof(argv[5]), h = atof(argv[8]), y = 0.0;
    int steps = atoi(argv[7]);
    if (fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning
        || fmi2EnterInitializationMode(c) > fmi2Warning || fmi2ExitInitializationMode(c) > fmi2Warning) return 1;
    for (int i = 0; i < steps; i++) {
        if (fmi2SetReal(c, &in, 1, &value) > fmi2Warning || fmi2DoStep(c, i * h, h, fmi2True) > fmi2Warning
            || fmi2GetReal(c, &out, 1, &y) > fmi2Warning) return 1;
        printf("%.17g\n", y);
    }
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    return 0;
}
