/*
 * pystart: start the Python interpreter when a host process loads this library
 * (LD_PRELOAD), for FMUs that embed Python without linking libpython (pythonfmu).
 *
 * Built by `cosim doctor` against one libpython (NEEDED, with its directory as RUNPATH), so
 * preloading this library alone puts libpython in the process's global symbol scope, where
 * pythonfmu's binary resolves the Python C API. The interpreter is started here, not by
 * pythonfmu: pythonfmu would finalize it when its first library is unloaded, under the
 * feet of the other FMUs' Python objects (the host then crashes on exit). Started here, it
 * is never finalized; no signal handlers are installed (the host keeps its own).
 */
/* the three calls of the stable C API used here (no Python headers needed to build) */
extern int Py_IsInitialized(void);
extern void Py_InitializeEx(int initsigs);
extern void *PyEval_SaveThread(void);

__attribute__((constructor)) static void cosim_pystart(void) {
    if (!Py_IsInitialized()) {
        Py_InitializeEx(0);
        PyEval_SaveThread(); /* release the GIL: pythonfmu takes it per call */
    }
}
