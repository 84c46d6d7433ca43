/* A Model Exchange FMU for the import tests: a first-order lag with an input and direct
   feedthrough. State x (m), input u (m), outputs y = x (no feedthrough) and
   e = u - x (feedthrough from u), der(x) = (u - x)/T. An input beyond uMax is refused by
   fmi2GetDerivatives with fmi2Error and a logged message (the error path).
   Plain C, FMI 2.0 types declared here (only what the functions need). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef int fmi2Status; /* 0 OK, 3 Error */
typedef struct {
    fmi2Boolean newDiscreteStatesNeeded, terminateSimulation,
        nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged,
        nextEventTimeDefined;
    fmi2Real nextEventTime;
} fmi2EventInfo;
typedef void (*Logger)(void *env, fmi2String name, fmi2Status s, fmi2String cat, fmi2String msg, ...);
typedef struct { Logger logger; void *alloc, *free, *step; void *env; } Callbacks;

/* value references: 0 x, 1 der(x), 2 u, 3 y, 4 e, 5 T, 6 uMax */
typedef struct { double t, x, u, T, uMax; Logger log; void *env; char name[64]; } Lag;

#define EXPORT __attribute__((visibility("default")))
#define L ((Lag *)c)

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return 0; }
EXPORT fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String res,
                                     const void *callbacks, fmi2Boolean visible, fmi2Boolean logging) {
    if (type != 0) return NULL;
    Lag *l = calloc(1, sizeof(Lag));
    if (!l) return NULL;
    l->T = 0.5; l->uMax = 1e6;
    if (callbacks) { l->log = ((const Callbacks *)callbacks)->logger; l->env = ((const Callbacks *)callbacks)->env; }
    snprintf(l->name, sizeof l->name, "%s", name ? name : "");
    return l;
}
EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real stop) { L->t = t0; return 0; }
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return 0; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { L->x = 0; return 0; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return 0; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { L->x = 0; return 0; }

static double value(Lag *l, fmi2ValueReference r) {
    switch (r) {
    case 0: case 3: return l->x;
    case 1: return (l->u - l->x) / l->T;
    case 2: return l->u;
    case 4: return l->u - l->x;
    case 5: return l->T;
    default: return l->uMax;
    }
}
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] > 6) return 3; v[i] = value(L, vr[i]); }
    return 0;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 2) L->u = v[i]; else if (vr[i] == 5) L->T = v[i]; else if (vr[i] == 6) L->uMax = v[i]; else return 3;
    }
    return 0;
}
#define UNSUPPORTED(decl) EXPORT fmi2Status decl { return 3; }
UNSUPPORTED(fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]))
UNSUPPORTED(fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]))
UNSUPPORTED(fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]))
UNSUPPORTED(fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]))
UNSUPPORTED(fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]))
UNSUPPORTED(fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]))
UNSUPPORTED(fmi2GetFMUstate(fmi2Component c, void **s))
UNSUPPORTED(fmi2SetFMUstate(fmi2Component c, void *s))
UNSUPPORTED(fmi2FreeFMUstate(fmi2Component c, void **s))
UNSUPPORTED(fmi2SerializedFMUstateSize(fmi2Component c, void *s, size_t *n))
UNSUPPORTED(fmi2SerializeFMUstate(fmi2Component c, void *s, char b[], size_t n))
UNSUPPORTED(fmi2DeSerializeFMUstate(fmi2Component c, const char b[], size_t n, void **s))
UNSUPPORTED(fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
            const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]))

EXPORT fmi2Status fmi2EnterEventMode(fmi2Component c) { return 0; }
EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    memset(info, 0, sizeof *info);
    return 0;
}
EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return 0; }
EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean nosave, fmi2Boolean *enter, fmi2Boolean *term) {
    *enter = 0; *term = 0; return 0;
}
EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { L->t = t; return 0; }
EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    if (n != 1) return 3;
    L->x = x[0]; return 0;
}
EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    if (n != 1) return 3;
    x[0] = L->x; return 0;
}
EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real d[], size_t n) {
    if (n != 1) return 3;
    if (!(L->u <= L->uMax)) {
        /* A printf-style message: the importer's logger formats it. */
        if (L->log) L->log(L->env, L->name, 3, "logStatusError", "input u = %g exceeds uMax = %g", L->u, L->uMax);
        return 3;
    }
    d[0] = value(L, 1); return 0;
}
EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) { return n == 0 ? 0 : 3; }
EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    for (size_t i = 0; i < n; i++) x[i] = 1;
    return 0;
}
