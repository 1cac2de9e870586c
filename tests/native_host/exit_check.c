/*
 * The plainest FMI 2 host: load one FMU's linux64 binary, instantiate, initialise, step
 * 1000 steps of 10 us, terminate, free, exit(0). A host that crashes at exit loses its own
 * results, so the exit status is the test (tests/test_pythonfmu_exit.py).
 *     exit_check UNZIPPED_FMU_DIR MODEL_IDENTIFIER GUID
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    (void)category;
    fprintf(stderr, "[%s %d] %s\n", name, (int)status, message);
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)(size_t)dlsym(lib, #name)

int main(int argc, char **argv) {
    char so[4096], resources[4096];
    void *lib;
    int k;
    if (argc != 4) {
        fprintf(stderr, "usage: %s UNZIPPED_FMU_DIR MODEL_IDENTIFIER GUID\n", argv[0]);
        return 2;
    }
    snprintf(so, sizeof so, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
    snprintf(resources, sizeof resources, "file://%s/resources", argv[1]);
    lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "%s\n", dlerror());
        return 3;
    }
    {
        LOAD(fmi2Instantiate);
        LOAD(fmi2SetupExperiment);
        LOAD(fmi2EnterInitializationMode);
        LOAD(fmi2ExitInitializationMode);
        LOAD(fmi2DoStep);
        LOAD(fmi2Terminate);
        LOAD(fmi2FreeInstance);
        fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
        fmi2Component c = fmi2Instantiate("check", fmi2CoSimulation, argv[3], resources, &cb,
                                          fmi2False, fmi2False);
        if (!c) return 4;
        if (fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning ||
            fmi2EnterInitializationMode(c) > fmi2Warning ||
            fmi2ExitInitializationMode(c) > fmi2Warning)
            return 5;
        for (k = 0; k < 1000; k++)
            if (fmi2DoStep(c, k * 1e-5, 1e-5, fmi2True) > fmi2Warning) return 6;
        fmi2Terminate(c);
        fmi2FreeInstance(c);
    }
    return 0;
}
