/* A trivial FMI 2.0 co-simulation binary for bench/c-master only (never
 * shipped): it keeps the values set on it, returns them on get, and each
 * doStep copies the first 16 value slots to the next 16 — the least work an
 * FMU that moves data can do. Built with the same compiler flags as the
 * master (-O3), it is the floor our FMUs are compared with.
 *
 * Types are spelled out (no FMI headers needed): fmi2Component is a pointer,
 * fmi2Status, fmi2Boolean and enum arguments are int, fmi2ValueReference is
 * unsigned int, fmi2Real is double.
 */
#include <stdlib.h>
#include <string.h>

#define OK 0
#define EXPORT __attribute__((visibility("default")))
#define SLOTS 1024

typedef unsigned int VR;
typedef struct {
    double real[SLOTS];
    int integer[SLOTS];
} Trivial;
typedef Trivial *C;

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT int fmi2SetDebugLogging(C c, int on, size_t n, const char *const cats[]) { return OK; }
EXPORT C fmi2Instantiate(const char *name, int type, const char *guid, const char *resources,
                         const void *callbacks, int visible, int logging) { return calloc(1, sizeof(Trivial)); }
EXPORT void fmi2FreeInstance(C c) { free(c); }
EXPORT int fmi2SetupExperiment(C c, int tol_defined, double tol, double start, int stop_defined, double stop) { return OK; }
EXPORT int fmi2EnterInitializationMode(C c) { return OK; }
EXPORT int fmi2ExitInitializationMode(C c) { return OK; }
EXPORT int fmi2Terminate(C c) { return OK; }
EXPORT int fmi2Reset(C c) { memset(c, 0, sizeof(Trivial)); return OK; }
EXPORT int fmi2GetReal(C c, const VR vr[], size_t n, double v[]) {
    for (size_t i = 0; i < n; i++) v[i] = c->real[vr[i] % SLOTS];
    return OK;
}
EXPORT int fmi2GetInteger(C c, const VR vr[], size_t n, int v[]) {
    for (size_t i = 0; i < n; i++) v[i] = c->integer[vr[i] % SLOTS];
    return OK;
}
EXPORT int fmi2GetBoolean(C c, const VR vr[], size_t n, int v[]) { return fmi2GetInteger(c, vr, n, v); }
EXPORT int fmi2GetString(C c, const VR vr[], size_t n, const char *v[]) {
    for (size_t i = 0; i < n; i++) v[i] = "";
    return OK;
}
EXPORT int fmi2SetReal(C c, const VR vr[], size_t n, const double v[]) {
    for (size_t i = 0; i < n; i++) c->real[vr[i] % SLOTS] = v[i];
    return OK;
}
EXPORT int fmi2SetInteger(C c, const VR vr[], size_t n, const int v[]) {
    for (size_t i = 0; i < n; i++) c->integer[vr[i] % SLOTS] = v[i];
    return OK;
}
EXPORT int fmi2SetBoolean(C c, const VR vr[], size_t n, const int v[]) { return fmi2SetInteger(c, vr, n, v); }
EXPORT int fmi2SetString(C c, const VR vr[], size_t n, const char *const v[]) { return OK; }
EXPORT int fmi2GetFMUstate(C c, void **s) { return 3; }
EXPORT int fmi2SetFMUstate(C c, void *s) { return 3; }
EXPORT int fmi2FreeFMUstate(C c, void **s) { return 3; }
EXPORT int fmi2SerializedFMUstateSize(C c, void *s, size_t *size) { return 3; }
EXPORT int fmi2SerializeFMUstate(C c, void *s, char bytes[], size_t size) { return 3; }
EXPORT int fmi2DeSerializeFMUstate(C c, const char bytes[], size_t size, void **s) { return 3; }
EXPORT int fmi2GetDirectionalDerivative(C c, const VR u[], size_t nu, const VR z[], size_t nz,
                                        const double du[], double dz[]) { return 3; }
EXPORT int fmi2SetRealInputDerivatives(C c, const VR vr[], size_t n, const int order[], const double v[]) { return 3; }
EXPORT int fmi2GetRealOutputDerivatives(C c, const VR vr[], size_t n, const int order[], double v[]) { return 3; }
EXPORT int fmi2DoStep(C c, double t, double h, int no_prior) {
    memcpy(c->real + 16, c->real, 16 * sizeof(double));
    return OK;
}
EXPORT int fmi2CancelStep(C c) { return 3; }
EXPORT int fmi2GetStatus(C c, int kind, int *v) { return 3; }
EXPORT int fmi2GetRealStatus(C c, int kind, double *v) { return 3; }
EXPORT int fmi2GetIntegerStatus(C c, int kind, int *v) { return 3; }
EXPORT int fmi2GetBooleanStatus(C c, int kind, int *v) { return 3; }
EXPORT int fmi2GetStringStatus(C c, int kind, const char **v) { return 3; }
