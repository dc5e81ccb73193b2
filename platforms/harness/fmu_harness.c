/* fmu_harness: drives an FMI 2.0 Co-Simulation binary through a call sequence read from
 * standard input, one command a line, and prints every result on standard output. The same
 * source is built for Linux x86-64, Linux aarch64 and Windows x86-64, so that one script runs
 * on each platform's binary and the outputs can be compared (tests/platforms).
 *
 * Reals cross the interface as the hexadecimal bit patterns of the IEEE doubles (16 digits),
 * in both directions, so that no C library's number formatting enters the comparison.
 *
 * Commands (VR: value reference, BITS: a double as 16 hex digits):
 *   load LIB                       dlopen / LoadLibrary and resolve the FMI functions
 *   instantiate NAME GUID URI      fmi2CoSimulation, not visible, logging on
 *   logging CATEGORY...            fmi2SetDebugLogging on for the categories
 *   setup BITS_T0                  fmi2SetupExperiment without tolerance and stop time
 *   enter_init | exit_init | terminate | reset | free
 *   set_real VR BITS ...           set_int VR N ...    set_bool VR 0|1 ...
 *   set_real_der VR ORDER BITS     fmi2SetRealInputDerivatives for one input
 *   get_real VR ...                prints "real STATUS VR:BITS ..."
 *   get_int VR ... | get_bool VR ...
 *   step BITS_T BITS_H             prints "step STATUS"
 *   steps N BITS_T0 BITS_H VR ...  N steps of h from t0, the reals VR... after each
 *   get_state | set_state | free_state
 *   serialize                      the state got last, into the harness's buffer: size, FNV-1a
 *   deserialize                    the buffer back into the state slot
 *   state_hex                      prints the buffer: "state HEX"
 *   load_hex HEX                   the buffer from hex digits (a state serialized elsewhere)
 *   mark NAME                      echoed: names the section that follows
 * Every log message of the FMU is printed as "log STATUS CATEGORY MESSAGE".
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

#ifdef _WIN32
#include <windows.h>
typedef HMODULE lib_handle;
static lib_handle open_lib(const char *path) { return LoadLibraryA(path); }
static void *lib_sym(lib_handle h, const char *name) { return (void *)GetProcAddress(h, name); }
#else
#include <dlfcn.h>
typedef void *lib_handle;
static lib_handle open_lib(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(lib_handle h, const char *name) { return dlsym(h, name); }
#endif

#define MAXV 256

static struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetDebugLoggingTYPE *set_debug_logging;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2GetRealTYPE *get_real;
    fmi2GetIntegerTYPE *get_int;
    fmi2GetBooleanTYPE *get_bool;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_int;
    fmi2SetBooleanTYPE *set_bool;
    fmi2SetRealInputDerivativesTYPE *set_real_der;
    fmi2DoStepTYPE *do_step;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
    fmi2SerializedFMUstateSizeTYPE *state_size;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
} f;

static fmi2Component comp;
static fmi2FMUstate state;
static unsigned char *buffer;
static size_t buffer_size;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    char text[4096];
    va_list ap;
    (void)env;
    (void)name;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    for (char *p = text; *p; p++)
        if (*p == '\n' || *p == '\r') *p = ' ';
    printf("log %d %s %s\n", (int)status, category ? category : "-", text);
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static double from_bits(const char *s) {
    uint64_t u = strtoull(s, NULL, 16);
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

static void print_bits(double d) {
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    printf("%016" PRIx64, u);
}

static int fail(const char *what) {
    printf("error %s\n", what);
    fflush(stdout);
    return 2;
}

#define RESOLVE(field, name)                                         \
    do {                                                             \
        *(void **)&f.field = lib_sym(lib, name);                     \
        if (!f.field) return fail("missing function " name);         \
    } while (0)

static int load(const char *path) {
    lib_handle lib = open_lib(path);
    if (!lib) return fail("cannot load the library");
    RESOLVE(instantiate, "fmi2Instantiate");
    RESOLVE(free_instance, "fmi2FreeInstance");
    RESOLVE(set_debug_logging, "fmi2SetDebugLogging");
    RESOLVE(setup_experiment, "fmi2SetupExperiment");
    RESOLVE(enter_init, "fmi2EnterInitializationMode");
    RESOLVE(exit_init, "fmi2ExitInitializationMode");
    RESOLVE(terminate, "fmi2Terminate");
    RESOLVE(reset, "fmi2Reset");
    RESOLVE(get_real, "fmi2GetReal");
    RESOLVE(get_int, "fmi2GetInteger");
    RESOLVE(get_bool, "fmi2GetBoolean");
    RESOLVE(set_real, "fmi2SetReal");
    RESOLVE(set_int, "fmi2SetInteger");
    RESOLVE(set_bool, "fmi2SetBoolean");
    RESOLVE(set_real_der, "fmi2SetRealInputDerivatives");
    RESOLVE(do_step, "fmi2DoStep");
    RESOLVE(get_state, "fmi2GetFMUstate");
    RESOLVE(set_state, "fmi2SetFMUstate");
    RESOLVE(free_state, "fmi2FreeFMUstate");
    RESOLVE(state_size, "fmi2SerializedFMUstateSize");
    RESOLVE(serialize, "fmi2SerializeFMUstate");
    RESOLVE(deserialize, "fmi2DeSerializeFMUstate");
    printf("loaded\n");
    return 0;
}

/* The words of a line after the command; returns their number. */
static int split(char *line, char **words, int max) {
    int n = 0;
    for (char *w = strtok(line, " \t\r\n"); w && n < max; w = strtok(NULL, " \t\r\n")) words[n++] = w;
    return n;
}

static void print_reals(const fmi2ValueReference *vr, size_t n) {
    fmi2Real v[MAXV];
    fmi2Status s = f.get_real(comp, vr, n, v);
    printf("real %d", (int)s);
    for (size_t i = 0; i < n; i++) {
        printf(" %lu:", (unsigned long)vr[i]);
        print_bits(v[i]);
    }
    printf("\n");
}

static int command(char **w, int n) {
    fmi2ValueReference vr[MAXV];
    const char *c = w[0];
    int nv = n - 1;
    if (!strcmp(c, "load") && n == 2) return load(w[1]);
    if (!strcmp(c, "mark") && n == 2) {
        printf("mark %s\n", w[1]);
        return 0;
    }
    if (!f.instantiate) return fail("no library loaded");
    if (!strcmp(c, "instantiate") && n == 4) {
        comp = f.instantiate(w[1], fmi2CoSimulation, w[2], w[3], &callbacks, fmi2False, fmi2True);
        printf("instantiate %d\n", comp != NULL);
    } else if (!comp) {
        return fail("no instance");
    } else if (!strcmp(c, "logging")) {
        printf("logging %d\n", (int)f.set_debug_logging(comp, fmi2True, (size_t)nv, (const fmi2String *)&w[1]));
    } else if (!strcmp(c, "setup") && n == 2) {
        printf("setup %d\n", (int)f.setup_experiment(comp, fmi2False, 0.0, from_bits(w[1]), fmi2False, 0.0));
    } else if (!strcmp(c, "enter_init")) {
        printf("enter_init %d\n", (int)f.enter_init(comp));
    } else if (!strcmp(c, "exit_init")) {
        printf("exit_init %d\n", (int)f.exit_init(comp));
    } else if (!strcmp(c, "terminate")) {
        printf("terminate %d\n", (int)f.terminate(comp));
    } else if (!strcmp(c, "reset")) {
        printf("reset %d\n", (int)f.reset(comp));
    } else if (!strcmp(c, "free")) {
        f.free_instance(comp);
        comp = NULL;
        printf("free\n");
    } else if (!strcmp(c, "set_real") || !strcmp(c, "set_int") || !strcmp(c, "set_bool")) {
        fmi2Real r[MAXV];
        fmi2Integer k[MAXV];
        fmi2Status s;
        size_t m = (size_t)nv / 2;
        for (size_t i = 0; i < m; i++) {
            vr[i] = (fmi2ValueReference)strtoul(w[1 + 2 * i], NULL, 10);
            if (c[4] == 'r') r[i] = from_bits(w[2 + 2 * i]);
            else k[i] = (fmi2Integer)strtol(w[2 + 2 * i], NULL, 10);
        }
        if (c[4] == 'r') s = f.set_real(comp, vr, m, r);
        else if (c[4] == 'i') s = f.set_int(comp, vr, m, k);
        else s = f.set_bool(comp, vr, m, (const fmi2Boolean *)k);
        printf("%s %d\n", c, (int)s);
    } else if (!strcmp(c, "set_real_der") && n == 4) {
        fmi2ValueReference one = (fmi2ValueReference)strtoul(w[1], NULL, 10);
        fmi2Integer order = (fmi2Integer)strtol(w[2], NULL, 10);
        fmi2Real value = from_bits(w[3]);
        printf("set_real_der %d\n", (int)f.set_real_der(comp, &one, 1, &order, &value));
    } else if (!strcmp(c, "get_real") || !strcmp(c, "get_int") || !strcmp(c, "get_bool")) {
        fmi2Integer k[MAXV];
        fmi2Status s;
        for (int i = 0; i < nv; i++) vr[i] = (fmi2ValueReference)strtoul(w[1 + i], NULL, 10);
        if (c[4] == 'r') {
            print_reals(vr, (size_t)nv);
            return 0;
        }
        s = c[4] == 'i' ? f.get_int(comp, vr, (size_t)nv, k) : f.get_bool(comp, vr, (size_t)nv, k);
        printf("%s %d", c, (int)s);
        for (int i = 0; i < nv; i++) printf(" %d", (int)k[i]);
        printf("\n");
    } else if (!strcmp(c, "step") && n == 3) {
        printf("step %d\n", (int)f.do_step(comp, from_bits(w[1]), from_bits(w[2]), fmi2True));
    } else if (!strcmp(c, "steps") && n >= 4) {
        long count = strtol(w[1], NULL, 10);
        double t0 = from_bits(w[2]), h = from_bits(w[3]);
        int m = n - 4;
        for (int i = 0; i < m; i++) vr[i] = (fmi2ValueReference)strtoul(w[4 + i], NULL, 10);
        for (long i = 0; i < count; i++) {
            fmi2Status s = f.do_step(comp, t0 + (double)i * h, h, fmi2True);
            printf("step %d\n", (int)s);
            if (s > fmi2Warning) break;
            if (m) print_reals(vr, (size_t)m);
        }
    } else if (!strcmp(c, "get_state")) {
        printf("get_state %d\n", (int)f.get_state(comp, &state));
    } else if (!strcmp(c, "set_state")) {
        printf("set_state %d\n", (int)f.set_state(comp, state));
    } else if (!strcmp(c, "free_state")) {
        printf("free_state %d\n", (int)f.free_state(comp, &state));
    } else if (!strcmp(c, "serialize")) {
        size_t size = 0;
        uint64_t hash = 1469598103934665603ULL;
        fmi2Status s = f.state_size(comp, state, &size);
        if (s == fmi2OK) {
            free(buffer);
            buffer = malloc(size ? size : 1);
            buffer_size = size;
            s = f.serialize(comp, state, (fmi2Byte *)buffer, size);
        }
        for (size_t i = 0; s == fmi2OK && i < size; i++) hash = (hash ^ buffer[i]) * 1099511628211ULL;
        printf("serialize %d %lu %016" PRIx64 "\n", (int)s, (unsigned long)size, hash);
    } else if (!strcmp(c, "state_hex")) {
        printf("state ");
        for (size_t i = 0; i < buffer_size; i++) printf("%02x", buffer[i]);
        printf("\n");
    } else if (!strcmp(c, "load_hex") && n == 2) {
        size_t size = strlen(w[1]) / 2;
        free(buffer);
        buffer = malloc(size ? size : 1);
        buffer_size = size;
        for (size_t i = 0; i < size; i++) {
            char byte[3] = {w[1][2 * i], w[1][2 * i + 1], 0};
            buffer[i] = (unsigned char)strtoul(byte, NULL, 16);
        }
        printf("load_hex %lu\n", (unsigned long)size);
    } else if (!strcmp(c, "deserialize")) {
        printf("deserialize %d\n", (int)f.deserialize(comp, (const fmi2Byte *)buffer, buffer_size, &state));
    } else {
        return fail("unknown command");
    }
    return 0;
}

static char line[1 << 20]; /* a serialized state in hex fits on one line */

int main(void) {
    char *words[MAXV + 8];
    while (fgets(line, sizeof line, stdin)) {
        int n = split(line, words, MAXV + 8);
        if (n == 0 || words[0][0] == '#') continue;
        if (command(words, n)) return 2;
        fflush(stdout);
    }
    printf("end\n");
    return 0;
}
