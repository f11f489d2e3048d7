/* csv.c: the reader of CSV files of numbers (csv.h) */
#include "common/csv.h"

#include "common/util.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

struct bhl_csvr {
    FILE *f;
    char path[BHL_PATH_MAX];
    bhl_csv_limits lim;
    size_t bytes; /* read so far */
    long line;    /* number of the last line read */
    long rows;    /* rows of numbers read */
    char *buf;    /* one line: lim.max_line + 1 characters */
    char *header; /* the header line, NULL for an empty file */
    int ncols;
    char *names[BHL_CSV_MAX_HEADER];
};

/* the next line into r->buf (its end of line removed): 1, 0 at the end of the file, -1 with
 * the reason */
static int read_line(bhl_csvr *r, char *err, size_t errlen)
{
    size_t n = 0;
    int c = EOF;
    while ((c = getc_unlocked(r->f)) != EOF) {
        if (++r->bytes > r->lim.max_bytes) {
            snprintf(err, errlen, "%s: larger than the limit of %zu bytes", r->path,
                     r->lim.max_bytes);
            return -1;
        }
        if (c == '\n') break;
        if (c == '\0') {
            snprintf(err, errlen, "%s: not a text file (contains a NUL byte)", r->path);
            return -1;
        }
        if (n >= r->lim.max_line) {
            snprintf(err, errlen, "%s:%ld: line too long", r->path, r->line + 1);
            return -1;
        }
        r->buf[n++] = (char)c;
    }
    if (c == EOF && ferror(r->f)) {
        snprintf(err, errlen, "%s: read error: %s", r->path, strerror(errno));
        return -1;
    }
    if (c == EOF && n == 0) return 0;
    r->line++;
    while (n > 0 && r->buf[n - 1] == '\r') n--;
    r->buf[n] = '\0';
    return 1;
}

bhl_csvr *bhl_csvr_open(const char *path, const bhl_csv_limits *lim, char *err, size_t errlen)
{
    bhl_csvr *r = calloc(1, sizeof *r);
    if (!r) {
        snprintf(err, errlen, "%s: out of memory", path);
        return NULL;
    }
    r->lim = *lim;
    snprintf(r->path, sizeof r->path, "%s", path);
    r->buf = malloc(lim->max_line + 1);
    if (!r->buf) {
        snprintf(err, errlen, "%s: out of memory", path);
        bhl_csvr_close(r);
        return NULL;
    }
    int fd = bhl_open_regular(path, err, errlen);
    if (fd < 0) {
        bhl_csvr_close(r);
        return NULL;
    }
    r->f = fdopen(fd, "rb");
    if (!r->f) {
        int e = errno;
        snprintf(err, errlen, "%s: %s", path, e == ENOMEM ? "out of memory" : strerror(e));
        close(fd);
        bhl_csvr_close(r);
        return NULL;
    }
    /* the header: the first line, its names split at the commas */
    int got = read_line(r, err, errlen);
    if (got < 0) {
        bhl_csvr_close(r);
        return NULL;
    }
    if (got == 0) return r;
    r->header = malloc(2 * strlen(r->buf) + 2);
    if (!r->header) {
        snprintf(err, errlen, "%s: out of memory", path);
        bhl_csvr_close(r);
        return NULL;
    }
    size_t hl = strlen(r->buf);
    memcpy(r->header, r->buf, hl + 1);
    char *names = r->header + hl + 1;
    memcpy(names, r->buf, hl + 1);
    for (char *p = names;; p++) {
        if (r->ncols == BHL_CSV_MAX_HEADER) {
            snprintf(err, errlen, "%s:1: more than %d columns", path, BHL_CSV_MAX_HEADER);
            bhl_csvr_close(r);
            return NULL;
        }
        r->names[r->ncols++] = p;
        p += strcspn(p, ",");
        if (!*p) break;
        *p = '\0';
    }
    return r;
}

void bhl_csvr_close(bhl_csvr *r)
{
    if (!r) return;
    if (r->f) fclose(r->f);
    free(r->buf);
    free(r->header);
    free(r);
}

const char *bhl_csvr_header(const bhl_csvr *r)
{
    return r->header;
}

int bhl_csvr_ncols(const bhl_csvr *r)
{
    return r->ncols;
}

const char *bhl_csvr_name(const bhl_csvr *r, int i)
{
    return i >= 0 && i < r->ncols ? r->names[i] : NULL;
}

int bhl_csvr_col(const bhl_csvr *r, const char *name)
{
    for (int i = 0; i < r->ncols; i++)
        if (!strcmp(r->names[i], name)) return i;
    return -1;
}

long bhl_csvr_line(const bhl_csvr *r)
{
    return r->line;
}

long bhl_csvr_rows(const bhl_csvr *r)
{
    return r->rows;
}

/* one field: blanks, a finite number, blanks; 0 or -1 */
static int field(const char **p, double *out)
{
    while (**p == ' ' || **p == '\t') (*p)++;
    char *end;
    errno = 0;
    double v = strtod(*p, &end);
    if (end == *p || errno == ERANGE || !isfinite(v)) return -1;
    *p = end;
    while (**p == ' ' || **p == '\t') (*p)++;
    *out = v;
    return 0;
}

int bhl_csvr_next(bhl_csvr *r, double *row, char *err, size_t errlen)
{
    if (!r->header) return 0;
    for (;;) {
        int got = read_line(r, err, errlen);
        if (got <= 0) return got;
        if (!r->buf[0]) continue; /* a blank line */
        if (r->rows >= r->lim.max_rows) {
            snprintf(err, errlen, "%s: more than %ld rows", r->path, r->lim.max_rows);
            return -1;
        }
        const char *p = r->buf;
        int k;
        for (k = 0; k < r->ncols; k++) {
            if (field(&p, &row[k])) break;
            if (k + 1 < r->ncols) {
                if (*p != ',') break;
                p++;
            }
        }
        if (k < r->ncols || *p != '\0') {
            snprintf(err, errlen, "%s:%ld: expected %d finite numbers separated by commas", r->path,
                     r->line, r->ncols);
            return -1;
        }
        r->rows++;
        return 1;
    }
}
