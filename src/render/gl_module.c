/* gl_module.c: the GL back end behind dlopen.  gl_osmesa.c is built as bhlsim-gl.so (see
 * gl.h); the functions of gl.h here load it the first time a context is created and forward
 * to it, so the verbs that never render (run, check, serve, replay) never map OSMesa and
 * Mesa's LLVM.  The module is looked for, in order: $BHL_GL_MODULE (a path), beside the
 * running executable, in ../lib/bhlsim/ from it, and in the build tree it was built in.  It
 * stays loaded until exit (Mesa is not made to be unloaded). */
#include "render/gl.h"

#include "bhl/bhl.h"

#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define MODULE_NAME "bhlsim-gl.so"

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static const bhl_gl_api *api;
static char load_error[1024];

/* try one path; 0 and `api` set when it is the module */
static int try_path(const char *path, char *why, size_t whylen)
{
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char *e = dlerror();
        snprintf(why, whylen, "%s", e ? e : "cannot load");
        return -1;
    }
    bhl_gl_module_fn fn = (bhl_gl_module_fn)(uintptr_t)dlsym(h, BHL_GL_MODULE_ENTRY);
    const bhl_gl_api *a = fn ? fn() : NULL;
    if (!a || a->version != BHL_GL_API_VERSION) {
        snprintf(why, whylen, "%s: not a bhlsim GL module of version %d", path, BHL_GL_API_VERSION);
        dlclose(h);
        return -1;
    }
    api = a; /* never closed */
    return 0;
}

static int load(char *err, size_t errlen)
{
    pthread_mutex_lock(&lock);
    if (api) {
        pthread_mutex_unlock(&lock);
        return 0;
    }
    char cand[4][PATH_MAX + 64];
    int n = 0;
    const char *env = getenv("BHL_GL_MODULE");
    /* (a path that does not fit is not tried: cut, it would name another file) */
    if (env && env[0] && strlen(env) < sizeof cand[0])
        snprintf(cand[n++], sizeof cand[0], "%s", env);
    char exe[PATH_MAX];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len > 0) {
        exe[len] = '\0';
        char *slash = strrchr(exe, '/');
        if (slash) {
            *slash = '\0';
            snprintf(cand[n++], sizeof cand[0], "%s/" MODULE_NAME, exe);
            snprintf(cand[n++], sizeof cand[0], "%s/../lib/bhlsim/" MODULE_NAME, exe);
        }
    }
#ifdef BHL_GL_MODULE_BUILD_PATH
    snprintf(cand[n++], sizeof cand[0], "%s", BHL_GL_MODULE_BUILD_PATH);
#endif
    char why[sizeof load_error] = "";
    int rc = -1;
    for (int i = 0; i < n && rc; i++) {
        /* $BHL_GL_MODULE is used as given; the others only where a file is */
        if (i > 0 || !env || !env[0])
            if (access(cand[i], F_OK) != 0) continue;
        rc = try_path(cand[i], why, sizeof why);
        if (rc && env && env[0] && i == 0) break; /* a named module that fails is the answer */
    }
    if (rc && !why[0])
        snprintf(why, sizeof why,
                 "%s not found beside the executable or in the build tree "
                 "(set BHL_GL_MODULE to its path)",
                 MODULE_NAME);
    if (rc) snprintf(load_error, sizeof load_error, "%s", why);
    pthread_mutex_unlock(&lock);
    if (rc) snprintf(err, errlen, "OSMesa back end: %s", load_error);
    return rc;
}

int bhl_gl_create(const bhl_gl_opts *o, bhl_gl **out, char *err, size_t errlen)
{
    *out = NULL;
    if (load(err, errlen)) return BHL_EUNAVAIL;
    return api->create(o, out, err, errlen);
}

/* the rest are only called with a context that create made: the module is loaded */
void bhl_gl_destroy(bhl_gl *g)
{
    if (g && api) api->destroy(g);
}

int bhl_gl_upload(bhl_gl *g, int slot, const bhl_mesh *mesh, char *err, size_t errlen)
{
    return api->upload(g, slot, mesh, err, errlen);
}

int bhl_gl_draw(bhl_gl *g, const bhl_scene *s, uint8_t *rgba, char *err, size_t errlen)
{
    return api->draw(g, s, rgba, err, errlen);
}

void bhl_gl_set_full_frame(bhl_gl *g, int on)
{
    api->set_full_frame(g, on);
}

const char *bhl_gl_renderer_name(const bhl_gl *g)
{
    return api->renderer_name(g);
}
