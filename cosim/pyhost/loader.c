/*
 * Native front of a pythonfmu FMU (FMI 2.0 co-simulation).
 *
 * pythonfmu's binary expects a Python interpreter already in the process: in a non-Python
 * host (a C++ master, Simulink, OpenModelica) it crashes because it does not link libpython,
 * and hosts open FMUs with local symbol scope. This library is the FMU's binary instead:
 *   1. if the process has no Python, it loads the libpython recorded at build time with
 *      global scope and sets PYTHONHOME / PYTHONPATH (unless the environment already does),
 *      from resources/python_host.txt; if Python is loaded but not running (no Python host,
 *      or libpython preloaded), it starts it (see start_python) once it has checked that
 *      Python will find its standard library (check_stdlib: otherwise Python ends the
 *      process); then it opens pythonfmu's binary beside it. Every failure is a NULL
 *      from fmi2Instantiate with the reason logged;
 *   2. it forwards every FMI call, and reports fmi2Error where pythonfmu says fmi2Fatal:
 *      pythonfmu turns every Python exception (a bad parameter, say) into fmi2Fatal, but an
 *      exception corrupts one instance only, which is what fmi2Error means; such an
 *      instance refuses further calls and is not handed back to pythonfmu on
 *      fmi2FreeInstance (see there).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <fcntl.h>
#include <libgen.h>
#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fmi2Functions.h"

#ifndef INNER_SUFFIX
#define INNER_SUFFIX ".pythonfmu.so"
#endif

static void *inner = NULL;
static char load_error[2048] = "";
static pthread_mutex_t load_lock = PTHREAD_MUTEX_INITIALIZER;

#ifndef HOST_FILE_NAME
#define HOST_FILE_NAME "python_host.txt"   /* in resources/; models/build.py passes it */
#endif

/* The host file: libpython=, pythonhome=, pythonpath= and override_env= (the environment
 * variable that, when set, names another libpython; written by models/build.py). */
static void read_config(const char *resources, char *libpython, char *home, char *path,
                        char *override_env) {
    char file[PATH_MAX];
    snprintf(file, sizeof file, "%s/" HOST_FILE_NAME, resources);
    FILE *f = fopen(file, "r");
    if (!f) return;
    char line[PATH_MAX + 32];
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = 0;
        char *eq = strchr(line, '=');
        if (!eq) continue;
        *eq = 0;
        const char *v = eq + 1;
        if (!strcmp(line, "libpython")) snprintf(libpython, PATH_MAX, "%s", v);
        else if (!strcmp(line, "pythonhome")) snprintf(home, PATH_MAX, "%s", v);
        else if (!strcmp(line, "pythonpath")) snprintf(path, PATH_MAX, "%s", v);
        else if (!strcmp(line, "override_env")) snprintf(override_env, 128, "%s", v);
    }
    fclose(f);
}

typedef int (*IsInitializedFn)(void);
typedef void (*InitializeExFn)(int);
typedef void *(*SaveThreadFn)(void);
typedef const char *(*GetVersionFn)(void);

static int is_dir(const char *p) {
    struct stat st;
    return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

static int is_file(const char *p) {
    struct stat st;
    return stat(p, &st) == 0 && S_ISREG(st.st_mode);
}

/* Whether Python will find its standard library's `encodings` package, the first module it
 * imports: under PYTHONHOME (its first part: "prefix[:exec_prefix]") as lib/pythonX.Y/ or
 * lib/pythonXY.zip, or in a PYTHONPATH entry. Without it Py_InitializeEx does not return:
 * "Fatal Python error: init_fs_encoding ... No module named 'encodings'" ends the host. Only
 * checked when PYTHONHOME is set (from the environment or the host file): without it Python
 * searches for its own prefix, which cannot be asked before it starts. 0: found or not
 * checked; -1: load_error says what is missing. */
static int check_stdlib(void *py, const char *where) {
    const char *home = getenv("PYTHONHOME");
    if (!home || !*home) return 0;
    GetVersionFn version = (GetVersionFn)dlsym(py, "Py_GetVersion");
    int major = 0, minor = 0;
    if (!version || sscanf(version(), "%d.%d", &major, &minor) != 2) return 0;
    char prefix[PATH_MAX], probe[PATH_MAX + 64];
    snprintf(prefix, sizeof prefix, "%.*s", (int)strcspn(home, ":"), home);
    snprintf(probe, sizeof probe, "%s/lib/python%d.%d/encodings", prefix, major, minor);
    if (is_dir(probe)) return 0;
    snprintf(probe, sizeof probe, "%s/lib/python%d%d.zip", prefix, major, minor);
    if (is_file(probe)) return 0;
    const char *path = getenv("PYTHONPATH");
    for (const char *p = path; p && *p;) {
        size_t n = strcspn(p, ":");
        snprintf(probe, sizeof probe, "%.*s/encodings", (int)n, p);
        if (n && is_dir(probe)) return 0;
        p += n + (p[n] == ':');
    }
    snprintf(load_error, sizeof load_error,
             "Python %d.%d (%s) cannot start: no lib/python%d.%d/encodings (its standard "
             "library) under PYTHONHOME %s, nor in PYTHONPATH: set PYTHONHOME to that "
             "Python's installation prefix", major, minor, where, major, minor, home);
    return -1;
}

/* Start the interpreter unless it runs already. pythonfmu's binary would start it itself,
 * on a thread of its own, and finalize it when the first pythonfmu library of the process
 * is unloaded: other FMUs' Python objects then die with the libraries that made them
 * unloaded or half torn down, and the host crashes on exit (seen with the ecos CLI and
 * three FMUs, with or without LD_PRELOAD). Started here, pythonfmu sees a running Python
 * and leaves it alone; it is never finalized (the process exit reclaims it). No signal
 * handlers are installed: the host keeps its own. The check and the start are serialized
 * across every copy of this loader in the process (one per FMU) by flock on libpython. */
static int start_python(void *py, const char *where) {
    IsInitializedFn is_init = (IsInitializedFn)dlsym(py, "Py_IsInitialized");
    InitializeExFn init = (InitializeExFn)dlsym(py, "Py_InitializeEx");
    SaveThreadFn save = (SaveThreadFn)dlsym(py, "PyEval_SaveThread");
    if (!is_init || !init || !save) {
        snprintf(load_error, sizeof load_error, "%s lacks the Python C API", where);
        return -1;
    }
    int fd = open(where, O_RDONLY | O_CLOEXEC);
    if (fd >= 0) flock(fd, LOCK_EX);
    if (!is_init()) {
        init(0);
        save(); /* release the GIL: pythonfmu takes it per call (PyGILState_Ensure) */
    }
    if (fd >= 0) {
        flock(fd, LOCK_UN);
        close(fd);
    }
    return 0;
}

/* pythonfmu keeps its interpreter state in a static std::shared_ptr, destroyed at exit by
 * the C++ runtime (an exit handler registered when its library loads), and resets the same
 * pointer again in its ELF destructor finalizePythonInterpreter, which runs later: it then
 * decrements a freed control block (valgrind: a write into a block freed by an earlier exit
 * handler), and a later free() in the host, numpy's libgfortran say, aborts with a corrupt
 * heap (exit 134 in a plain C host). Registered after pythonfmu's library is loaded, this
 * handler runs before that C++ exit handler: it resets the pointer first, through
 * finalizePythonInterpreter itself, so that both later resets find it empty. */
static void finalize_pythonfmu_first(void) {
    void (*finalize)(void) = NULL;
    if (!inner) return;
    *(void **)&finalize = dlsym(inner, "finalizePythonInterpreter");
    if (finalize) finalize();
}

/* Load Python (if the host has none) and pythonfmu's binary; 0 on success. */
static int ensure_loaded(void) {
    pthread_mutex_lock(&load_lock);
    if (inner || load_error[0]) goto done;
    Dl_info info;
    if (!dladdr((void *)ensure_loaded, &info) || !info.dli_fname) {
        snprintf(load_error, sizeof load_error, "cannot find the FMU binary's own path");
        goto done;
    }
    char self[PATH_MAX], bindir[PATH_MAX], resources[PATH_MAX], inner_path[PATH_MAX];
    snprintf(self, sizeof self, "%s", info.dli_fname);
    snprintf(bindir, sizeof bindir, "%s", dirname(self));            /* binaries/linux64 */
    snprintf(self, sizeof self, "%s", info.dli_fname);
    char *stem = basename(self);
    char *dot = strrchr(stem, '.');
    if (dot) *dot = 0;
    snprintf(inner_path, sizeof inner_path, "%s/%s" INNER_SUFFIX, bindir, stem);
    snprintf(resources, sizeof resources, "%s/../../resources", bindir);

    char libpython[PATH_MAX] = "", home[PATH_MAX] = "", path[PATH_MAX] = "";
    void *py = RTLD_DEFAULT;
    void *probe = dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (!probe) {
        /* no Python in the process: load the recorded one, with global scope (Python's
           extension modules, numpy's say, resolve their Py* symbols against it) */
        char override_env[128] = "";
        read_config(resources, libpython, home, path, override_env);
        const char *override = override_env[0] ? getenv(override_env) : NULL;
        if (override && *override) snprintf(libpython, sizeof libpython, "%s", override);
        if (!libpython[0]) {
            snprintf(load_error, sizeof load_error,
                     "the host has no Python and %s/" HOST_FILE_NAME " names no libpython",
                     resources);
            goto done;
        }
        py = dlopen(libpython, RTLD_NOW | RTLD_GLOBAL);
        if (!py) {
            snprintf(load_error, sizeof load_error, "cannot load libpython %s: %s "
                     "(set %s to a libpython3.x.so)", libpython, dlerror(),
                     override_env[0] ? override_env : "the host file's override_env");
            goto done;
        }
        probe = dlsym(py, "Py_IsInitialized");
    }
    if (!probe || !((IsInitializedFn)probe)()) {
        /* Python is loaded (by us, or preloaded into the host) but not running: its home
           and path come from the environment, else from the host file */
        Dl_info pyinfo;
        if (!probe || !dladdr(probe, &pyinfo) || !pyinfo.dli_fname) {
            snprintf(load_error, sizeof load_error, "cannot locate libpython in the process");
            goto done;
        }
        if (!home[0] && !path[0]) {
            char unused[128];
            read_config(resources, libpython, home, path, unused);
        }
        if (home[0]) setenv("PYTHONHOME", home, 0);
        if (path[0]) setenv("PYTHONPATH", path, 0);
        char where[PATH_MAX];
        snprintf(where, sizeof where, "%s", pyinfo.dli_fname);
        if (check_stdlib(py, where) || start_python(py, where)) goto done;
    }
    inner = dlopen(inner_path, RTLD_NOW | RTLD_LOCAL);
    if (!inner)
        snprintf(load_error, sizeof load_error, "cannot load %s: %s", inner_path, dlerror());
    else
        atexit(finalize_pythonfmu_first);
done:
    pthread_mutex_unlock(&load_lock);
    return inner ? 0 : -1;
}

static void *sym(const char *name) {
    return ensure_loaded() ? NULL : dlsym(inner, name);
}

/* A host thread without a Python thread state (a C++ host's worker threads) gets one, kept
 * for the thread's life: pythonfmu takes the GIL with PyGILState_Ensure/Release around every
 * call, which on such a thread creates and destroys a thread state each time. Threads of a
 * Python host have their own and are left alone. */
typedef void *(*GetThisThreadStateFn)(void);
typedef int (*GILEnsureFn)(void);
static __thread int thread_primed = 0;
static void prime_thread(void) {
    static GetThisThreadStateFn this_state = NULL;
    static GILEnsureFn ensure = NULL;
    static SaveThreadFn save = NULL;
    thread_primed = 1;
    if (!this_state) {
        this_state = (GetThisThreadStateFn)dlsym(RTLD_DEFAULT, "PyGILState_GetThisThreadState");
        ensure = (GILEnsureFn)dlsym(RTLD_DEFAULT, "PyGILState_Ensure");
        save = (SaveThreadFn)dlsym(RTLD_DEFAULT, "PyEval_SaveThread");
    }
    if (!this_state || !ensure || !save || this_state()) return;
    ensure();   /* makes this thread's state (and takes the GIL) */
    save();     /* releases the GIL, keeps the state */
}
#define PRIME() do { if (!thread_primed) prime_thread(); } while (0)

static fmi2Status map_status(fmi2Status s) { return s == fmi2Fatal ? fmi2Error : s; }

/* Per instance, the handle the host gets: the host's callbacks, ours wrapping its logger,
 * pythonfmu's component, and whether pythonfmu reported fmi2Fatal for it. */
typedef struct Env {
    fmi2CallbackFunctions host, ours;
    fmi2Component component;
    int broken;
} Env;

/* pythonfmu reports an exception as "Fatal py exception encountered: [<call>] <C call>\n
 * <Type>('<text>')": say "<text> (Python <Type> in <call>)" instead, the FMU's own words
 * first. Anything else is left as it is. */
static void tidy_exception(char *buf, size_t size) {
    static const char head[] = "Fatal py exception encountered: [";
    char call[128], type[128], text[8192];
    const char *end_call, *last, *open;
    size_t n;
    if (strncmp(buf, head, sizeof head - 1) != 0) return;
    end_call = strchr(buf + sizeof head - 1, ']');
    last = strrchr(buf, '\n');
    if (!end_call || !last) return;
    last++;
    open = strchr(last, '(');
    n = strlen(last);
    if (!open || n < 4 || last[n - 1] != ')' || (open[1] != '\'' && open[1] != '"')) return;
    if (last[n - 2] != open[1] || open + 2 > last + n - 2) return;
    snprintf(call, sizeof call, "%.*s", (int)(end_call - buf - (sizeof head - 1)),
             buf + sizeof head - 1);
    snprintf(type, sizeof type, "%.*s", (int)(open - last), last);
    snprintf(text, sizeof text, "%.*s", (int)(last + n - 2 - (open + 2)), open + 2);
    snprintf(buf, size, "%s (Python %s in %s)", text, type, call);
}

static void wrap_logger(fmi2ComponentEnvironment e, fmi2String name, fmi2Status status,
                        fmi2String category, fmi2String message, ...) {
    Env *env = (Env *)e;
    if (!env->host.logger) return;
    char buf[16384];
    va_list ap;
    va_start(ap, message);
    vsnprintf(buf, sizeof buf, message ? message : "", ap);
    va_end(ap);
    tidy_exception(buf, sizeof buf);
    /* hand on the formatted text as the message itself (hosts written in Python do not
       apply varargs), with % doubled for hosts that format it again */
    char out[2 * sizeof buf];
    size_t j = 0;
    for (size_t i = 0; buf[i] && j + 2 < sizeof out; i++) {
        if (buf[i] == '%') out[j++] = '%';
        out[j++] = buf[i];
    }
    out[j] = 0;
    env->host.logger(env->host.componentEnvironment, name, map_status(status), category, out);
}

FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }

FMI2_Export fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                          fmi2String guid, fmi2String resourceLocation,
                                          const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn) {
    fmi2InstantiateTYPE *f = (fmi2InstantiateTYPE *)sym("fmi2Instantiate");
    if (!f) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                              "logStatusError", load_error[0] ? load_error :
                              "pythonfmu's binary has no fmi2Instantiate");
        return NULL;
    }
    Env *env = calloc(1, sizeof *env);
    if (!env) return NULL;
    if (functions) env->host = *functions;
    env->ours = env->host;
    env->ours.logger = wrap_logger;
    env->ours.componentEnvironment = env;
    PRIME();
    fmi2Component c = f(instanceName, fmuType, guid, resourceLocation, &env->ours, visible,
                        loggingOn);
    if (!c) { free(env); return NULL; }
    env->component = c;
    return env;
}

/* After a Python exception pythonfmu has already released the instance's Python objects
 * (and reported fmi2Fatal); its fmi2FreeInstance would release them a second time, and
 * the garbage collector of a Python host then crashes on the freed model class. So a
 * broken instance is only forgotten here (a small leak), and any other call on it is
 * refused with fmi2Error instead of touching the released objects. */
FMI2_Export void fmi2FreeInstance(fmi2Component c) {
    Env *env = (Env *)c;
    if (!env) return;
    fmi2FreeInstanceTYPE *f = (fmi2FreeInstanceTYPE *)sym("fmi2FreeInstance");
    PRIME();
    if (f && !env->broken) f(env->component);
    free(env);
}

static fmi2Status checked(Env *env, fmi2Status s) {
    if (s == fmi2Fatal) env->broken = 1;
    return map_status(s);
}

/* Forward a status-returning call to pythonfmu's component (the inner `c` shadows the
 * host's handle), fmi2Fatal reported as fmi2Error. */
#define FORWARD(name, params, args)                                         \
    FMI2_Export fmi2Status name params {                                    \
        static name##TYPE *f = NULL;                                        \
        Env *env = (Env *)c;                                                \
        if (!env) return fmi2Error;                                         \
        if (env->broken) {                                                  \
            if (env->host.logger)                                           \
                env->host.logger(env->host.componentEnvironment, "",        \
                                 fmi2Error, "logStatusError",               \
                                 "%s refused: the instance failed before",  \
                                 #name);                                    \
            return fmi2Error;                                               \
        }                                                                   \
        if (!f) f = (name##TYPE *)sym(#name);                               \
        if (!f) return fmi2Error;                                           \
        PRIME();                                                            \
        {                                                                   \
            fmi2Component c = env->component;                               \
            return checked(env, f args);                                    \
        }                                                                   \
    }

FORWARD(fmi2SetDebugLogging, (fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]),
        (c, on, n, cat))
FORWARD(fmi2SetupExperiment, (fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real t0,
                              fmi2Boolean stopDef, fmi2Real t1), (c, tolDef, tol, t0, stopDef, t1))
FORWARD(fmi2EnterInitializationMode, (fmi2Component c), (c))
FORWARD(fmi2ExitInitializationMode, (fmi2Component c), (c))
FORWARD(fmi2Terminate, (fmi2Component c), (c))
FORWARD(fmi2Reset, (fmi2Component c), (c))
FORWARD(fmi2GetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]),
        (c, vr, n, v))
FORWARD(fmi2GetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         fmi2Integer v[]), (c, vr, n, v))
FORWARD(fmi2GetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         fmi2Boolean v[]), (c, vr, n, v))
FORWARD(fmi2GetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                        fmi2String v[]), (c, vr, n, v))
FORWARD(fmi2SetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                      const fmi2Real v[]), (c, vr, n, v))
FORWARD(fmi2SetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         const fmi2Integer v[]), (c, vr, n, v))
FORWARD(fmi2SetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         const fmi2Boolean v[]), (c, vr, n, v))
FORWARD(fmi2SetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                        const fmi2String v[]), (c, vr, n, v))
FORWARD(fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))
FORWARD(fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate s), (c, s))
FORWARD(fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))
FORWARD(fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *n), (c, s, n))
FORWARD(fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n),
        (c, s, b, n))
FORWARD(fmi2DeSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], size_t n,
                                  fmi2FMUstate *s), (c, b, n, s))
FORWARD(fmi2GetDirectionalDerivative, (fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                       const fmi2ValueReference z[], size_t nz,
                                       const fmi2Real dv[], fmi2Real dz[]),
        (c, u, nu, z, nz, dv, dz))
FORWARD(fmi2SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      const fmi2Integer order[], const fmi2Real v[]),
        (c, vr, n, order, v))
FORWARD(fmi2GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference vr[],
                                       size_t n, const fmi2Integer order[], fmi2Real v[]),
        (c, vr, n, order, v))
FORWARD(fmi2DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior),
        (c, t, h, noSetPrior))
FORWARD(fmi2CancelStep, (fmi2Component c), (c))
FORWARD(fmi2GetStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Status *v), (c, k, v))
FORWARD(fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Real *v), (c, k, v))
FORWARD(fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Integer *v),
        (c, k, v))
FORWARD(fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v),
        (c, k, v))
FORWARD(fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind k, fmi2String *v),
        (c, k, v))
