/* A C master with no language runtime: steps the ShakingTable and
 * DobController pair at Ts = 0.2 ms exactly as a co-simulation platform would,
 * and, in the same process and in alternating chunks, the same exchange on a
 * pair of trivial FMUs (trivial_fmu.c) and on each of our FMUs seated beside a
 * trivial one. One step:
 *   get the plant's 3 sensor outputs; set the controller's 4 inputs
 *   (acceleration_reference included, reference_source = external);
 *   get valve_command; set it on the plant; doStep both.
 * Prints one JSON object: the median nanoseconds per step of each pairing.
 *
 * usage: c-master STEPS CHUNKS TRIVIAL.so PLANT.so PLANT_GUID PLANT_URI
 *        CONTROLLER.so CONTROLLER_GUID CONTROLLER_URI
 *        S1 S2 S3 I1 I2 I3 IREF VALVE_OUT VALVE_IN SOURCE_VR SOURCE_EXTERNAL
 *        [TRIVIAL_GUID TRIVIAL_URI TRIVIAL_OUT TRIVIAL_IN TRIVIAL_INT]
 * (value references: the plant's sensors, the controller's inputs fed by them,
 * its reference input, its valve output, the plant's valve input, the
 * reference_source parameter and its `external` value; bench/c_master.py
 * reads them from the modelDescription.xml files). Without the optional five,
 * the trivial FMU is trivial_fmu.c and takes the same value references as
 * ours. With them it is another FMU, a feedthrough one: every get of the
 * trivial seat reads the Real TRIVIAL_OUT, every set writes the Real
 * TRIVIAL_IN, and the Integer TRIVIAL_INT takes SOURCE_EXTERNAL where ours
 * takes reference_source, so that each seat makes the same calls with the
 * same counts of values.
 */
#define _POSIX_C_SOURCE 199309L
#define PI 3.14159265358979323846
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void *C;
typedef unsigned int VR;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocate)(size_t, size_t);
    void (*free)(void *);
    void *step_finished;
    void *env;
} Callbacks;

typedef struct {
    C (*instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int);
    int (*setup)(C, int, double, double, int, double);
    int (*enter)(C);
    int (*exit)(C);
    int (*get_real)(C, const VR *, size_t, double *);
    int (*set_real)(C, const VR *, size_t, const double *);
    int (*set_integer)(C, const VR *, size_t, const int *);
    int (*do_step)(C, double, double, int);
    int (*terminate)(C);
    void (*free_instance)(C);
} Api;

typedef struct {
    Api api;
    C c;
    const char *name;
} Fmu;

static void logger(void *env, const char *name, int status, const char *category, const char *message, ...) {
    if (status < 2) return; /* OK and warnings: the loop's own business */
    va_list ap;
    va_start(ap, message);
    fprintf(stderr, "c-master: %s [%s]: ", name, category);
    vfprintf(stderr, message, ap);
    fputc('\n', stderr);
    va_end(ap);
}

static const Callbacks CALLBACKS = {logger, calloc, free, NULL, NULL};

static void die(const char *what, const char *who) {
    fprintf(stderr, "c-master: %s: %s\n", who, what);
    exit(1);
}

static void *sym(void *lib, const char *name, const char *path) {
    void *f = dlsym(lib, name);
    if (!f) die(name, path);
    return f;
}

static Api load(const char *path) {
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) die(dlerror(), path);
    Api a;
    a.instantiate = sym(lib, "fmi2Instantiate", path);
    a.setup = sym(lib, "fmi2SetupExperiment", path);
    a.enter = sym(lib, "fmi2EnterInitializationMode", path);
    a.exit = sym(lib, "fmi2ExitInitializationMode", path);
    a.get_real = sym(lib, "fmi2GetReal", path);
    a.set_real = sym(lib, "fmi2SetReal", path);
    a.set_integer = sym(lib, "fmi2SetInteger", path);
    a.do_step = sym(lib, "fmi2DoStep", path);
    a.terminate = sym(lib, "fmi2Terminate", path);
    a.free_instance = sym(lib, "fmi2FreeInstance", path);
    return a;
}

static void check(int status, const char *call, const Fmu *f) {
    if (status > 1) {
        fprintf(stderr, "c-master: %s: %s returned %d\n", f->name, call, status);
        exit(1);
    }
}

static Fmu start(Api api, const char *name, const char *guid, const char *uri, const VR *source, const int *external) {
    Fmu f = {api, NULL, name};
    f.c = api.instantiate(name, 1 /* fmi2CoSimulation */, guid, uri, &CALLBACKS, 0, 0);
    if (!f.c) die("fmi2Instantiate returned NULL", name);
    if (source) check(api.set_integer(f.c, source, 1, external), "fmi2SetInteger(reference_source)", &f);
    check(api.setup(f.c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment", &f);
    check(api.enter(f.c), "fmi2EnterInitializationMode", &f);
    check(api.exit(f.c), "fmi2ExitInitializationMode", &f);
    return f;
}

/* The loop of one pairing; its clock runs on across chunks. */
/* The value references one seat's FMU is stepped with. */
typedef struct {
    VR sensors[3], inputs[4], valve_out, valve_in, source;
} Refs;

typedef struct {
    Fmu plant, controller;
    const Refs *plant_refs, *controller_refs;
    long k;
} Pair;

static const double TS = 2e-4;

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e9 + t.tv_nsec;
}

/* Runs `steps` steps; returns nanoseconds per step. Never inlined, so that
 * callgrind can count inside it alone (bench/c_master.py --instructions). */
__attribute__((noinline)) static double run(Pair *p, long steps) {
    double y[4], u;
    double began = now();
    for (long i = 0; i < steps; i++, p->k++) {
        double t = p->k * TS;
        check(p->plant.api.get_real(p->plant.c, p->plant_refs->sensors, 3, y), "fmi2GetReal", &p->plant);
        /* A 2 Hz, 0.5 m/s² reference: the table stays well inside its stroke. */
        y[3] = 0.5 * sin(2.0 * PI * 2.0 * t);
        check(p->controller.api.set_real(p->controller.c, p->controller_refs->inputs, 4, y), "fmi2SetReal", &p->controller);
        check(p->controller.api.get_real(p->controller.c, &p->controller_refs->valve_out, 1, &u), "fmi2GetReal", &p->controller);
        check(p->plant.api.set_real(p->plant.c, &p->plant_refs->valve_in, 1, &u), "fmi2SetReal", &p->plant);
        check(p->controller.api.do_step(p->controller.c, t, TS, 1), "fmi2DoStep", &p->controller);
        check(p->plant.api.do_step(p->plant.c, t, TS, 1), "fmi2DoStep", &p->plant);
    }
    return (now() - began) / steps;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n) {
    qsort(v, n, sizeof *v, by_value);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int main(int argc, char **argv) {
    if (argc != 21 && argc != 26) {
        fprintf(stderr, "usage: c-master STEPS CHUNKS TRIVIAL.so PLANT.so PLANT_GUID PLANT_URI CONTROLLER.so "
                        "CONTROLLER_GUID CONTROLLER_URI S1 S2 S3 I1 I2 I3 IREF VALVE_OUT VALVE_IN SOURCE_VR "
                        "SOURCE_EXTERNAL [TRIVIAL_GUID TRIVIAL_URI TRIVIAL_OUT TRIVIAL_IN TRIVIAL_INT] (see master.c)\n");
        return 2;
    }
    long steps = atol(argv[1]);
    int chunks = atoi(argv[2]);
    if (steps <= 0 || chunks <= 0 || chunks > 1000) die("STEPS > 0 and 0 < CHUNKS <= 1000", "arguments");
    Refs ours;
    for (int i = 0; i < 3; i++) ours.sensors[i] = (VR)atol(argv[10 + i]);
    for (int i = 0; i < 4; i++) ours.inputs[i] = (VR)atol(argv[13 + i]);
    ours.valve_out = (VR)atol(argv[17]);
    ours.valve_in = (VR)atol(argv[18]);
    ours.source = (VR)atol(argv[19]);
    int external = atoi(argv[20]);
    Refs other = ours;
    const char *trivial_guid = "", *trivial_uri = "";
    if (argc == 26) {
        trivial_guid = argv[21];
        trivial_uri = argv[22];
        VR out = (VR)atol(argv[23]), in = (VR)atol(argv[24]);
        other = (Refs){{out, out, out}, {in, in, in, in}, out, in, (VR)atol(argv[25])};
    }

    Api trivial = load(argv[3]), plant = load(argv[4]), controller = load(argv[7]);
    enum { OURS, TRIVIAL, SEAT_PLANT, SEAT_CONTROLLER, PAIRINGS };
    const char *names[PAIRINGS] = {"pair_ours", "pair_trivial", "seat_plant", "seat_controller"};
#define OUR_PLANT start(plant, "ShakingTable", argv[5], argv[6], NULL, NULL)
#define OUR_CONTROLLER start(controller, "DobController", argv[8], argv[9], &ours.source, &external)
#define TRIVIAL_PLANT start(trivial, "trivial plant", trivial_guid, trivial_uri, NULL, NULL)
#define TRIVIAL_CONTROLLER start(trivial, "trivial controller", trivial_guid, trivial_uri, &other.source, &external)
    Pair p[PAIRINGS];
    p[OURS] = (Pair){OUR_PLANT, OUR_CONTROLLER, &ours, &ours, 0};
    p[TRIVIAL] = (Pair){TRIVIAL_PLANT, TRIVIAL_CONTROLLER, &other, &other, 0};
    p[SEAT_PLANT] = (Pair){OUR_PLANT, TRIVIAL_CONTROLLER, &ours, &other, 0};
    p[SEAT_CONTROLLER] = (Pair){TRIVIAL_PLANT, OUR_CONTROLLER, &other, &ours, 0};
    /* C_MASTER_ONLY=j steps pairing j alone (for counting its instructions). */
    const char *only_env = getenv("C_MASTER_ONLY");
    int only = only_env ? atoi(only_env) : -1;
    if (only_env && (only < 0 || only >= PAIRINGS)) die("C_MASTER_ONLY must be 0, 1, 2 or 3", "environment");
    for (int j = 0; j < PAIRINGS; j++)
        if (only < 0 || j == only) run(&p[j], steps / 10 + 1); /* warm caches and branch predictors */
    double *ns = malloc(sizeof(double) * PAIRINGS * chunks);
    for (int c = 0; c < chunks; c++)
        for (int j = 0; j < PAIRINGS; j++) {
            int which = (j + c) % PAIRINGS; /* rotate the order, so no pairing always follows another */
            if (only >= 0 && which != only) {
                ns[which * chunks + c] = 0.0;
                continue;
            }
            ns[which * chunks + c] = run(&p[which], steps);
        }
    printf("{\"steps_per_chunk\": %ld, \"chunks\": %d", steps, chunks);
    for (int j = 0; j < PAIRINGS; j++) printf(", \"%s\": %.2f", names[j], median(ns + j * chunks, chunks));
    printf("}\n");
    for (int j = 0; j < PAIRINGS; j++) {
        p[j].plant.api.terminate(p[j].plant.c);
        p[j].controller.api.terminate(p[j].controller.c);
        p[j].plant.api.free_instance(p[j].plant.c);
        p[j].controller.api.free_instance(p[j].controller.c);
    }
    free(ns);
    return 0;
}
