/*
 * The FMI 2.0 type guard of the rover-cosim FMUs (compiled by build-fmus, one per FMU).
 *
 * pythonfmu gives Python no way to answer fmi2Error: a normal return is fmi2OK
 * and any exception becomes fmi2Fatal. This library is the FMU's binary; it
 * loads pythonfmu's (MODEL_IDENTIFIER "_pythonfmu.so", beside it) and passes
 * every call through, except a get or set naming an unknown value reference or
 * a variable of another type: that is logged, naming the variable, and
 * answered with fmi2Error without reaching Python. The variable table
 * (guard_variables.h: value reference, type, name, sorted by value reference)
 * is generated from the FMU's model description.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <libgen.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

typedef struct {
    fmi2ValueReference vr;
    char type; /* R, I, B, S */
    const char *name;
} GuardVariable;

#include "guard_variables.h"

#define STR_(x) #x
#define STR(x) STR_(x)

typedef struct {
    fmi2Component inner;
    const fmi2CallbackFunctions *callbacks;
    char *name;
} Guard;

static struct {
    int loaded;
    fmi2SetDebugLoggingTYPE *SetDebugLogging;
    fmi2InstantiateTYPE *Instantiate;
    fmi2FreeInstanceTYPE *FreeInstance;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2TerminateTYPE *Terminate;
    fmi2ResetTYPE *Reset;
    fmi2GetRealTYPE *GetReal;
    fmi2GetIntegerTYPE *GetInteger;
    fmi2GetBooleanTYPE *GetBoolean;
    fmi2GetStringTYPE *GetString;
    fmi2SetRealTYPE *SetReal;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2SetBooleanTYPE *SetBoolean;
    fmi2SetStringTYPE *SetString;
    fmi2GetFMUstateTYPE *GetFMUstate;
    fmi2SetFMUstateTYPE *SetFMUstate;
    fmi2FreeFMUstateTYPE *FreeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *SerializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *SerializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *DeSerializeFMUstate;
    fmi2GetDirectionalDerivativeTYPE *GetDirectionalDerivative;
    fmi2SetRealInputDerivativesTYPE *SetRealInputDerivatives;
    fmi2GetRealOutputDerivativesTYPE *GetRealOutputDerivatives;
    fmi2DoStepTYPE *DoStep;
    fmi2CancelStepTYPE *CancelStep;
    fmi2GetStatusTYPE *GetStatus;
    fmi2GetRealStatusTYPE *GetRealStatus;
    fmi2GetIntegerStatusTYPE *GetIntegerStatus;
    fmi2GetBooleanStatusTYPE *GetBooleanStatus;
    fmi2GetStringStatusTYPE *GetStringStatus;
} lib;

/* The message is the logger's format, its '%' doubled: hosts that cannot format (ctypes callbacks) show it as it is. */
static void say(const fmi2CallbackFunctions *callbacks, const char *name, const char *message) {
    char format[1024];
    size_t j = 0;
    for (size_t i = 0; message[i] != '\0' && j + 2 < sizeof format; i++) {
        if (message[i] == '%')
            format[j++] = '%';
        format[j++] = message[i];
    }
    format[j] = '\0';
    if (callbacks != NULL && callbacks->logger != NULL)
        callbacks->logger(callbacks->componentEnvironment, name, fmi2Error, "logStatusError", format);
}

/* Loads pythonfmu's library beside this one; on failure the reason is in `why`. */
static int load(char *why, size_t size) {
    if (lib.loaded)
        return 1;
    Dl_info info;
    if (dladdr((void *)&fmi2Instantiate, &info) == 0 || info.dli_fname == NULL) {
        snprintf(why, size, "cannot find the path of the FMU's binary");
        return 0;
    }
    char *own = strdup(info.dli_fname);
    char path[4096];
    snprintf(path, sizeof path, "%s/%s_pythonfmu.so", dirname(own), STR(MODEL_IDENTIFIER));
    free(own);
    void *handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (handle == NULL) {
        snprintf(why, size, "cannot load %s: %s", path, dlerror());
        return 0;
    }
#define BIND(f)                                                                       \
    if ((*(void **)&lib.f = dlsym(handle, "fmi2" #f)) == NULL) {                      \
        snprintf(why, size, "%s has no fmi2" #f, path);                               \
        return 0;                                                                     \
    }
    BIND(SetDebugLogging) BIND(Instantiate) BIND(FreeInstance) BIND(SetupExperiment)
    BIND(EnterInitializationMode) BIND(ExitInitializationMode) BIND(Terminate) BIND(Reset)
    BIND(GetReal) BIND(GetInteger) BIND(GetBoolean) BIND(GetString)
    BIND(SetReal) BIND(SetInteger) BIND(SetBoolean) BIND(SetString)
    BIND(GetFMUstate) BIND(SetFMUstate) BIND(FreeFMUstate) BIND(SerializedFMUstateSize)
    BIND(SerializeFMUstate) BIND(DeSerializeFMUstate) BIND(GetDirectionalDerivative)
    BIND(SetRealInputDerivatives) BIND(GetRealOutputDerivatives) BIND(DoStep) BIND(CancelStep)
    BIND(GetStatus) BIND(GetRealStatus) BIND(GetIntegerStatus) BIND(GetBooleanStatus) BIND(GetStringStatus)
#undef BIND
    lib.loaded = 1;
    return 1;
}

static const GuardVariable *find(fmi2ValueReference vr) {
    size_t lo = 0, hi = sizeof VARIABLES / sizeof VARIABLES[0];
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (VARIABLES[mid].vr < vr)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < sizeof VARIABLES / sizeof VARIABLES[0] && VARIABLES[lo].vr == vr ? &VARIABLES[lo] : NULL;
}

static const char *type_name(char type) {
    switch (type) {
    case 'R': return "Real";
    case 'I': return "Integer";
    case 'B': return "Boolean";
    default: return "String";
    }
}

/* Whether every value reference names a variable of `type`; logs each one that does not. */
static int typed(const Guard *g, const char *call, char type, const fmi2ValueReference vr[], size_t nvr) {
    int ok = 1;
    char message[512];
    for (size_t i = 0; i < nvr; i++) {
        const GuardVariable *v = find(vr[i]);
        if (v != NULL && v->type == type)
            continue;
        if (v == NULL)
            snprintf(message, sizeof message, "%s: %s: value reference %u is no variable of this FMU, not %s", g->name, call,
                     (unsigned)vr[i], type_name(type));
        else
            snprintf(message, sizeof message, "%s: %s: '%s' is of type %s, not %s", g->name, call, v->name, type_name(v->type),
                     type_name(type));
        say(g->callbacks, g->name, message);
        ok = 0;
    }
    return ok;
}

#define GUARD(c) Guard *g = (Guard *)(c); if (g == NULL) return fmi2Error

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID, fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    char why[4300];
    const char *name = instanceName != NULL ? instanceName : "";
    if (!load(why, sizeof why)) {
        say(functions, name, why);
        return NULL;
    }
    fmi2Component inner = lib.Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn);
    if (inner == NULL)
        return NULL;
    Guard *g = calloc(1, sizeof *g);
    char *copy = strdup(name);
    if (g == NULL || copy == NULL) {
        free(g);
        free(copy);
        lib.FreeInstance(inner);
        say(functions, name, "out of memory");
        return NULL;
    }
    g->inner = inner;
    g->callbacks = functions;
    g->name = copy;
    return g;
}

void fmi2FreeInstance(fmi2Component c) {
    Guard *g = (Guard *)c;
    if (g == NULL)
        return;
    lib.FreeInstance(g->inner);
    free(g->name);
    free(g);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[]) {
    GUARD(c);
    return lib.SetDebugLogging(g->inner, loggingOn, nCategories, categories);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    GUARD(c);
    return lib.SetupExperiment(g->inner, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { GUARD(c); return lib.EnterInitializationMode(g->inner); }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { GUARD(c); return lib.ExitInitializationMode(g->inner); }
fmi2Status fmi2Terminate(fmi2Component c) { GUARD(c); return lib.Terminate(g->inner); }
fmi2Status fmi2Reset(fmi2Component c) { GUARD(c); return lib.Reset(g->inner); }

#define ACCESS(Direction, Kind, code, ValueType)                                                          \
    fmi2Status fmi2##Direction##Kind(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, ValueType value) { \
        GUARD(c);                                                                                         \
        if (nvr > 0 && vr == NULL)                                                                        \
            return fmi2Error;                                                                             \
        if (!typed(g, "fmi2" #Direction #Kind, code, vr, nvr))                                            \
            return fmi2Error;                                                                             \
        return lib.Direction##Kind(g->inner, vr, nvr, value);                                             \
    }
ACCESS(Get, Real, 'R', fmi2Real *)
ACCESS(Get, Integer, 'I', fmi2Integer *)
ACCESS(Get, Boolean, 'B', fmi2Boolean *)
ACCESS(Get, String, 'S', fmi2String *)
ACCESS(Set, Real, 'R', const fmi2Real *)
ACCESS(Set, Integer, 'I', const fmi2Integer *)
ACCESS(Set, Boolean, 'B', const fmi2Boolean *)
ACCESS(Set, String, 'S', const fmi2String *)
#undef ACCESS

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) { GUARD(c); return lib.GetFMUstate(g->inner, state); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) { GUARD(c); return lib.SetFMUstate(g->inner, state); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) { GUARD(c); return lib.FreeFMUstate(g->inner, state); }

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    GUARD(c);
    return lib.SerializedFMUstateSize(g->inner, state, size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte serialized[], size_t size) {
    GUARD(c);
    return lib.SerializeFMUstate(g->inner, state, serialized, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serialized[], size_t size, fmi2FMUstate *state) {
    GUARD(c);
    return lib.DeSerializeFMUstate(g->inner, serialized, size, state);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknowns[], size_t nUnknown,
                                        const fmi2ValueReference knowns[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    GUARD(c);
    return lib.GetDirectionalDerivative(g->inner, unknowns, nUnknown, knowns, nKnown, dvKnown, dvUnknown);
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    GUARD(c);
    return lib.SetRealInputDerivatives(g->inner, vr, nvr, order, value);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    GUARD(c);
    return lib.GetRealOutputDerivatives(g->inner, vr, nvr, order, value);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    GUARD(c);
    return lib.DoStep(g->inner, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint);
}

fmi2Status fmi2CancelStep(fmi2Component c) { GUARD(c); return lib.CancelStep(g->inner); }

#define STATUS(Kind, ValueType)                                                             \
    fmi2Status fmi2Get##Kind(fmi2Component c, const fmi2StatusKind s, ValueType *value) {  \
        GUARD(c);                                                                           \
        return lib.Get##Kind(g->inner, s, value);                                           \
    }
STATUS(Status, fmi2Status)
STATUS(RealStatus, fmi2Real)
STATUS(IntegerStatus, fmi2Integer)
STATUS(BooleanStatus, fmi2Boolean)
STATUS(StringStatus, fmi2String)
#undef STATUS
