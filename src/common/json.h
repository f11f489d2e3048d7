/* json.h: reading untrusted JSON files into validated values (the only user of cJSON).
 *
 * A reader holds one parsed file and the first error met while reading it, as
 * "FILE: key.path: reason".  Errors are sticky: after the first one every call returns -1 and
 * leaves its output untouched, so a loader reads every key in sequence and checks once.
 *
 * Objects are read through bhl_jobj cursors; bhl_jobj_end() rejects keys that were never
 * asked for (unknown keys) and keys that appear twice.
 *
 * Machine parameters carry provenance: a value is written [value, "T ..."], [value, "D: ..."]
 * or [value, "E: reason"], where T is stated in the thesis, D derived from such values and E
 * an engineering estimate.  bhl_jobj_pnum() and friends read that form; bhl_jobj_num() reads
 * plain numbers (scenario files).
 */
#ifndef BHL_COMMON_JSON_H
#define BHL_COMMON_JSON_H

#include <stddef.h>

typedef struct bhl_jreader bhl_jreader;

/* a cursor on a JSON object or array inside a reader */
typedef struct bhl_jobj {
    bhl_jreader *r;
    const void *node;             /* the cJSON item */
    char path[200];               /* key path from the root, "" for the root */
    unsigned long long seen[4];   /* children read so far (objects: up to 256 keys) */
    const void *at;               /* the child last read by index, and its index: */
    int at_i;                     /* elements read in order cost O(1) each */
} bhl_jobj;

/* a numeric range, in the file's units; lo/hi may be -INFINITY/INFINITY */
typedef struct bhl_range {
    double lo, hi;
    int lo_open, hi_open; /* 1: the bound itself is excluded */
} bhl_range;

#define BHL_RANGE(lo, hi) ((bhl_range){(lo), (hi), 0, 0})
#define BHL_POSITIVE(hi) ((bhl_range){0.0, (hi), 1, 0})
#define BHL_NONNEG(hi) ((bhl_range){0.0, (hi), 0, 0})

/* default cap on the size of a file the reader accepts, bytes */
#define BHL_JSON_MAX_BYTES (4u << 20)
/* default cap on the number of values (numbers, strings, arrays, objects) in a file: cJSON
 * takes ~80 bytes a value, counted before it parses */
#define BHL_JSON_MAX_VALUES ((size_t)1 << 20)

/* parse a regular file of at most max_bytes (read, not as fstat says) and BHL_JSON_MAX_VALUES
 * values; NULL with the error in err */
bhl_jreader *bhl_jreader_open(const char *file, size_t max_bytes, char *err, size_t errlen);
/* the same with a cap on the values of its own */
bhl_jreader *bhl_jreader_open_limits(const char *file, size_t max_bytes, size_t max_values,
                                     char *err, size_t errlen);
/* parse a buffer (at most BHL_JSON_MAX_VALUES values); `name` is used in messages */
bhl_jreader *bhl_jreader_parse(const char *name, const char *text, size_t len, char *err,
                               size_t errlen);
void bhl_jreader_close(bhl_jreader *r);

/* the first error, "" when none; the reader's file name */
const char *bhl_jreader_error(const bhl_jreader *r);
const char *bhl_jreader_file(const bhl_jreader *r);
/* SHA-256 of the bytes that were parsed, 64 hex digits */
const char *bhl_jreader_sha256(const bhl_jreader *r);
int bhl_jreader_failed(const bhl_jreader *r);
/* provenance tags met so far: [0] T, [1] D, [2] E */
void bhl_jreader_tags(const bhl_jreader *r, int counts[3]);

/* the root object */
int bhl_jreader_root(bhl_jreader *r, bhl_jobj *out);

/* record an error at o.key (key may be NULL: the object itself); returns -1 */
int bhl_jobj_fail(bhl_jobj *o, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* does the object have this key (marks nothing) */
int bhl_jobj_has(const bhl_jobj *o, const char *key);
/* number of entries of an object or array */
int bhl_jobj_size(const bhl_jobj *o);
/* name of the i-th key of an object */
const char *bhl_jobj_key(const bhl_jobj *o, int i);

/* a required child object (or array: bhl_jobj_array) */
int bhl_jobj_object(bhl_jobj *o, const char *key, bhl_jobj *out);
int bhl_jobj_array(bhl_jobj *o, const char *key, bhl_jobj *out);
/* the i-th element of an array cursor as an object or array cursor */
int bhl_jobj_elem_array(bhl_jobj *a, int i, bhl_jobj *out);

/* plain values; optional variants leave *out unchanged when the key is absent */
int bhl_jobj_num(bhl_jobj *o, const char *key, bhl_range range, double *out);
int bhl_jobj_num_opt(bhl_jobj *o, const char *key, bhl_range range, double *out);
int bhl_jobj_int(bhl_jobj *o, const char *key, long lo, long hi, long *out);
int bhl_jobj_int_opt(bhl_jobj *o, const char *key, long lo, long hi, long *out);
int bhl_jobj_bool_opt(bhl_jobj *o, const char *key, int *out);
int bhl_jobj_str(bhl_jobj *o, const char *key, char *buf, size_t len);
int bhl_jobj_str_opt(bhl_jobj *o, const char *key, char *buf, size_t len);
/* the i-th element of an array cursor as a number */
int bhl_jobj_elem_num(bhl_jobj *a, int i, bhl_range range, double *out);
/* plain numeric vector of n_min..n_max entries */
int bhl_jobj_vec(bhl_jobj *o, const char *key, bhl_range range, int n_min, int n_max,
                 double *out, int *n);

/* provenance-tagged values [value, "tag"]: the range is checked in file units, then the value
 * is multiplied by scale (unit conversion to SI) */
int bhl_jobj_pnum(bhl_jobj *o, const char *key, double scale, bhl_range range, double *out);
/* a provenance-tagged boolean: [true|false, "tag"] */
int bhl_jobj_pbool(bhl_jobj *o, const char *key, int *out);
int bhl_jobj_pvec(bhl_jobj *o, const char *key, double scale, bhl_range range, int n_min,
                  int n_max, double *out, int *n);

/* end of an object: every key must have been read, none twice */
int bhl_jobj_end(bhl_jobj *o);
/* mark a key as read without reading it (a block another tool validates) */
void bhl_jobj_skip(bhl_jobj *o, const char *key);

#endif
