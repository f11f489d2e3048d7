/* fault_alloc.c: allocation failure at each allocation of a create path.  For N = 1, 2, ...
 * the N-th allocation made inside the call fails (NULL), every other one succeeds; the call
 * must then return a clean error (NULL or an error status, with a message that says memory
 * ran out), never crash, and leave nothing allocated; once N passes the number of
 * allocations the call makes, it succeeds and its destroy frees everything.
 *
 * The allocator: this program defines malloc, calloc, realloc, free and the aligned
 * allocators over glibc's own entry points (__libc_malloc, ...), so the allocations of the
 * shared libraries the call goes through (cJSON, CVODES, ODE, assimp, libstdc++) are failed
 * too.  Outstanding allocations are counted in a pointer set (a leak is an allocation made
 * inside the call and not freed by the time the call and its destroy returned).  A crash is
 * caught in a child process; the faulting frame and the failed allocation's call site are
 * named (our code, or which shared library).
 *
 * Under AddressSanitizer this program cannot replace the allocator: it is built with
 * -Wl,--wrap=malloc,... instead (FAULT_WRAP), which fails and counts the allocations of our
 * own code only (libbhl is linked statically); ASan then checks every error path for
 * use-after-free and double free.
 *
 * usage: fault_alloc PATH SOURCE_DIR WORK_DIR
 *   PATH: model_load scenario_load scenario_load_csv sim_create circuit_create mech_create
 *         server_create mesh_load renderer_create replay_open
 * A path whose third-party code crashes on a failed allocation is reported and excluded per
 * library (see EXCLUDED below and docs/hardening.md); a crash anywhere else fails the test.
 */
#include "bhl/bhl.h"
#include "bhl/hydraulics.h"
#include "bhl/mech.h"
#include "bhl/mesh.h"
#include "bhl/model.h"
#include "bhl/render.h"
#include "bhl/scenario.h"
#include "bhl/sim.h"
#include "common/util.h"
#include "session/recording.h"
#include "net/server.h"

#include <dlfcn.h>
#include <errno.h>
#include <execinfo.h>
#include <malloc.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <ucontext.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

/* ---------------------------------------------------------------- the failing allocator */

#define SET_SIZE (1 << 20) /* open addressing, pointers allocated while armed */

static void *live[SET_SIZE];
static unsigned used[SET_SIZE]; /* slots written since the last forget_all */
static long n_used;
static volatile long n_live;
static volatile int lock_;
static volatile int armed;       /* count (and fail) allocations */
static volatile long n_alloc;    /* allocations since armed */
static volatile long fail_at;    /* the allocation to fail (1-based), 0: none */
static volatile int failed;      /* the failure happened */
static volatile int in_trace;    /* backtrace() running: pass through */
static void *fail_trace[24];     /* where the failed allocation was made */
static volatile int fail_depth;

/* the renderer through the create call's status (BHL_OK with *r set, else *r = NULL) */
static int renderer_create(const bhl_model *m, const bhl_render_opts *o, bhl_renderer **r,
                           char *err, size_t errlen)
{
    int status;
    *r = bhl_renderer_create(m, o, &status, err, errlen);
    return status;
}

static void lock(void)
{
    while (__atomic_test_and_set(&lock_, __ATOMIC_ACQUIRE)) {
    }
}
static void unlock(void)
{
    __atomic_clear(&lock_, __ATOMIC_RELEASE);
}

static size_t slot(void *p)
{
    uintptr_t h = (uintptr_t)p;
    h ^= h >> 17;
    h *= 0xed5ad4bbu;
    h ^= h >> 11;
    return (size_t)h & (SET_SIZE - 1);
}

/* trace mode (a try that leaked, run again): where every tracked allocation was made */
#define TRACE_DEPTH 12
static void *(*alloc_trace)[TRACE_DEPTH]; /* per slot, mmap'ed when first needed */
static volatile int trace_mode;

void fault_shim_track(void *p);
void fault_shim_track(void *p)
{
    if (!p) return;
    void *tr[TRACE_DEPTH] = {0};
    if (trace_mode && !in_trace) {
        in_trace = 1;
        backtrace(tr, TRACE_DEPTH);
        in_trace = 0;
    }
    lock();
    size_t i = slot(p);
    for (size_t k = 0; k < SET_SIZE; k++, i = (i + 1) & (SET_SIZE - 1)) {
        if (!live[i] || live[i] == (void *)1) {
            if (!live[i] && n_used < SET_SIZE) used[n_used++] = (unsigned)i;
            live[i] = p;
            if (trace_mode && alloc_trace) memcpy(alloc_trace[i], tr, sizeof tr);
            n_live++;
            break;
        }
    }
    unlock();
}

void fault_shim_untrack(void *p);
void fault_shim_untrack(void *p)
{
    if (!p || !n_live) return;
    lock();
    size_t i = slot(p);
    for (size_t k = 0; k < SET_SIZE && live[i]; k++, i = (i + 1) & (SET_SIZE - 1)) {
        if (live[i] == p) {
            live[i] = (void *)1; /* tombstone */
            n_live--;
            break;
        }
    }
    unlock();
}

static void forget_all(void)
{
    lock();
    for (long k = 0; k < n_used; k++) live[used[k]] = NULL;
    n_used = 0;
    n_live = 0;
    unlock();
}

/* one more allocation: 1 if this one must fail */
/* ours_only: count (and fail) only allocations called from this executable's code (libbhl
 * is linked in statically), not those of the shared libraries */
static volatile int ours_only;
extern char __executable_start[], etext[];

/* is an allocation from this call site counted (and tracked) */
static int counted(void *caller)
{
    return !ours_only || ((char *)caller >= __executable_start && (char *)caller < etext);
}

int fault_shim_should_fail(void *caller);
int fault_shim_should_fail(void *caller)
{
    if (!armed || in_trace) return 0;
    if (!counted(caller)) return 0;
    long n = __atomic_add_fetch(&n_alloc, 1, __ATOMIC_RELAXED);
    if (n != fail_at) return 0;
    failed = 1;
    in_trace = 1;
    fail_depth = backtrace(fail_trace, 24);
    in_trace = 0;
    errno = ENOMEM;
    return 1;
}

#ifdef FAULT_WRAP
void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t m);
void *__real_realloc(void *p, size_t n);
void __real_free(void *p);
void *__wrap_malloc(size_t n);
void *__wrap_calloc(size_t n, size_t m);
void *__wrap_realloc(void *p, size_t n);
void __wrap_free(void *p);
#define SYS_MALLOC  __real_malloc
#define SYS_CALLOC  __real_calloc
#define SYS_REALLOC __real_realloc
#define SYS_FREE    __real_free
#define MALLOC      __wrap_malloc
#define CALLOC      __wrap_calloc
#define REALLOC     __wrap_realloc
#define FREE        __wrap_free
#else
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void __libc_free(void *);
extern void *__libc_memalign(size_t, size_t);
#define SYS_MALLOC  __libc_malloc
#define SYS_CALLOC  __libc_calloc
#define SYS_REALLOC __libc_realloc
#define SYS_FREE    __libc_free
#define MALLOC      malloc
#define CALLOC      calloc
#define REALLOC     realloc
#define FREE        free
#endif

void *MALLOC(size_t n)
{
    if (fault_shim_should_fail(__builtin_return_address(0))) return NULL;
    void *p = SYS_MALLOC(n);
    if (armed && counted(__builtin_return_address(0))) fault_shim_track(p);
    return p;
}

void *CALLOC(size_t a, size_t b)
{
    if (fault_shim_should_fail(__builtin_return_address(0))) return NULL;
    void *p = SYS_CALLOC(a, b);
    if (armed && counted(__builtin_return_address(0))) fault_shim_track(p);
    return p;
}

void *REALLOC(void *old, size_t n)
{
    if (old && n == 0) {
        fault_shim_untrack(old);
        return SYS_REALLOC(old, n);
    }
    if (fault_shim_should_fail(__builtin_return_address(0))) return NULL;
    void *p = SYS_REALLOC(old, n);
    if (p) {
        fault_shim_untrack(old);
        if (armed && counted(__builtin_return_address(0))) fault_shim_track(p);
    }
    return p;
}

void FREE(void *p)
{
    fault_shim_untrack(p);
    SYS_FREE(p);
}

#ifndef FAULT_WRAP
void *fault_shim_aligned(size_t align, size_t n, void *caller);
void *fault_shim_aligned(size_t align, size_t n, void *caller)
{
    if (fault_shim_should_fail(caller)) return NULL;
    void *p = __libc_memalign(align, n);
    if (armed && counted(caller)) fault_shim_track(p);
    return p;
}
int posix_memalign(void **out, size_t align, size_t n)
{
    void *p = fault_shim_aligned(align, n, __builtin_return_address(0));
    if (!p) return ENOMEM;
    *out = p;
    return 0;
}
void *aligned_alloc(size_t align, size_t n)
{
    return fault_shim_aligned(align, n, __builtin_return_address(0));
}
void *memalign(size_t align, size_t n)
{
    return fault_shim_aligned(align, n, __builtin_return_address(0));
}
void *valloc(size_t n)
{
    return fault_shim_aligned((size_t)sysconf(_SC_PAGESIZE), n, __builtin_return_address(0));
}
#endif


/* ---------------------------------------------------------------- the create paths */

static const char *SRC, *WORK;
static bhl_model *model; /* loaded before arming (paths other than model_load) */

typedef struct outcome {
    int made;        /* the object was created (and destroyed) */
    int status;      /* the error status when the call has one (else -1) */
    char msg[512];   /* the error message */
} outcome;

static void path_of(char *buf, size_t n, const char *rel)
{
    snprintf(buf, n, "%s/%s", SRC, rel);
}

static void p_model_load(outcome *o)
{
    char p[1024];
    path_of(p, sizeof p, "assets/machines/hmk102b.json");
    bhl_model *m = bhl_model_load(p, o->msg, sizeof o->msg);
    o->made = m != NULL;
    bhl_model_free(m);
}

static void p_scenario(outcome *o, const char *rel)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", WORK, rel);
    bhl_scenario *s = bhl_scenario_load(p, o->msg, sizeof o->msg);
    o->made = s != NULL;
    bhl_scenario_free(s);
}
static void p_scenario_load(outcome *o)
{
    p_scenario(o, "scenario.json");
}
static void p_scenario_load_csv(outcome *o)
{
    p_scenario(o, "scenario_csv.json");
}

static void p_sim_create(outcome *o)
{
    bhl_sim_init in = bhl_sim_default_init(model);
    bhl_sim *s = bhl_sim_create(model, &in, o->msg, sizeof o->msg);
    o->made = s != NULL;
    bhl_sim_destroy(s);
}

static void p_circuit_create(outcome *o)
{
    bhl_circuit_init ci = {0};
    ci.p_lift_head = 34e5;
    ci.x_lift = model->mech.lift.initial_extension;
    ci.x_bucket = model->mech.bucket.initial_extension;
    bhl_solver_opts so = bhl_solver_default();
    bhl_circuit *c = bhl_circuit_create(model, &ci, &so, o->msg, sizeof o->msg);
    o->made = c != NULL;
    bhl_circuit_destroy(c);
}

static void p_mech_create(outcome *o)
{
    bhl_mech_opts mo = bhl_mech_default_opts();
    bhl_mech *m = bhl_mech_create(model, model->mech.lift.initial_extension,
                                  model->mech.bucket.initial_extension, 0, 1e-3, &mo, o->msg,
                                  sizeof o->msg);
    o->made = m != NULL;
    bhl_mech_destroy(m);
}

/* the server around a simulation made before arming */
static bhl_sim *server_sim;
static void p_server_create(outcome *o)
{
    bhl_machine mc;
    memset(&mc, 0, sizeof mc);
    bhl_machine_wrap_sim(&mc, server_sim, model, 1e-3);
    bhl_sim_init in = bhl_sim_default_init(model);
    bhl_server_opts so = bhl_server_default_opts();
    char rec[1024];
    snprintf(rec, sizeof rec, "%s/server.rec", WORK);
    so.port = 0;
    so.record_path = rec;
    so.log = 0;
    bhl_server *s = bhl_server_create(model, &mc, &in, NULL, &so, o->msg, sizeof o->msg);
    o->made = s != NULL;
    bhl_server_destroy(s);
}

static void p_mesh_load(outcome *o)
{
    char p[1024];
    path_of(p, sizeof p, "assets/stl/part1.stl");
    bhl_mesh_limits lim = bhl_mesh_default_limits();
    bhl_mesh *m = bhl_mesh_load(p, &lim, NULL, o->msg, sizeof o->msg);
    o->made = m != NULL;
    bhl_mesh_free(m);
}

/* the meshes loaded once (bhl_mesh_load has its own path): the renderer borrows them */
static bhl_mesh *body_mesh[BHL_MAX_BODIES], *context_mesh[BHL_MAX_STATIC];
static void load_meshes(void)
{
    char p[1400], err[BHL_ERRLEN];
    bhl_mesh_limits lim = bhl_mesh_default_limits();
    for (int i = 0; i < model->mech.n_bodies; i++) {
        snprintf(p, sizeof p, "%s/%s", model->mesh_dir, model->mech.bodies[i].mesh);
        body_mesh[i] = bhl_mesh_load(p, &lim, NULL, err, sizeof err);
    }
    for (int i = 0; i < model->mech.n_context; i++) {
        snprintf(p, sizeof p, "%s/%s", model->mesh_dir, model->mech.context[i].mesh);
        context_mesh[i] = bhl_mesh_load(p, &lim, NULL, err, sizeof err);
    }
}

static void p_renderer_create(outcome *o)
{
    bhl_render_opts ro = bhl_render_default_opts();
    ro.width = 64;
    ro.height = 48;
    ro.aa = BHL_AA_NONE;
    ro.png_workers = 1;
    ro.queue_frames = 2;
    ro.tune_malloc = 0;
    ro.body_meshes = (const bhl_mesh *const *)body_mesh;
    ro.context_meshes = (const bhl_mesh *const *)context_mesh;
    bhl_renderer *r = NULL;
    o->status = renderer_create(model, &ro, &r, o->msg, sizeof o->msg);
    o->made = r != NULL;
    bhl_renderer_destroy(r);
}

static void p_replay_open(outcome *o)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/server.rec", WORK);
    bhl_replay *r = bhl_replay_open(p, NULL, o->msg, sizeof o->msg);
    o->made = r != NULL;
    bhl_replay_close(r);
}

static const struct path {
    const char *name;
    void (*fn)(outcome *);
    int has_status;
    /* 1: fail only our own allocations: Mesa's llvmpipe compiles shaders with LLVM, which
     * makes tens of thousands of allocations per context and aborts on the first that fails
     * ("LLVM ERROR: out of memory", std::bad_alloc), by design */
    int ours_only;
} paths[] = {
    {"model_load", p_model_load, 0, 0},
    {"scenario_load", p_scenario_load, 0, 0},
    {"scenario_load_csv", p_scenario_load_csv, 0, 0},
    {"sim_create", p_sim_create, 0, 0},
    {"circuit_create", p_circuit_create, 0, 0},
    {"mech_create", p_mech_create, 0, 0},
    {"server_create", p_server_create, 0, 0},
    {"mesh_load", p_mesh_load, 0, 0},
    {"renderer_create", p_renderer_create, 1, 1},
    {"replay_open", p_replay_open, 0, 0},
};

/* ---------------------------------------------------------------- where things happened */

/* the object file an address belongs to: "ours" for this executable (libbhl is static) */
static void who(void *addr, char *out, size_t n)
{
    Dl_info di;
    static void *self_base;
    if (!self_base) {
        Dl_info me;
        if (dladdr((void *)&who, &me)) self_base = me.dli_fbase;
    }
    if (!dladdr(addr, &di) || !di.dli_fname) {
        snprintf(out, n, "?");
        return;
    }
    if (di.dli_fbase == self_base) {
        /* static functions have no dynamic symbol: the offset (addr2line -e EXE) */
        if (di.dli_sname) snprintf(out, n, "ours:%s", di.dli_sname);
        else snprintf(out, n, "ours:+0x%lx", (unsigned long)((char *)addr - (char *)di.dli_fbase));
        return;
    }
    const char *base = strrchr(di.dli_fname, '/');
    snprintf(out, n, "%s:%s", base ? base + 1 : di.dli_fname, di.dli_sname ? di.dli_sname : "?");
}

/* system libraries that only pass an allocation through (not the code that made it) */
static int is_passthrough(const char *w)
{
    return !strncmp(w, "libc.so", 7) || !strncmp(w, "libstdc++", 9) || !strncmp(w, "libgcc", 6) ||
           !strncmp(w, "ours:fault_shim", 15) || !strncmp(w, "ours:malloc", 11) ||
           !strncmp(w, "ours:calloc", 11) || !strncmp(w, "ours:realloc", 12) ||
           !strncmp(w, "ours:posix_memalign", 19) ||
           !strncmp(w, "ours:__wrap", 11) || !strncmp(w, "ours:memalign", 13);
}

/* the first frame of a trace that is not the allocator or a pass-through */
static void first_real(void *const *tr, int depth, char *out, size_t n)
{
    snprintf(out, n, "?");
    for (int i = 0; i < depth; i++) {
        char w[256];
        who(tr[i], w, sizeof w);
        if (is_passthrough(w)) continue;
        snprintf(out, n, "%s", w);
        return;
    }
}

/* shared with the parent across a crash */
typedef struct shared {
    long current;         /* N being tried */
    int crashed_sig;
    void *crash_trace[32];
    int crash_depth;
    void *fail_trace[24];
    int fail_depth;
    long total;           /* allocations of the successful call */
    long next;            /* where a restarted child continues */
    int done;
} shared;
static shared *sh;

static void on_crash(int sig, siginfo_t *si, void *ucv)
{
    (void)si;
    sh->crashed_sig = sig;
    in_trace = 1;
    /* the faulting instruction first, then the frames below the signal trampoline */
    void *bt[34];
    int d = backtrace(bt, 34);
    void *pc = NULL;
#if defined(__x86_64__)
    pc = (void *)((ucontext_t *)ucv)->uc_mcontext.gregs[REG_RIP];
#elif defined(__aarch64__)
    pc = (void *)((ucontext_t *)ucv)->uc_mcontext.pc;
#endif
    int k = 0, from = d > 2 ? 2 : d;
    if (pc) sh->crash_trace[k++] = pc;
    for (int i = from; i < d && k < 32; i++) sh->crash_trace[k++] = bt[i];
    sh->crash_depth = k;
    memcpy(sh->fail_trace, fail_trace, sizeof fail_trace);
    sh->fail_depth = fail_depth;
    signal(sig, SIG_DFL);
    raise(sig);
}

/* an error message that says memory ran out */
static int says_oom(const char *m)
{
    return strstr(m, "out of memory") || strstr(m, "Cannot allocate memory") ||
           strstr(m, "memory request failed") ||
           strstr(m, "memory allocation") || strstr(m, "ENOMEM") || strstr(m, "allocat");
}

/* third-party libraries known to crash on a failed allocation, excluded with the reason
 * (docs/hardening.md); a crash there is reported, not failed */
static const struct excluded {
    const char *lib; /* object-file name prefix of the crashing frame */
    const char *why;
} EXCLUDED[] = {
    {"libsundials", "SUNDIALS 6.4 (Debian 12) does not check every allocation: N_VClone uses "
                    "the clone before checking it, SUNLogger_Create/Destroy and CVodeFree after "
                    "a CVodeInit that failed part-way dereference what was never allocated"},
    {"libode", "ODE 0.16 allocates with C++ new without catching std::bad_alloc (terminate, "
               "abort) and uses some dAlloc results unchecked"},
    {"libLLVM", "LLVM (llvmpipe's shader compiler) aborts on allocation failure by design"},
    {"libgallium", "Mesa's gallium drivers do not check every allocation"},
    {"libOSMesa", "Mesa does not check every allocation"},
    {"libassimp", "assimp does not check every allocation"},
};

static const char *excluded_reason(const char *w)
{
    for (size_t i = 0; i < sizeof EXCLUDED / sizeof EXCLUDED[0]; i++)
        if (!strncmp(w, EXCLUDED[i].lib, strlen(EXCLUDED[i].lib))) return EXCLUDED[i].why;
    return NULL;
}

/* ---------------------------------------------------------------- the driver */

#define MAX_MSGS 64
typedef struct tally {
    char msg[MAX_MSGS][200];
    long first[MAX_MSGS], count[MAX_MSGS];
    int n;
} tally;

static void tally_add(tally *t, const char *m, long at)
{
    for (int i = 0; i < t->n; i++)
        if (!strcmp(t->msg[i], m)) {
            t->count[i]++;
            return;
        }
    if (t->n < MAX_MSGS) {
        snprintf(t->msg[t->n], sizeof t->msg[0], "%s", m);
        t->first[t->n] = at;
        t->count[t->n++] = 1;
    }
}

/* a try that leaked, again with every allocation's call site recorded: "lib:symbol xN, ..."
 * of what stayed allocated */
static void trace_leaks(const struct path *p, long n, char *out, size_t len)
{
    if (!alloc_trace) {
        alloc_trace = mmap(NULL, sizeof(void *[TRACE_DEPTH]) * SET_SIZE, PROT_READ | PROT_WRITE,
                           MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        if (alloc_trace == MAP_FAILED) {
            alloc_trace = NULL;
            snprintf(out, len, "?");
            return;
        }
    }
    outcome o;
    memset(&o, 0, sizeof o);
    forget_all();
    n_alloc = 0;
    failed = 0;
    fail_at = n;
    trace_mode = 1;
    armed = 1;
    p->fn(&o);
    armed = 0;
    trace_mode = 0;
    tally t = {0};
    for (long k = 0; k < n_used; k++) {
        unsigned i = used[k];
        if (!live[i] || live[i] == (void *)1) continue;
        char w[256];
        int d = 0;
        while (d < TRACE_DEPTH && alloc_trace[i][d]) d++;
        first_real(alloc_trace[i], d, w, sizeof w);
        tally_add(&t, w, n);
    }
    out[0] = '\0';
    for (int k = 0; k < t.n; k++) {
        size_t used_len = strlen(out);
        snprintf(out + used_len, len - used_len, "%s%s x%ld", k ? ", " : "", t.msg[k], t.count[k]);
    }
    forget_all();
}

/* the tries from sh->next on, in this process, until success or a crash; lines to `log` */
static void child_loop(const struct path *p, FILE *log)
{
    /* debugging aid: FAULT_ONLY=N tries that one allocation only */
    int only = getenv("FAULT_ONLY") != NULL;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_sigaction = on_crash;
    sa.sa_flags = SA_SIGINFO;
    sigaction(SIGSEGV, &sa, NULL);
    sigaction(SIGBUS, &sa, NULL);
    sigaction(SIGABRT, &sa, NULL);
    sigaction(SIGFPE, &sa, NULL);
    sigaction(SIGILL, &sa, NULL);
    for (long n = sh->next;; n++) {
        outcome o;
        memset(&o, 0, sizeof o);
        o.status = -1;
        sh->current = n;
        forget_all();
        n_alloc = 0;
        failed = 0;
        fail_depth = 0;
        fail_at = n;
        armed = 1;
        p->fn(&o);
        armed = 0;
        long leaked = n_live, total = n_alloc;
        char site[256] = "-", leak_sites[600] = "";
        if (failed) first_real(fail_trace, fail_depth, site, sizeof site);
        if (leaked) trace_leaks(p, n, leak_sites, sizeof leak_sites);
        /* N FAILED MADE STATUS LEAKED SITE|LEAK_SITES|MESSAGE */
        fprintf(log, "%ld %d %d %d %ld %s|%s|%s\n", n, failed, o.made, o.status, leaked, site,
                leak_sites, o.msg);
        fflush(log);
        if (!failed || only) {
            sh->total = total;
            sh->done = 1;
            return;
        }
    }
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: fault_alloc PATH SOURCE_DIR WORK_DIR\n");
        return 2;
    }
    SRC = argv[2], WORK = argv[3];
    const struct path *p = NULL;
    for (size_t i = 0; i < sizeof paths / sizeof paths[0]; i++)
        if (!strcmp(paths[i].name, argv[1])) p = &paths[i];
    if (!p) {
        fprintf(stderr, "fault_alloc: unknown path %s\n", argv[1]);
        return 2;
    }
#if defined(FAULT_WRAP)
    printf("%s: allocations of bhlsim's own code only (sanitizer build: --wrap, ASan checks the "
           "error paths)\n", p->name);
#else
    ours_only = p->ours_only;
    if (ours_only)
        printf("%s: allocations of bhlsim's own code only (the shared libraries' are not failed: "
               "LLVM aborts on a failed allocation by design)\n", p->name);
#endif
    if (bhl_mkdirs(WORK) != 0) {
        fprintf(stderr, "fault_alloc: cannot create %s: %s\n", WORK, strerror(errno));
        return 1;
    }
    /* inputs: a scenario inline and one with recorded inputs, a recording */
    char buf[1200], buf2[1200];
    snprintf(buf, sizeof buf, "%s/assets/machines/hmk102b.json", SRC);
    char err[BHL_ERRLEN];
    model = bhl_model_load(buf, err, sizeof err);
    if (!model) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    const char *copies[][2] = {{"tests/fault/data/scenario.json", "scenario.json"},
                               {"tests/fault/data/scenario_csv.json", "scenario_csv.json"},
                               {"tests/fault/data/inputs.csv", "inputs.csv"},
                               {"assets/machines/hmk102b.json", "machine.json"}};
    for (size_t i = 0; i < sizeof copies / sizeof copies[0]; i++) {
        snprintf(buf, sizeof buf, "%s/%s", SRC, copies[i][0]);
        snprintf(buf2, sizeof buf2, "%s/%s", WORK, copies[i][1]);
        FILE *a = fopen(buf, "rb"), *b = fopen(buf2, "wb");
        int c;
        while (a && b && (c = fgetc(a)) != EOF) fputc(c, b);
        if (a) fclose(a);
        if (b) fclose(b);
    }
    if (!strcmp(p->name, "renderer_create")) load_meshes();
    bhl_sim_init in = bhl_sim_default_init(model);
    server_sim = bhl_sim_create(model, &in, err, sizeof err);
    if (!server_sim) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    /* a short recording for replay_open: a server made and stepped a few times */
    {
        outcome o;
        memset(&o, 0, sizeof o);
        bhl_machine mc;
        memset(&mc, 0, sizeof mc);
        bhl_machine_wrap_sim(&mc, server_sim, model, 1e-3);
        bhl_server_opts so = bhl_server_default_opts();
        snprintf(buf, sizeof buf, "%s/server.rec", WORK);
        so.port = 0;
        so.record_path = buf;
        so.log = 0;
        bhl_server *s = bhl_server_create(model, &mc, &in, NULL, &so, err, sizeof err);
        if (!s) {
            fprintf(stderr, "%s\n", err);
            return 1;
        }
        for (int k = 0; k < 20; k++) bhl_server_step_once(s);
        bhl_server_close_recording(s);
        bhl_server_destroy(s);
    }
    /* warm-up: one-time initialisation of the libraries (not part of a call's allocations);
     * backtrace() loads its unwinder once */
    void *tr[4];
    backtrace(tr, 4);
    {
        outcome o;
        memset(&o, 0, sizeof o);
        o.status = -1;
        p->fn(&o);
        if (!o.made) {
            if (!strcmp(p->name, "renderer_create") && o.status == BHL_EUNAVAIL) {
                printf("skipped: no OSMesa context here: %s\n", o.msg);
                return 77;
            }
            fprintf(stderr, "FAIL: %s does not succeed without a fault: %s\n", p->name, o.msg);
            return 1;
        }
    }

    sh = mmap(NULL, sizeof *sh, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (sh == MAP_FAILED) return 1;
    memset(sh, 0, sizeof *sh);
    sh->next = getenv("FAULT_ONLY") ? atol(getenv("FAULT_ONLY")) : 1;
    char logp[1200];
    snprintf(logp, sizeof logp, "%s/%s.log", WORK, p->name);
    FILE *log = fopen(logp, "w");
    if (!log) return 1;
    char child_err[1200];
    snprintf(child_err, sizeof child_err, "%s/%s.stderr", WORK, p->name);
    remove(child_err);
    int failures = 0, crashes_excluded = 0;
    tally msgs = {0}, fallbacks = {0};
    char excluded_seen[512] = "";
    /* children: each continues after the previous one's crash */
    while (!sh->done) {
        sh->crashed_sig = 0;
        fflush(stdout);
        fflush(log);
        pid_t pid = fork();
        if (pid < 0) return 1;
        if (pid == 0) {
            /* what third-party code prints when its allocations fail (CVODES, libstdc++'s
             * terminate) goes to a file, not into the test's report */
            if (!freopen(child_err, "a", stderr)) _exit(1);
            setvbuf(stderr, NULL, _IONBF, 0); /* no stdio buffer allocated inside a call */
            child_loop(p, log);
            fflush(log);
            _exit(0);
        }
        int st;
        while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
        }
        if (WIFEXITED(st) && WEXITSTATUS(st) == 0 && sh->done) break;
        /* a crash at sh->current */
        char at[256], site[256];
        first_real(sh->crash_trace, sh->crash_depth, at, sizeof at);
        first_real(sh->fail_trace, sh->fail_depth, site, sizeof site);
        const char *why = excluded_reason(at);
        int sig = sh->crashed_sig ? sh->crashed_sig : (WIFSIGNALED(st) ? WTERMSIG(st) : -1);
        if (why) {
            crashes_excluded++;
            if (crashes_excluded <= 5)
                printf("excluded N=%ld: signal %d in %s after the allocation failed in %s: %s\n",
                       sh->current, sig, at, site, why);
            char lib[128];
            snprintf(lib, sizeof lib, "%.*s", (int)strcspn(at, ":"), at);
            if (!strstr(excluded_seen, lib) &&
                strlen(excluded_seen) + strlen(lib) + 3 < sizeof excluded_seen) {
                strcat(excluded_seen, excluded_seen[0] ? ", " : "");
                strcat(excluded_seen, lib);
            }
        } else {
            failures++;
            printf("FAIL N=%ld: signal %d in %s after the allocation failed in %s\n", sh->current,
                   sig, at, site);
            for (int i = 0; i < sh->crash_depth && i < 16; i++) {
                char w[256];
                who(sh->crash_trace[i], w, sizeof w);
                printf("    #%d %s\n", i, w);
            }
        }
        sh->next = sh->current + 1;
        if (sh->next > 2000000) break;
    }
    fclose(log);

    /* the verdict of every try */
    log = fopen(logp, "r");
    char line[2000];
    long tries = 0, leaks = 0, unclear = 0, succeeded_anyway = 0, leaks_excluded = 0;
    while (log && fgets(line, sizeof line, log)) {
        long n, leaked;
        int fl, made, status, off = 0;
        if (sscanf(line, "%ld %d %d %d %ld %n", &n, &fl, &made, &status, &leaked, &off) != 5)
            continue;
        line[strcspn(line, "\n")] = '\0';
        char *site = line + off, *lsites = strchr(site, '|'), *msg = NULL;
        if (!lsites) continue;
        *lsites++ = '\0';
        msg = strchr(lsites, '|');
        if (!msg) continue;
        *msg++ = '\0';
        tries++;
        if (!fl) continue; /* the final, successful call */
        if (leaked) {
            /* a leak whose every allocation was made by excluded third-party code */
            int third = lsites[0] != '\0';
            for (char *q = lsites; third && *q;) {
                third = excluded_reason(q) != NULL;
                char *c = strstr(q, ", ");
                q = c ? c + 2 : q + strlen(q);
            }
            if (third) {
                leaks_excluded++;
                if (leaks_excluded <= 3)
                    printf("excluded N=%ld (allocation in %s): %ld allocation(s) of third-party "
                           "code not freed after its error (%s)\n", n, site, leaked, lsites);
            } else {
                leaks++;
                if (leaks <= 10)
                    printf("FAIL N=%ld (allocation in %s): %ld allocation(s) not freed%s%s "
                           "(made in: %s)\n", n, site, leaked, made ? "" : " after the error: ",
                           made ? "" : msg, lsites);
            }
        }
        if (made) {
            succeeded_anyway++;
            tally_add(&fallbacks, site, n);
            continue;
        }
        if (p->has_status && status == BHL_OK) {
            printf("FAIL N=%ld (allocation in %s): no object but status OK\n", n, site);
            failures++;
        }
        if (!msg[0] || !says_oom(msg)) {
            unclear++;
            if (unclear <= 10)
                printf("FAIL N=%ld (allocation in %s): the error does not say memory ran out: "
                       "\"%s\"\n", n, site, msg);
        }
        tally_add(&msgs, msg, n);
    }
    if (log) fclose(log);
    failures += (int)(leaks + unclear);
    printf("%s: %ld allocations in the successful call; %ld tries\n", p->name, sh->total, tries);
    for (int i = 0; i < msgs.n; i++)
        printf("  %6ld x (first at N=%ld): %s\n", msgs.count[i], msgs.first[i], msgs.msg[i]);
    if (succeeded_anyway)
    {
        printf("  %ld tries succeeded despite the failed allocation (a fallback), freed cleanly; "
               "the failed allocation was in:", succeeded_anyway);
        for (int i = 0; i < fallbacks.n; i++)
            printf("%s %s x%ld", i ? "," : "", fallbacks.msg[i], fallbacks.count[i]);
        printf("\n");
    }
    if (leaks_excluded)
        printf("  %ld tries leaked inside excluded third-party code only\n", leaks_excluded);
    if (crashes_excluded)
        printf("  %d tries crashed inside excluded third-party code (%s)\n", crashes_excluded,
               excluded_seen);
    {
        FILE *ce = fopen(child_err, "r");
        long lines = 0;
        int ch;
        while (ce && (ch = fgetc(ce)) != EOF) lines += ch == '\n';
        if (ce) fclose(ce);
        if (lines)
            printf("  %ld lines printed on stderr by the libraries while failing: %s\n", lines,
                   child_err);
    }
    printf("%s: %s (%ld leaks, %ld unclear messages, %d other failures)\n", p->name,
           failures ? "FAILED" : "every allocation failure handled", leaks, unclear,
           failures - (int)(leaks + unclear));
    bhl_sim_destroy(server_sim);
    bhl_model_free(model);
    return failures ? 1 : 0;
}
