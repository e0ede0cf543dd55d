/* A minimal FMI 3.0 importer for running the FMUs' libraries under valgrind (test_fmu_robust.py):
 * instantiates, initialises, steps a few windows with inputs, gets outputs, gets / serialises /
 * deserialises / sets / frees FMU states, makes a few refused calls (error paths and logging),
 * terminates and frees. Exit status: 0 when every call that must succeed did.
 *
 *   fmu_valgrind_driver LIB RESOURCES TOKEN OUT_VR STEP IN_VR:SIZE:VALUE... [BIN_VR:SIZE...]
 *
 * OUT_VR: a Float64 output sized by n_edges or n_nodes ("7:e" / "7:n"); STEP: "dt:VR" (the
 * solid's dt output) or a step in seconds; each input: value reference, size "e" / "n" and the
 * value it is set to; a Boolean input ("B13:e") is set true everywhere. Built against the vendored headers in fmu/core/c/. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#define LOAD(name)                                                      \
    name##TYPE *name = (name##TYPE *)dlsym(lib, #name);                 \
    if (!name) {                                                        \
        fprintf(stderr, "missing symbol %s\n", #name);                  \
        return 2;                                                       \
    }
#define MUST(call)                                                      \
    do {                                                                \
        fmi3Status s_ = (call);                                         \
        if (s_ != fmi3OK) {                                             \
            fprintf(stderr, "%s:%d: %s returned %d\n", __FILE__,       \
                    __LINE__, #call, (int)s_);                          \
            return 1;                                                   \
        }                                                               \
    } while (0)
#define REFUSED(call)                                                   \
    do {                                                                \
        if ((call) != fmi3Error) {                                      \
            fprintf(stderr, "%s:%d: %s was not refused\n", __FILE__,   \
                    __LINE__, #call);                                   \
            return 1;                                                   \
        }                                                               \
    } while (0)

static int logged = 0;
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message) {
    (void)env;
    (void)status;
    (void)category;
    logged += message != NULL && strlen(message) > 0;
}

int main(int argc, char **argv) {
    if (argc < 6) {
        fprintf(stderr, "usage: %s LIB RESOURCES TOKEN OUT_VR STEP IN_VR:SIZE:VALUE...\n", argv[0]);
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 2;
    }
    LOAD(fmi3InstantiateCoSimulation)
    LOAD(fmi3EnterInitializationMode)
    LOAD(fmi3ExitInitializationMode)
    LOAD(fmi3GetUInt64)
    LOAD(fmi3GetFloat64)
    LOAD(fmi3SetFloat64)
    LOAD(fmi3SetBoolean)
    LOAD(fmi3DoStep)
    LOAD(fmi3GetFMUState)
    LOAD(fmi3SetFMUState)
    LOAD(fmi3FreeFMUState)
    LOAD(fmi3SerializedFMUStateSize)
    LOAD(fmi3SerializeFMUState)
    LOAD(fmi3DeserializeFMUState)
    LOAD(fmi3GetString)
    LOAD(fmi3Terminate)
    LOAD(fmi3FreeInstance)
    LOAD(fmi3Reset)

    fmi3Instance inst = fmi3InstantiateCoSimulation("valgrind", argv[3], argv[2], fmi3False,
                                                     fmi3True, fmi3False, fmi3False, NULL, 0,
                                                     NULL, logger, NULL);
    if (!inst) {
        fprintf(stderr, "instantiation failed\n");
        return 1;
    }
    MUST(fmi3EnterInitializationMode(inst, fmi3False, 0.0, 0.0, fmi3False, 0.0));
    const fmi3ValueReference size_vrs[2] = {1, 2}; /* n_edges, n_nodes */
    fmi3UInt64 sizes[2];
    MUST(fmi3GetUInt64(inst, size_vrs, 2, sizes, 2));
    MUST(fmi3ExitInitializationMode(inst));
    fmi3String scene = NULL;
    const fmi3ValueReference scene_vr = 3;
    MUST(fmi3GetString(inst, &scene_vr, 1, &scene, 1));
    if (!scene || !*scene) {
        fprintf(stderr, "empty scene parameter\n");
        return 1;
    }

    fmi3ValueReference out_vr = (fmi3ValueReference)atoi(argv[4]);
    size_t n_out = strchr(argv[4], 'e') ? sizes[0] : sizes[1];
    double *out = calloc(n_out, sizeof(double));
    size_t n_max = sizes[0] > sizes[1] ? sizes[0] : sizes[1];
    double *in = calloc(n_max, sizeof(double));

    double t = 0.0;
    for (int window = 0; window < 4; window++) {
        for (int a = 6; a < argc; a++) {
            unsigned vr;
            char kind;
            double value;
            if (argv[a][0] == 'B') { /* a Boolean input, set true everywhere */
                if (sscanf(argv[a], "B%u:%c", &vr, &kind) != 2) {
                    fprintf(stderr, "bad input argument %s\n", argv[a]);
                    return 2;
                }
                size_t n = kind == 'e' ? sizes[0] : sizes[1];
                fmi3Boolean *b = malloc(n * sizeof(fmi3Boolean));
                for (size_t i = 0; i < n; i++) b[i] = fmi3True;
                fmi3ValueReference v = vr;
                fmi3Status s = fmi3SetBoolean(inst, &v, 1, b, n);
                free(b);
                MUST(s);
                continue;
            }
            if (sscanf(argv[a], "%u:%c:%lf", &vr, &kind, &value) != 3) {
                fprintf(stderr, "bad input argument %s\n", argv[a]);
                return 2;
            }
            size_t n = kind == 'e' ? sizes[0] : sizes[1];
            for (size_t i = 0; i < n; i++) in[i] = value;
            fmi3ValueReference v = vr;
            MUST(fmi3SetFloat64(inst, &v, 1, in, n));
        }
        double h;
        if (strncmp(argv[5], "dt:", 3) == 0) {
            fmi3ValueReference dt_vr = (fmi3ValueReference)atoi(argv[5] + 3);
            double dt;
            MUST(fmi3GetFloat64(inst, &dt_vr, 1, &dt, 1));
            h = 5 * dt;
        } else {
            h = atof(argv[5]);
        }
        /* Save, step, roll back and step again (the implicit coupling's use of the state). */
        fmi3FMUState saved = NULL;
        MUST(fmi3GetFMUState(inst, &saved));
        fmi3Boolean event = fmi3False, stop = fmi3False, early = fmi3False;
        fmi3Float64 last = 0.0;
        MUST(fmi3DoStep(inst, t, h, fmi3False, &event, &stop, &early, &last));
        MUST(fmi3GetFloat64(inst, &out_vr, 1, out, n_out));
        size_t size = 0;
        MUST(fmi3SerializedFMUStateSize(inst, saved, &size));
        fmi3Byte *bytes = malloc(size);
        MUST(fmi3SerializeFMUState(inst, saved, bytes, size));
        fmi3FMUState copy = NULL;
        MUST(fmi3DeserializeFMUState(inst, bytes, size, &copy));
        MUST(fmi3SetFMUState(inst, copy));
        MUST(fmi3DoStep(inst, t, h, fmi3False, &event, &stop, &early, &last));
        MUST(fmi3FreeFMUState(inst, &copy));
        MUST(fmi3FreeFMUState(inst, &saved));
        /* Error paths: a truncated state, a wrong time, an unknown variable. */
        fmi3FMUState none = NULL;
        REFUSED(fmi3DeserializeFMUState(inst, bytes, size / 2, &none));
        REFUSED(fmi3DoStep(inst, t + 1.0, h, fmi3False, &event, &stop, &early, &last));
        fmi3ValueReference unknown = 9999;
        REFUSED(fmi3GetFloat64(inst, &unknown, 1, out, 1));
        free(bytes);
        t += h;
    }
    MUST(fmi3Terminate(inst));
    MUST(fmi3Reset(inst));
    fmi3FreeInstance(inst);
    free(out);
    free(in);
    printf("windows 4, n_edges %llu, n_nodes %llu, messages logged %d\n",
           (unsigned long long)sizes[0], (unsigned long long)sizes[1], logged);
    /* No dlclose: unloading a Rust library with live thread-locals is not supported. */
    return 0;
}
