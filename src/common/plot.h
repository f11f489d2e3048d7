/* plot.h: line plots as PNG through gnuplot (pngcairo), the only place gnuplot is run.
 * Series come from arrays (sent inline) or from columns of a CSV file with a header line
 * (read by gnuplot itself, so long runs cost no memory here).  Used by the run plots
 * (src/session/plots.c) and the kinematics designer (tools/kinematics). */
#ifndef BHL_COMMON_PLOT_H
#define BHL_COMMON_PLOT_H

#include <signal.h>
#include <stddef.h>

#define BHL_PLOT_MAX_SERIES 8

typedef struct bhl_plot_series {
    const char *title;     /* legend entry */
    /* data from arrays ... */
    const double *x, *y;
    int n;
    /* ... or from columns of a CSV file (1-based column numbers, each value scaled) */
    const char *csv;
    int xcol, ycol;
    double xscale, yscale; /* 0 means 1 */
    const char *style;     /* gnuplot "with" clause; NULL: "lines lw 2" */
} bhl_plot_series;

typedef struct bhl_plot {
    const char *title;
    const char *subtitle;  /* smaller line under the title, NULL for none */
    const char *xlabel, *ylabel; /* with units */
    double xmin, xmax;     /* equal: automatic; xmax NAN: from xmin up, automatic */
    double ymin, ymax;     /* likewise */
    int equal_axes;        /* 1: one unit is as long on both axes (paths) */
    int width, height;     /* pixels; 0: 960 x 600 */
    int n_series;
    bhl_plot_series series[BHL_PLOT_MAX_SERIES];
    volatile sig_atomic_t *stop; /* set asynchronously (a signal): gnuplot is ended, -1 */
} bhl_plot;

/* is gnuplot installed (on PATH) */
int bhl_plot_available(void);

/* draw into png (written to a temporary name, then renamed); 0, or -1 with a message */
int bhl_plot_write(const bhl_plot *p, const char *png, char *err, size_t errlen);

#endif
