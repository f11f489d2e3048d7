/* bhl_assert.c: the assert tier's report (bhl_assert.h): one line on stderr, then abort.  The
 * only file of the library that prints (tools/layers.txt, the "print" line): a failed
 * assertion is the calling program's bug, and the process is already wrong. */
#include "common/bhl_assert.h"

#include <stdio.h>
#include <stdlib.h>

void bhl_assert_fail(const char *cond, const char *file, int line, const char *func)
{
    fprintf(stderr, "bhl: misuse: %s:%d: %s: %s\n", file, line, func, cond);
    abort();
}
