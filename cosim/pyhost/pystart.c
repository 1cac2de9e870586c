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
 * A Python interpreter as the host (the program links libpython or contains it) starts
 * Python itself: then nothing is done here.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <link.h>
#include <string.h>

/* the calls of the stable C API used here (no Python headers needed to build) */
extern int Py_IsInitialized(void);
extern void Py_InitializeEx(int initsigs);
extern void *PyEval_SaveThread(void);

static int program_is_python = 0;
static ElfW(Addr) prog_lo = 0, prog_hi = 0;   /* the main program's loaded segments */

/* the main program (first object) needs libpython: it is a Python interpreter */
static int look(struct dl_phdr_info *info, size_t size, void *data) {
    (void)size; (void)data;
    const ElfW(Dyn) *dyn = NULL;
    for (int j = 0; j < info->dlpi_phnum; j++) {
        const ElfW(Phdr) *ph = &info->dlpi_phdr[j];
        if (ph->p_type == PT_DYNAMIC)
            dyn = (const ElfW(Dyn) *)(info->dlpi_addr + ph->p_vaddr);
        if (ph->p_type == PT_LOAD) {
            ElfW(Addr) lo = info->dlpi_addr + ph->p_vaddr, hi = lo + ph->p_memsz;
            if (!prog_lo || lo < prog_lo) prog_lo = lo;
            if (hi > prog_hi) prog_hi = hi;
        }
    }
    const char *strtab = NULL;
    for (const ElfW(Dyn) *d = dyn; d && d->d_tag != DT_NULL; d++)
        if (d->d_tag == DT_STRTAB) strtab = (const char *)d->d_un.d_ptr;
    for (const ElfW(Dyn) *d = dyn; d && strtab && d->d_tag != DT_NULL; d++)
        if (d->d_tag == DT_NEEDED && strncmp(strtab + d->d_un.d_val, "libpython", 9) == 0)
            program_is_python = 1;
    return 1; /* the first object only */
}

__attribute__((constructor)) static void cosim_pystart(void) {
    dl_iterate_phdr(look, NULL);
    /* a program that contains Python (an interpreter linked statically) */
    ElfW(Addr) py_main = (ElfW(Addr))dlsym(RTLD_DEFAULT, "Py_BytesMain");
    if (py_main && py_main >= prog_lo && py_main < prog_hi) program_is_python = 1;
    if (!program_is_python && !Py_IsInitialized()) {
        Py_InitializeEx(0);
        PyEval_SaveThread(); /* release the GIL: pythonfmu takes it per call */
    }
}
