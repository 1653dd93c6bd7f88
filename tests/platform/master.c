/*
 * A raw-ABI co-simulation master in portable C, built for every platform an archive carries a
 * binary for (gcc on Linux x86-64, mingw-w64 for Windows, aarch64-linux-gnu-gcc for ARM Linux)
 * and run there (natively, under wine, under qemu-aarch64) by tests/python/test_platforms.py.
 * It knows no model: a plan file names the libraries, the wiring and what to record, and the
 * test compares what each platform writes, bit for bit.
 *
 *   master run PLAN OUT         the loop of PLAN; OUT gets one line per communication point:
 *                               the time and every recorded value as 16 hex digits (IEEE bits,
 *                               so no C library's number formatting is involved)
 *   master check-state PLAN     FMU state get/set and serialise/deserialise round trips
 *   master check-two PLAN       two systems at once, interleaved, equal one system alone
 *   master check-free PLAN      instantiate/free repeatedly: the memory in use does not grow
 *   master check-refuse PLAN    a forbidden call is refused and its reason reaches the logger
 *   master check-panic PLAN VR  a panic-injection build: the trigger VR makes fmi2DoStep fatal,
 *                               the host survives, a new instance runs
 *
 * The plan (one directive per line, '#' starts a comment):
 *   fmi 2|3                      interface cs|me
 *   step H                       steps N
 *   fmu NAME LIBRARY TOKEN RESOURCE_URI
 *   states FMU_INDEX N           (me: the number of continuous states)
 *   connect FROM_INDEX FROM_VR TO_INDEX TO_VR
 *   record FMU_INDEX VR
 *
 * Components are evaluated in plan order (Gauss-Seidel at each communication point: a
 * component's inputs are set from the outputs read so far, its outputs read; before the step
 * every input is set again from the newest outputs). Model Exchange integrates every
 * component's states in one vector by classical RK4 at the fixed step H.
 *
 * Build with -I <fmpy>/c-code (the FMI headers) and -ffp-contract=off: no platform's compiler may fuse a*b+c, so the master's own
 * arithmetic is the same on every platform.
 */
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE library_t;
static library_t library_open(const char *path) { return LoadLibraryA(path); }
static void *library_symbol(library_t l, const char *name) { return (void *)GetProcAddress(l, name); }
static void library_close(library_t l) { FreeLibrary(l); }
static void library_error(char *buf, size_t n) { snprintf(buf, n, "Windows error %lu", (unsigned long)GetLastError()); }
/* The bytes in use in the process heap, where the C runtime and Rust's allocator take memory. */
static long memory_in_use_kb(void) {
    PROCESS_HEAP_ENTRY entry;
    HANDLE heap = GetProcessHeap();
    unsigned long long busy = 0;
    entry.lpData = NULL;
    if (!HeapLock(heap)) return -1;
    while (HeapWalk(heap, &entry))
        if (entry.wFlags & PROCESS_HEAP_ENTRY_BUSY) busy += entry.cbData;
    HeapUnlock(heap);
    return (long)(busy / 1024);
}
#else
#include <dlfcn.h>
#include <malloc.h>
typedef void *library_t;
static library_t library_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *library_symbol(library_t l, const char *name) { return dlsym(l, name); }
static void library_close(library_t l) { dlclose(l); }
static void library_error(char *buf, size_t n) { snprintf(buf, n, "%s", dlerror()); }
/* The bytes malloc has handed out and not taken back (glibc's count; Rust allocates with malloc). */
static long memory_in_use_kb(void) {
    struct mallinfo2 m = mallinfo2();
    return (long)(m.uordblks / 1024);
}
#endif

/* ---- the FMI 2.0 and 3.0 C headers (the standard's own, as fmpy ships them: -I fmpy/c-code) ---- */
#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"
typedef void *fmiInstance;
typedef unsigned int fmiValueReference;
/* fmi2Status and fmi3Status have the same values: OK 0, Warning 1, Discard 2, Error 3, Fatal 4 */
typedef int fmiStatus;
enum { FMI_OK = 0, FMI_WARNING = 1, FMI_DISCARD = 2, FMI_ERROR = 3, FMI_FATAL = 4 };

/* ---- the logger: every message to stderr, the last ones kept for the checks ---- */
static char last_log[8192];
static int log_count;

static void keep_log(fmiStatus status, const char *category, const char *message) {
    snprintf(last_log, sizeof last_log, "%d %s: %s", status, category ? category : "", message ? message : "");
    log_count++;
    fprintf(stderr, "log: %s\n", last_log);
}
static void logger2(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                    fmi2String fmt, ...) {
    char message[4096];
    va_list ap;
    (void)env;
    (void)instance;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    keep_log(status, category, message);
}
static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    keep_log(status, category, message);
}
static const fmi2CallbackFunctions callbacks2 = {logger2, calloc, free, NULL, NULL};

static void die(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "master: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n");
    va_end(ap);
    exit(2);
}

/* ---- the plan ---- */
#define MAX_FMUS 4
#define MAX_LINKS 64
#define MAX_STATES 4096

typedef struct {
    int from, to;
    fmiValueReference from_vr, to_vr;
    double value;
} Link;
typedef struct {
    int fmu;
    fmiValueReference vr;
} Probe;
typedef struct {
    char name[64], library[1024], token[128], resources[1024];
    int n_states;
} FmuSpec;
typedef struct {
    int fmi, me, n_fmus, n_links, n_probes;
    double step;
    long steps;
    FmuSpec fmu[MAX_FMUS];
    Link link[MAX_LINKS];
    Probe probe[MAX_LINKS];
} Plan;

static void read_plan(const char *path, Plan *p) {
    char line[4096];
    FILE *f = fopen(path, "r");
    memset(p, 0, sizeof *p);
    p->fmi = 2;
    if (!f) die("cannot open plan %s", path);
    while (fgets(line, sizeof line, f)) {
        char word[32];
        char *hash = strchr(line, '#');
        if (hash) *hash = 0;
        if (sscanf(line, "%31s", word) != 1) continue;
        if (!strcmp(word, "fmi")) {
            if (sscanf(line, "%*s %d", &p->fmi) != 1 || (p->fmi != 2 && p->fmi != 3)) die("plan: fmi 2 or 3");
        } else if (!strcmp(word, "interface")) {
            char kind[8];
            if (sscanf(line, "%*s %7s", kind) != 1) die("plan: interface cs|me");
            p->me = !strcmp(kind, "me");
        } else if (!strcmp(word, "step")) {
            if (sscanf(line, "%*s %lf", &p->step) != 1 || !(p->step > 0)) die("plan: step H > 0");
        } else if (!strcmp(word, "steps")) {
            if (sscanf(line, "%*s %ld", &p->steps) != 1 || p->steps < 0) die("plan: steps N >= 0");
        } else if (!strcmp(word, "fmu")) {
            FmuSpec *s = &p->fmu[p->n_fmus];
            if (p->n_fmus == MAX_FMUS) die("plan: at most %d FMUs", MAX_FMUS);
            if (sscanf(line, "%*s %63s %1023s %127s %1023s", s->name, s->library, s->token, s->resources) != 4)
                die("plan: fmu NAME LIBRARY TOKEN RESOURCE_URI");
            p->n_fmus++;
        } else if (!strcmp(word, "states")) {
            int i, n;
            if (sscanf(line, "%*s %d %d", &i, &n) != 2 || i < 0 || i >= p->n_fmus || n < 0 || n > MAX_STATES)
                die("plan: states FMU_INDEX N");
            p->fmu[i].n_states = n;
        } else if (!strcmp(word, "connect")) {
            Link *l = &p->link[p->n_links];
            if (p->n_links == MAX_LINKS) die("plan: at most %d connections", MAX_LINKS);
            if (sscanf(line, "%*s %d %u %d %u", &l->from, &l->from_vr, &l->to, &l->to_vr) != 4 || l->from < 0 ||
                l->from >= p->n_fmus || l->to < 0 || l->to >= p->n_fmus)
                die("plan: connect FROM_INDEX FROM_VR TO_INDEX TO_VR");
            p->n_links++;
        } else if (!strcmp(word, "record")) {
            Probe *r = &p->probe[p->n_probes];
            if (p->n_probes == MAX_LINKS) die("plan: at most %d records", MAX_LINKS);
            if (sscanf(line, "%*s %d %u", &r->fmu, &r->vr) != 2 || r->fmu < 0 || r->fmu >= p->n_fmus)
                die("plan: record FMU_INDEX VR");
            p->n_probes++;
        } else {
            die("plan: unknown directive '%s'", word);
        }
    }
    fclose(f);
    if (p->n_fmus == 0 || p->step <= 0) die("plan %s: no fmu or no step", path);
}

/* ---- one library's functions ---- */
typedef struct {
    library_t lib;
    /* FMI 2.0 */
    fmi2InstantiateTYPE *instantiate2;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_init2;
    fmi2ExitInitializationModeTYPE *exit_init2;
    fmi2GetRealTYPE *get_real;
    fmi2SetRealTYPE *set_real;
    fmi2DoStepTYPE *do_step2;
    fmi2TerminateTYPE *terminate2;
    fmi2FreeInstanceTYPE *free2;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
    fmi2SerializedFMUstateSizeTYPE *state_size;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
    fmi2NewDiscreteStatesTYPE *new_discrete_states;
    fmi2EnterContinuousTimeModeTYPE *enter_ct2;
    fmi2SetTimeTYPE *set_time;
    fmi2SetContinuousStatesTYPE *set_states;
    fmi2GetContinuousStatesTYPE *get_states;
    fmi2GetDerivativesTYPE *get_derivatives;
    fmi2CompletedIntegratorStepTYPE *completed_step;
    /* FMI 3.0 */
    fmi3InstantiateCoSimulationTYPE *instantiate3;
    fmi3EnterInitializationModeTYPE *enter_init3;
    fmi3ExitInitializationModeTYPE *exit_init3;
    fmi3GetFloat64TYPE *get_f64;
    fmi3SetFloat64TYPE *set_f64;
    fmi3DoStepTYPE *do_step3;
    fmi3TerminateTYPE *terminate3;
    fmi3FreeInstanceTYPE *free3;
} Api;

static void *need(library_t lib, const char *name, const char *path) {
    void *f = library_symbol(lib, name);
    if (!f) die("%s exports no %s", path, name);
    return f;
}

static void load_api(Api *a, const char *path, int fmi) {
    char why[512];
    memset(a, 0, sizeof *a);
    a->lib = library_open(path);
    if (!a->lib) {
        library_error(why, sizeof why);
        die("cannot load %s: %s", path, why);
    }
#define NEED(field, name) *(void **)&a->field = need(a->lib, name, path)
    if (fmi == 2) {
        NEED(instantiate2, "fmi2Instantiate");
        NEED(setup_experiment, "fmi2SetupExperiment");
        NEED(enter_init2, "fmi2EnterInitializationMode");
        NEED(exit_init2, "fmi2ExitInitializationMode");
        NEED(get_real, "fmi2GetReal");
        NEED(set_real, "fmi2SetReal");
        NEED(do_step2, "fmi2DoStep");
        NEED(terminate2, "fmi2Terminate");
        NEED(free2, "fmi2FreeInstance");
        NEED(get_state, "fmi2GetFMUstate");
        NEED(set_state, "fmi2SetFMUstate");
        NEED(free_state, "fmi2FreeFMUstate");
        NEED(state_size, "fmi2SerializedFMUstateSize");
        NEED(serialize, "fmi2SerializeFMUstate");
        NEED(deserialize, "fmi2DeSerializeFMUstate");
        NEED(new_discrete_states, "fmi2NewDiscreteStates");
        NEED(enter_ct2, "fmi2EnterContinuousTimeMode");
        NEED(set_time, "fmi2SetTime");
        NEED(set_states, "fmi2SetContinuousStates");
        NEED(get_states, "fmi2GetContinuousStates");
        NEED(get_derivatives, "fmi2GetDerivatives");
        NEED(completed_step, "fmi2CompletedIntegratorStep");
    } else {
        NEED(instantiate3, "fmi3InstantiateCoSimulation");
        NEED(enter_init3, "fmi3EnterInitializationMode");
        NEED(exit_init3, "fmi3ExitInitializationMode");
        NEED(get_f64, "fmi3GetFloat64");
        NEED(set_f64, "fmi3SetFloat64");
        NEED(do_step3, "fmi3DoStep");
        NEED(terminate3, "fmi3Terminate");
        NEED(free3, "fmi3FreeInstance");
    }
#undef NEED
}

/* ---- a system: one instance per FMU of the plan ---- */
typedef struct {
    const Plan *plan;
    Api *api; /* one per FMU, shared by systems */
    fmiInstance inst[MAX_FMUS];
    Link link[MAX_LINKS];
    double *x, *k[4], *x0; /* me: the joint state vector and RK4's stages */
    int n_x;
} System;

static void check(fmiStatus s, const char *what, const char *fmu) {
    if (s != FMI_OK) die("%s of %s returned %d (last log: %s)", what, fmu, s, last_log);
}

static double get1(System *sys, int i, fmiValueReference vr) {
    double v = 0;
    const Api *a = &sys->api[i];
    if (sys->plan->fmi == 2)
        check(a->get_real(sys->inst[i], &vr, 1, &v), "get", sys->plan->fmu[i].name);
    else
        check(a->get_f64(sys->inst[i], &vr, 1, &v, 1), "fmi3GetFloat64", sys->plan->fmu[i].name);
    return v;
}

static void set1(System *sys, int i, fmiValueReference vr, double v) {
    const Api *a = &sys->api[i];
    if (sys->plan->fmi == 2)
        check(a->set_real(sys->inst[i], &vr, 1, &v), "fmi2SetReal", sys->plan->fmu[i].name);
    else
        check(a->set_f64(sys->inst[i], &vr, 1, &v, 1), "fmi3SetFloat64", sys->plan->fmu[i].name);
}

static fmiInstance instantiate(System *sys, int i, const char *suffix) {
    const FmuSpec *s = &sys->plan->fmu[i];
    const Api *a = &sys->api[i];
    char name[96];
    snprintf(name, sizeof name, "%s%s", s->name, suffix);
    if (sys->plan->fmi == 2)
        return a->instantiate2(name, sys->plan->me ? 0 : 1, s->token, s->resources, &callbacks2, 0, 0);
    return a->instantiate3(name, s->token, s->resources, false, false, false, false, NULL, 0, NULL, logger3, NULL);
}

static void system_free(System *sys) {
    for (int i = 0; i < sys->plan->n_fmus; i++) {
        if (!sys->inst[i]) continue;
        if (sys->plan->fmi == 2) {
            sys->api[i].terminate2(sys->inst[i]);
            sys->api[i].free2(sys->inst[i]);
        } else {
            sys->api[i].terminate3(sys->inst[i]);
            sys->api[i].free3(sys->inst[i]);
        }
        sys->inst[i] = NULL;
    }
    free(sys->x);
    sys->x = NULL;
}

/* Gauss-Seidel at one point: each component's inputs from the outputs so far, its outputs read;
 * then every input again from the newest outputs. */
static void exchange(System *sys) {
    const Plan *p = sys->plan;
    for (int i = 0; i < p->n_fmus; i++) {
        for (int c = 0; c < p->n_links; c++)
            if (sys->link[c].to == i) set1(sys, i, sys->link[c].to_vr, sys->link[c].value);
        for (int c = 0; c < p->n_links; c++)
            if (sys->link[c].from == i) sys->link[c].value = get1(sys, i, sys->link[c].from_vr);
    }
    for (int c = 0; c < p->n_links; c++) set1(sys, sys->link[c].to, sys->link[c].to_vr, sys->link[c].value);
}

static void me_set(System *sys, double t, const double *x) {
    int offset = 0;
    for (int i = 0; i < sys->plan->n_fmus; i++) {
        int n = sys->plan->fmu[i].n_states;
        check(sys->api[i].set_time(sys->inst[i], t), "fmi2SetTime", sys->plan->fmu[i].name);
        check(sys->api[i].set_states(sys->inst[i], x + offset, (size_t)n), "fmi2SetContinuousStates",
              sys->plan->fmu[i].name);
        offset += n;
    }
    exchange(sys);
}

static void me_derivatives(System *sys, double t, const double *x, double *dx) {
    int offset = 0;
    me_set(sys, t, x);
    for (int i = 0; i < sys->plan->n_fmus; i++) {
        int n = sys->plan->fmu[i].n_states;
        check(sys->api[i].get_derivatives(sys->inst[i], dx + offset, (size_t)n), "fmi2GetDerivatives",
              sys->plan->fmu[i].name);
        offset += n;
    }
}

static void system_start(System *sys, const Plan *p, Api *api, const char *suffix) {
    memset(sys, 0, sizeof *sys);
    sys->plan = p;
    sys->api = api;
    memcpy(sys->link, p->link, sizeof p->link);
    for (int i = 0; i < p->n_fmus; i++) {
        sys->inst[i] = instantiate(sys, i, suffix);
        if (!sys->inst[i]) die("instantiating %s failed (last log: %s)", p->fmu[i].name, last_log);
    }
    for (int i = 0; i < p->n_fmus; i++) {
        if (p->fmi == 2) {
            check(api[i].setup_experiment(sys->inst[i], 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment", p->fmu[i].name);
            check(api[i].enter_init2(sys->inst[i]), "fmi2EnterInitializationMode", p->fmu[i].name);
        } else {
            check(api[i].enter_init3(sys->inst[i], false, 0.0, 0.0, false, 0.0), "fmi3EnterInitializationMode",
                  p->fmu[i].name);
        }
    }
    exchange(sys);
    for (int i = 0; i < p->n_fmus; i++) {
        if (p->fmi == 2)
            check(api[i].exit_init2(sys->inst[i]), "fmi2ExitInitializationMode", p->fmu[i].name);
        else
            check(api[i].exit_init3(sys->inst[i]), "fmi3ExitInitializationMode", p->fmu[i].name);
    }
    if (p->me) {
        int offset = 0;
        for (int i = 0; i < p->n_fmus; i++) {
            fmi2EventInfo info;
            do {
                check(api[i].new_discrete_states(sys->inst[i], &info), "fmi2NewDiscreteStates", p->fmu[i].name);
            } while (info.newDiscreteStatesNeeded);
            check(api[i].enter_ct2(sys->inst[i]), "fmi2EnterContinuousTimeMode", p->fmu[i].name);
            sys->n_x += p->fmu[i].n_states;
        }
        sys->x = calloc((size_t)sys->n_x * 6 + 1, sizeof(double));
        for (int j = 0; j < 4; j++) sys->k[j] = sys->x + (size_t)sys->n_x * (size_t)(j + 1);
        sys->x0 = sys->x + (size_t)sys->n_x * 5;
        for (int i = 0; i < p->n_fmus; i++) {
            check(api[i].get_states(sys->inst[i], sys->x + offset, (size_t)p->fmu[i].n_states),
                  "fmi2GetContinuousStates", p->fmu[i].name);
            offset += p->fmu[i].n_states;
        }
        me_set(sys, 0.0, sys->x);
    }
}

/* The outputs at the current point are exchanged; the recorded values are read. */
static void record(System *sys, long k, FILE *out) {
    const Plan *p = sys->plan;
    double t = (double)k * p->step;
    uint64_t bits;
    memcpy(&bits, &t, 8);
    fprintf(out, "%016llx", (unsigned long long)bits);
    for (int r = 0; r < p->n_probes; r++) {
        double v = get1(sys, p->probe[r].fmu, p->probe[r].vr);
        memcpy(&bits, &v, 8);
        fprintf(out, " %016llx", (unsigned long long)bits);
    }
    fprintf(out, "\n");
}

/* From point k to k + 1. */
static void advance(System *sys, long k) {
    const Plan *p = sys->plan;
    double t = (double)k * p->step, h = p->step;
    if (!p->me) {
        for (int i = 0; i < p->n_fmus; i++) {
            if (p->fmi == 2) {
                check(sys->api[i].do_step2(sys->inst[i], t, h, 1), "fmi2DoStep", p->fmu[i].name);
            } else {
                bool event = false, terminate = false, early = false;
                double last = 0;
                check(sys->api[i].do_step3(sys->inst[i], t, h, 1, &event, &terminate, &early, &last), "fmi3DoStep",
                      p->fmu[i].name);
            }
        }
        exchange(sys);
        return;
    }
    int n = sys->n_x;
    double *x = sys->x, *x0 = sys->x0, **kk = sys->k;
    memcpy(x0, x, (size_t)n * sizeof(double));
    me_derivatives(sys, t, x0, kk[0]);
    for (int j = 0; j < n; j++) x[j] = x0[j] + 0.5 * h * kk[0][j];
    me_derivatives(sys, t + 0.5 * h, x, kk[1]);
    for (int j = 0; j < n; j++) x[j] = x0[j] + 0.5 * h * kk[1][j];
    me_derivatives(sys, t + 0.5 * h, x, kk[2]);
    for (int j = 0; j < n; j++) x[j] = x0[j] + h * kk[2][j];
    me_derivatives(sys, t + h, x, kk[3]);
    for (int j = 0; j < n; j++) x[j] = x0[j] + h / 6.0 * (kk[0][j] + 2.0 * kk[1][j] + 2.0 * kk[2][j] + kk[3][j]);
    me_set(sys, (double)(k + 1) * h, x);
    for (int i = 0; i < p->n_fmus; i++) {
        fmi2Boolean enter_event = fmi2False, terminate = fmi2False;
        check(sys->api[i].completed_step(sys->inst[i], 1, &enter_event, &terminate), "fmi2CompletedIntegratorStep",
              p->fmu[i].name);
        if (enter_event || terminate) die("%s asked for an event at t = %g; this master has none", p->fmu[i].name, t + h);
    }
}

static void load_all(const Plan *p, Api *api) {
    for (int i = 0; i < p->n_fmus; i++) load_api(&api[i], p->fmu[i].library, p->fmi);
}

static int run(const Plan *p, const char *out_path) {
    Api api[MAX_FMUS];
    System sys;
    FILE *out = fopen(out_path, "w");
    if (!out) die("cannot write %s", out_path);
    load_all(p, api);
    system_start(&sys, p, api, "");
    for (long k = 0;; k++) {
        record(&sys, k, out);
        if (k == p->steps) break;
        advance(&sys, k);
    }
    system_free(&sys);
    fclose(out);
    return 0;
}

/* The recorded values of points from..to into buf (n_probes each). */
static void trace(System *sys, long from, long to, double *buf) {
    const Plan *p = sys->plan;
    for (long k = from; k < to; k++) {
        advance(sys, k);
        for (int r = 0; r < p->n_probes; r++) *buf++ = get1(sys, p->probe[r].fmu, p->probe[r].vr);
    }
}

static int same(const double *a, const double *b, size_t n, const char *what) {
    if (memcmp(a, b, n * sizeof(double)) != 0) {
        fprintf(stderr, "master: %s differ\n", what);
        return 0;
    }
    return 1;
}

static int check_state(const Plan *p) {
    Api api[MAX_FMUS];
    System sys;
    long half = p->steps / 2, n = (p->steps - half) * p->n_probes;
    double *first = calloc((size_t)n, sizeof(double)), *again = calloc((size_t)n, sizeof(double));
    fmi2FMUstate state[MAX_FMUS], restored[MAX_FMUS];
    fmi2Byte *bytes[MAX_FMUS];
    size_t size[MAX_FMUS];
    int ok = 1;
    if (p->fmi != 2 || p->me) die("check-state takes an FMI 2.0 Co-Simulation plan");
    load_all(p, api);
    system_start(&sys, p, api, "");
    trace(&sys, 0, half, first);
    for (int i = 0; i < p->n_fmus; i++) {
        state[i] = NULL;
        check(api[i].get_state(sys.inst[i], &state[i]), "fmi2GetFMUstate", p->fmu[i].name);
        check(api[i].state_size(sys.inst[i], state[i], &size[i]), "fmi2SerializedFMUstateSize", p->fmu[i].name);
        bytes[i] = malloc(size[i]);
        check(api[i].serialize(sys.inst[i], state[i], bytes[i], size[i]), "fmi2SerializeFMUstate", p->fmu[i].name);
    }
    trace(&sys, half, p->steps, first);
    for (int i = 0; i < p->n_fmus; i++)
        check(api[i].set_state(sys.inst[i], state[i]), "fmi2SetFMUstate", p->fmu[i].name);
    exchange(&sys);
    trace(&sys, half, p->steps, again);
    ok &= same(first, again, (size_t)n, "the run after fmi2SetFMUstate and the first run");
    for (int i = 0; i < p->n_fmus; i++) {
        restored[i] = NULL;
        check(api[i].deserialize(sys.inst[i], bytes[i], size[i], &restored[i]), "fmi2DeSerializeFMUstate",
              p->fmu[i].name);
        check(api[i].set_state(sys.inst[i], restored[i]), "fmi2SetFMUstate", p->fmu[i].name);
    }
    exchange(&sys);
    memset(again, 0, (size_t)n * sizeof(double));
    trace(&sys, half, p->steps, again);
    ok &= same(first, again, (size_t)n, "the run after a deserialised state and the first run");
    for (int i = 0; i < p->n_fmus; i++) {
        check(api[i].free_state(sys.inst[i], &state[i]), "fmi2FreeFMUstate", p->fmu[i].name);
        check(api[i].free_state(sys.inst[i], &restored[i]), "fmi2FreeFMUstate", p->fmu[i].name);
        printf("%s: serialised state of %lu bytes\n", p->fmu[i].name, (unsigned long)size[i]);
        free(bytes[i]);
    }
    system_free(&sys);
    free(first);
    free(again);
    printf(ok ? "state: same bits after restoring\n" : "state: FAILED\n");
    return ok ? 0 : 1;
}

static int check_two(const Plan *p) {
    Api api[MAX_FMUS];
    System a, b, alone;
    long n = p->steps * p->n_probes;
    double *ta = calloc((size_t)n, sizeof(double)), *tb = calloc((size_t)n, sizeof(double)),
           *t1 = calloc((size_t)n, sizeof(double));
    int ok = 1;
    load_all(p, api);
    system_start(&alone, p, api, "");
    trace(&alone, 0, p->steps, t1);
    system_free(&alone);
    system_start(&a, p, api, "_a");
    system_start(&b, p, api, "_b");
    for (long k = 0; k < p->steps; k++) { /* interleaved, one step each */
        trace(&a, k, k + 1, ta + k * p->n_probes);
        trace(&b, k, k + 1, tb + k * p->n_probes);
    }
    system_free(&a);
    system_free(&b);
    ok &= same(ta, t1, (size_t)n, "the first of two systems and one alone");
    ok &= same(tb, t1, (size_t)n, "the second of two systems and one alone");
    printf(ok ? "two: both equal one alone\n" : "two: FAILED\n");
    return ok ? 0 : 1;
}

static int check_free(const Plan *p) {
    Api api[MAX_FMUS];
    System sys;
    long before = 0, after;
    const int warmup = 20, rounds = 400;
    double scratch[MAX_LINKS * 5];
    load_all(p, api);
    for (int r = 0; r < warmup + rounds; r++) {
        if (r == warmup) before = memory_in_use_kb();
        system_start(&sys, p, api, "");
        trace(&sys, 0, 5, scratch);
        system_free(&sys);
    }
    after = memory_in_use_kb();
    printf("free: %d rounds of instantiate, 5 steps, free: memory in use %ld kB -> %ld kB\n", rounds, before, after);
    /* plant and controller kept every round would be about 390 kB a round */
    if (before <= 0 || after <= 0) die("cannot read the memory in use");
    return after - before > 256 ? 1 : 0;
}

static int check_refuse(const Plan *p) {
    Api api[MAX_FMUS];
    System sys;
    double nan_value = 0.0;
    fmiStatus s;
    int ok = 1, input = -1;
    if (p->fmi != 2) die("check-refuse takes an FMI 2.0 plan");
    for (int c = 0; c < p->n_links; c++)
        if (p->link[c].to == 0) input = c;
    if (input < 0) die("check-refuse: the first FMU of the plan has no input");
    load_all(p, api);
    memset(&sys, 0, sizeof sys);
    sys.plan = p;
    sys.api = api;
    sys.inst[0] = instantiate(&sys, 0, "");
    if (!sys.inst[0]) die("instantiating %s failed", p->fmu[0].name);
    log_count = 0;
    s = api[0].do_step2(sys.inst[0], 0.0, p->step, 1); /* before initialisation: forbidden */
    printf("fmi2DoStep before initialisation: status %d, logged: %s\n", s, log_count ? last_log : "(nothing)");
    ok &= s == FMI_ERROR && log_count > 0 && strstr(last_log, "fmi2DoStep") != NULL;
    check(api[0].setup_experiment(sys.inst[0], 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment", p->fmu[0].name);
    check(api[0].enter_init2(sys.inst[0]), "fmi2EnterInitializationMode", p->fmu[0].name);
    check(api[0].exit_init2(sys.inst[0]), "fmi2ExitInitializationMode", p->fmu[0].name);
    nan_value = nan_value / nan_value;
    log_count = 0;
    s = api[0].set_real(sys.inst[0], &p->link[input].to_vr, 1, &nan_value);
    printf("fmi2SetReal(NaN): status %d, logged: %s\n", s, log_count ? last_log : "(nothing)");
    ok &= s == FMI_ERROR && log_count > 0 && strstr(last_log, "fmi2SetReal") != NULL;
    api[0].free2(sys.inst[0]);
    printf(ok ? "refuse: refused with reasons\n" : "refuse: FAILED\n");
    return ok ? 0 : 1;
}

static int check_panic(const Plan *p, fmiValueReference trigger) {
    Api api[MAX_FMUS];
    System sys;
    double marker = 0.123456;
    fmiStatus s;
    int ok = 1;
    if (p->fmi != 2) die("check-panic takes an FMI 2.0 plan");
    load_all(p, api);
    memset(&sys, 0, sizeof sys);
    sys.plan = p;
    sys.api = api;
    sys.inst[0] = instantiate(&sys, 0, "_victim");
    if (!sys.inst[0]) die("instantiating %s failed (last log: %s)", p->fmu[0].name, last_log);
    check(api[0].set_real(sys.inst[0], &trigger, 1, &marker), "fmi2SetReal", p->fmu[0].name);
    check(api[0].setup_experiment(sys.inst[0], 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment", p->fmu[0].name);
    check(api[0].enter_init2(sys.inst[0]), "fmi2EnterInitializationMode", p->fmu[0].name);
    check(api[0].exit_init2(sys.inst[0]), "fmi2ExitInitializationMode", p->fmu[0].name);
    log_count = 0;
    s = api[0].do_step2(sys.inst[0], 0.0, p->step, 1);
    printf("fmi2DoStep with the injected panic: status %d, logged: %s\n", s, log_count ? last_log : "(nothing)");
    ok &= s == FMI_FATAL && strstr(last_log, "injected fault") != NULL;
    s = api[0].do_step2(sys.inst[0], 0.0, p->step, 1);
    printf("fmi2DoStep after Fatal: status %d\n", s);
    ok &= s == FMI_ERROR;
    api[0].free2(sys.inst[0]);
    sys.inst[0] = instantiate(&sys, 0, "_next");
    if (!sys.inst[0]) die("instantiating %s again failed (last log: %s)", p->fmu[0].name, last_log);
    check(api[0].setup_experiment(sys.inst[0], 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment", p->fmu[0].name);
    check(api[0].enter_init2(sys.inst[0]), "fmi2EnterInitializationMode", p->fmu[0].name);
    check(api[0].exit_init2(sys.inst[0]), "fmi2ExitInitializationMode", p->fmu[0].name);
    s = api[0].do_step2(sys.inst[0], 0.0, p->step, 1);
    printf("a new instance's fmi2DoStep: status %d\n", s);
    ok &= s == FMI_OK;
    api[0].free2(sys.inst[0]);
    library_close(api[0].lib);
    printf(ok ? "panic: fatal, the host survives, a new instance runs\n" : "panic: FAILED\n");
    return ok ? 0 : 1;
}

int main(int argc, char **argv) {
    Plan *plan = malloc(sizeof(Plan));
    if (argc < 3) die("usage: master run PLAN OUT | check-state|check-two|check-free|check-refuse PLAN | check-panic PLAN VR");
    read_plan(argv[2], plan);
    if (!strcmp(argv[1], "run") && argc == 4) return run(plan, argv[3]);
    if (!strcmp(argv[1], "check-state")) return check_state(plan);
    if (!strcmp(argv[1], "check-two")) return check_two(plan);
    if (!strcmp(argv[1], "check-free")) return check_free(plan);
    if (!strcmp(argv[1], "check-refuse")) return check_refuse(plan);
    if (!strcmp(argv[1], "check-panic") && argc == 4) return check_panic(plan, (fmiValueReference)strtoul(argv[3], NULL, 10));
    die("unknown command '%s'", argv[1]);
    return 2;
}
