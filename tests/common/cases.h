/* cases.h: table-driven bad-input tests: each case edits a good file once (first match of FIND
 * replaced by REPLACE; \n is a newline) and the loader must fail with exactly EXPECTED, where
 * {FILE} is the edited file and {LINE}/{COL} the position where the edit first differs.
 * Tables are TAB-separated: name, find, replace, expected; '#' lines are comments. */
#ifndef BHL_TESTS_CASES_H
#define BHL_TESTS_CASES_H

#include <stddef.h>

/* the loader under test: 0 when the file loaded, otherwise the message in err */
typedef int (*cases_load_fn)(const char *path, char *err, size_t errlen);

/* run every case of `table` against `good`, writing edited files as PREFIXname.json (PREFIX
 * may hold a directory); returns the number of cases run (failures go through CHECK) */
int cases_run(const char *good, const char *table, const char *prefix, cases_load_fn load);

/* load `path`, which must fail with exactly `expected` */
void cases_expect(const char *name, const char *path, const char *expected, cases_load_fn load);

/* a whole file into memory (NUL-terminated); NULL if unreadable */
char *cases_slurp(const char *path, size_t *len);
void cases_write(const char *path, const char *data, size_t n);
/* line and column (1-based) of a byte offset */
void cases_position(const char *text, size_t off, int *line, int *col);

#endif
