/* csv.h: the one reader of bhlsim's CSV files of numbers (a recorded run's timeseries.csv, a
 * scenario's recorded inputs): a header line of column names, then rows of finite numbers
 * separated by commas.  It reads a line at a time (never the whole file), within limits on the
 * bytes, the rows and a line's length, and says what is wrong as "FILE:LINE: reason".  What
 * the columns mean, their ranges and their order in time are the caller's (timeseries.c,
 * scenario.c). */
#ifndef BHL_COMMON_CSV_H
#define BHL_COMMON_CSV_H

#include <stddef.h>

#define BHL_CSV_MAX_HEADER 256 /* columns a header may name */

typedef struct bhl_csv_limits {
    size_t max_bytes; /* bytes read, in all */
    long max_rows;    /* rows of numbers (blank lines are skipped and not counted) */
    size_t max_line;  /* characters of one line, its end of line included */
} bhl_csv_limits;

typedef struct bhl_csvr bhl_csvr;

/* open path (a regular file only: a FIFO or a device is refused before a byte is read) and read
 * its header line; NULL with the reason in err */
bhl_csvr *bhl_csvr_open(const char *path, const bhl_csv_limits *lim, char *err, size_t errlen);
void bhl_csvr_close(bhl_csvr *r);
/* the header line as written (its end of line removed), NULL when the file is empty */
const char *bhl_csvr_header(const bhl_csvr *r);
/* the header's columns: their count and names */
int bhl_csvr_ncols(const bhl_csvr *r);
const char *bhl_csvr_name(const bhl_csvr *r, int i);
/* the index of a column by name, -1 when the header has none (the first of duplicates) */
int bhl_csvr_col(const bhl_csvr *r, const char *name);
/* the next row's bhl_csvr_ncols numbers into row: 1, 0 at the end of the file, -1 with the
 * reason in err ("FILE:LINE: expected N finite numbers separated by commas", a line too long,
 * a NUL byte, more rows or bytes than the limits) */
int bhl_csvr_next(bhl_csvr *r, double *row, char *err, size_t errlen);
/* the line number of the last row read (1 is the header) */
long bhl_csvr_line(const bhl_csvr *r);
/* rows read so far */
long bhl_csvr_rows(const bhl_csvr *r);

#endif
