/* Test FMUs that fail the way foreign C code fails, for the isolation tests: one source,
   compiled with -DFAULT=n into one FMU per defect (Co-Simulation and Model Exchange).
   The model is a first-order lag x' = k (u - x), x(0) = 1, output y = x; Co-Simulation
   steps it with the exact solution. From t = failAt (a parameter, 0.5 s unless set)
   on, or at initialisation:
     FAULT 0  none (the reference the others are compared with)
     FAULT 1  fmi2DoStep dereferences a bad pointer (SIGSEGV)
     FAULT 2  fmi2ExitInitializationMode calls abort()
     FAULT 3  fmi2GetDerivatives loops forever
     FAULT 4  fmi2GetReal writes 8 values past the end of the caller's buffer
     FAULT 5  fmi2DoStep calls exit(3)
   Each logs a message just before it fails. FMU state get/set and serialisation are
   supported; -DSTATE_FAULT=n breaks serialisation instead:
     STATE_FAULT 1  fmi2SerializedFMUstateSize reports 1 TiB
     STATE_FAULT 2  fmi2SerializeFMUstate writes 8 bytes past the size it reported
   Plain C, the FMI 2.0 types declared here. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef FAULT
#define FAULT 0
#endif
#ifndef STATE_FAULT
#define STATE_FAULT 0
#endif

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef char fmi2Byte;
typedef int fmi2Status; /* 0 OK, 2 Discard, 3 Error */
typedef struct {
    fmi2Boolean newDiscreteStatesNeeded, terminateSimulation,
        nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged,
        nextEventTimeDefined;
    fmi2Real nextEventTime;
} fmi2EventInfo;
typedef void (*Logger)(void *env, fmi2String name, fmi2Status s, fmi2String cat, fmi2String msg, ...);
typedef struct { Logger logger; void *alloc, *free, *step; void *env; } Callbacks;

/* value references: 0 x, 1 der(x), 2 u, 3 y, 4 k, 5 failAt */
typedef struct { double t, x, u, k, failAt; } Values;
typedef struct { Values v; Logger log; void *env; char name[64]; } Lag;

#define EXPORT __attribute__((visibility("default")))
#define L ((Lag *)c)
#define FAILING(l) ((l)->v.t >= (l)->v.failAt - 1e-9)

static void say(Lag *l, const char *what) {
    char buf[160];
    snprintf(buf, sizeof buf, "%s at t = %g s", what, l->v.t);
    if (l->log) l->log(l->env, l->name, 0, "logAll", "%s", buf);
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return 0; }
EXPORT fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String res,
                                     const void *callbacks, fmi2Boolean visible, fmi2Boolean logging) {
    Lag *l = calloc(1, sizeof(Lag));
    if (!l) return NULL;
    l->v.k = 2.0; l->v.x = 1.0; l->v.failAt = 0.5;
    if (callbacks) { l->log = ((const Callbacks *)callbacks)->logger; l->env = ((const Callbacks *)callbacks)->env; }
    snprintf(l->name, sizeof l->name, "%s", name ? name : "");
    return l;
}
EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real stop) { L->v.t = t0; return 0; }
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return 0; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    if (FAULT == 2) { say(L, "giving up in fmi2ExitInitializationMode"); abort(); }
    return 0;
}
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return 0; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { L->v.x = 1.0; L->v.t = 0; return 0; }

static double value(Lag *l, fmi2ValueReference r) {
    switch (r) {
    case 0: case 3: return l->v.x;
    case 1: return l->v.k * (l->v.u - l->v.x);
    case 2: return l->v.u;
    case 4: return l->v.k;
    default: return l->v.failAt;
    }
}
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) v[i] = value(L, vr[i]);
    if (FAULT == 4 && FAILING(L)) {
        say(L, "fmi2GetReal writes past the buffer");
        for (size_t i = n; i < n + 8; i++) v[i] = 1e300;
    }
    return 0;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 2) L->v.u = v[i];
        else if (vr[i] == 4) L->v.k = v[i];
        else if (vr[i] == 5) L->v.failAt = v[i];
        else return 3;
    }
    return 0;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) { return n ? 3 : 0; }
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return n ? 3 : 0; }
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? 3 : 0; }
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { return n ? 3 : 0; }
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n ? 3 : 0; }
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n ? 3 : 0; }

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    if (!*s) *s = malloc(sizeof(Values));
    if (!*s) return 3;
    memcpy(*s, &L->v, sizeof(Values));
    return 0;
}
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { memcpy(&L->v, s, sizeof(Values)); return 0; }
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { free(*s); *s = NULL; return 0; }
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    *n = STATE_FAULT == 1 ? (size_t)1 << 40 : sizeof(Values);
    return 0;
}
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    if (n != sizeof(Values)) return 3;
    memcpy(b, s, n);
    if (STATE_FAULT == 2) memset(b + n, 0x11, 8);
    return 0;
}
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    if (n != sizeof(Values)) return 3;
    *s = malloc(n);
    if (!*s) return 3;
    memcpy(*s, b, n);
    return 0;
}
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                               const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) { return 3; }

/* Co-Simulation */
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) { return 3; }
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) { return 3; }
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet) {
    L->v.t = t;
    if (FAULT == 1 && FAILING(L)) {
        say(L, "fmi2DoStep follows a bad pointer");
        volatile uintptr_t bad = 8; /* opaque to the compiler: the store is made */
        *(int *)bad = 1;
    }
    if (FAULT == 5 && FAILING(L)) { say(L, "fmi2DoStep exits the process"); exit(3); }
    L->v.x = L->v.u + (L->v.x - L->v.u) * exp(-L->v.k * h);
    L->v.t = t + h;
    return 0;
}
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return 3; }
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, int k, fmi2Status *v) { return 3; }
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, int k, fmi2Real *v) { return 3; }
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, int k, fmi2Integer *v) { return 3; }
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, int k, fmi2Boolean *v) { return 3; }
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, int k, fmi2String *v) { return 3; }

/* Model Exchange */
EXPORT fmi2Status fmi2EnterEventMode(fmi2Component c) { return 0; }
EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e) { memset(e, 0, sizeof *e); return 0; }
EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return 0; }
EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean nsp, fmi2Boolean *enter, fmi2Boolean *term) { *enter = 0; *term = 0; return 0; }
EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { L->v.t = t; return 0; }
EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) { if (n != 1) return 3; L->v.x = x[0]; return 0; }
EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
    if (n != 1) return 3;
    if (FAULT == 3 && FAILING(L)) {
        say(L, "fmi2GetDerivatives loops forever");
        volatile int spin = 1;
        while (spin) {}
    }
    dx[0] = L->v.k * (L->v.u - L->v.x);
    return 0;
}
EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) { return n ? 3 : 0; }
EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) { if (n != 1) return 3; x[0] = L->v.x; return 0; }
EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) { if (n != 1) return 3; x[0] = 1; return 0; }
