/* A Model Exchange FMU for the import tests: a ball dropped from h0 bouncing with
   restitution e, states h (m) and v (m/s), event indicator h. Closed form: first impact
   at sqrt(2 h0/g), each flight after an impact at speed w lasting 2 w / g, w -> e w.
   Plain C, FMI 2.0 types declared here (only what the functions need). */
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

/* value references: 0 h, 1 v, 2 der(h), 3 der(v), 4 g, 5 e, 6 h0 */
typedef struct { double t, h, v, g, e, h0; int resting; } Ball;

#define EXPORT __attribute__((visibility("default")))
#define B ((Ball *)c)

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return 0; }
EXPORT fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String res,
                                     const void *callbacks, fmi2Boolean visible, fmi2Boolean logging) {
    if (type != 0) return NULL;
    Ball *b = calloc(1, sizeof(Ball));
    if (b) { b->g = 9.81; b->e = 0.7; b->h0 = 1.0; }
    return b;
}
EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real stop) { B->t = t0; return 0; }
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return 0; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { B->h = B->h0; B->v = 0; return 0; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return 0; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { return 0; }

static double value(Ball *b, fmi2ValueReference r) {
    switch (r) {
    case 0: return b->h;
    case 1: return b->v;
    case 2: return b->resting ? 0 : b->v;
    case 3: return b->resting ? 0 : -b->g;
    case 4: return b->g;
    case 5: return b->e;
    default: return b->h0;
    }
}
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] > 6) return 3; v[i] = value(B, vr[i]); }
    return 0;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 4) B->g = v[i]; else if (vr[i] == 5) B->e = v[i]; else if (vr[i] == 6) B->h0 = v[i]; else return 3;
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
    if (!B->resting && B->h <= 0 && B->v < 0) {
        B->h = 0;
        B->v = -B->e * B->v;
        if (B->v < 1e-3) { B->v = 0; B->resting = 1; }
        info->valuesOfContinuousStatesChanged = 1;
    }
    return 0;
}
EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return 0; }
EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean nosave, fmi2Boolean *enter, fmi2Boolean *term) {
    *enter = 0; *term = 0; return 0;
}
EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { B->t = t; return 0; }
EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    if (n != 2) return 3;
    B->h = x[0]; B->v = x[1]; return 0;
}
EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    if (n != 2) return 3;
    x[0] = B->h; x[1] = B->v; return 0;
}
EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real d[], size_t n) {
    if (n != 2) return 3;
    d[0] = value(B, 2); d[1] = value(B, 3); return 0;
}
EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) {
    if (n != 1) return 3;
    z[0] = B->resting ? 1 : B->h; return 0;
}
EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    for (size_t i = 0; i < n; i++) x[i] = 1; return 0;
}
