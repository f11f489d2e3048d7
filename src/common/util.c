/* util.c: atomic files, paths, clocks */
#include "common/util.h"

#include "bhl/bhl.h"

#include <dirent.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

const char *bhl_strerror(int status)
{
    switch (status) {
    case BHL_OK: return "success";
    case BHL_EINVAL: return "invalid input";
    case BHL_ESOLVER: return "the solver failed";
    case BHL_ENONFINITE: return "the state became non-finite";
    case BHL_EIO: return "input/output error";
    case BHL_ENOMEM: return "out of memory";
    case BHL_EINTR: return "interrupted";
    case BHL_EUNAVAIL: return "facility unavailable";
    case BHL_EVERSION: return "unsupported version or another machine";
    default: return "unknown status";
    }
}

int bhl_afile_open(bhl_afile *a, const char *path)
{
    memset(a, 0, sizeof *a);
    if (strlen(path) >= sizeof a->path) {
        errno = ENAMETOOLONG;
        return -1;
    }
    snprintf(a->path, sizeof a->path, "%s", path);
    snprintf(a->tmp, sizeof a->tmp, "%s.tmp%ld", path, (long)getpid());
    a->f = fopen(a->tmp, "wb");
    return a->f ? 0 : -1;
}

int bhl_afile_commit(bhl_afile *a)
{
    if (!a->f) {
        errno = EBADF;
        return -1;
    }
    int bad = ferror(a->f);
    int e = bad ? EIO : 0;
    if (fclose(a->f) != 0 && !e) e = errno ? errno : EIO;
    a->f = NULL;
    if (!e && rename(a->tmp, a->path) != 0) e = errno;
    if (e) {
        unlink(a->tmp);
        errno = e;
        return -1;
    }
    return 0;
}

void bhl_afile_abort(bhl_afile *a)
{
    if (a->f) fclose(a->f);
    a->f = NULL;
    if (a->tmp[0]) unlink(a->tmp);
}

void bhl_path_dir(const char *path, char *dir, size_t n)
{
    const char *slash = strrchr(path, '/');
    if (!slash) {
        snprintf(dir, n, ".");
    } else if (slash == path) {
        snprintf(dir, n, "/");
    } else {
        snprintf(dir, n, "%.*s", (int)(slash - path), path);
    }
}

void bhl_path_relative_to(const char *base_file, const char *rel, char *out, size_t n)
{
    if (rel[0] == '/') {
        snprintf(out, n, "%s", rel);
        return;
    }
    char dir[1024];
    bhl_path_dir(base_file, dir, sizeof dir);
    if (strcmp(dir, ".") == 0)
        snprintf(out, n, "%s", rel);
    else
        snprintf(out, n, "%s/%s", dir, rel);
}

int bhl_mkdirs(const char *dir)
{
    char buf[1024];
    if (snprintf(buf, sizeof buf, "%s", dir) >= (int)sizeof buf) {
        errno = ENAMETOOLONG;
        return -1;
    }
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/') continue;
        *p = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST) return -1;
        *p = '/';
    }
    if (mkdir(buf, 0777) != 0 && errno != EEXIST) return -1;
    struct stat st;
    if (stat(buf, &st) != 0) return -1;
    if (!S_ISDIR(st.st_mode)) {
        errno = ENOTDIR;
        return -1;
    }
    return 0;
}

int bhl_check_out_dir(const char *dir, char *err, size_t errlen)
{
    struct stat st;
    if (lstat(dir, &st) != 0 || S_ISDIR(st.st_mode)) return 0;
    snprintf(err, errlen, "%s: exists and is %s (an output directory is replaced whole; nothing "
             "was written)", dir, S_ISLNK(st.st_mode) ? "a symbolic link" : "not a directory");
    errno = ENOTDIR;
    return -1;
}

int bhl_rmtree(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return errno == ENOENT ? 0 : -1;
    struct dirent *e;
    int rc = 0;
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        char p[2048];
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        struct stat st;
        if (lstat(p, &st) != 0) {
            rc = -1;
            continue;
        }
        if (S_ISDIR(st.st_mode)) {
            if (bhl_rmtree(p) != 0) rc = -1;
        } else if (unlink(p) != 0) {
            rc = -1;
        }
    }
    closedir(d);
    if (rmdir(dir) != 0) rc = -1;
    return rc;
}

double bhl_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
