/* report.c: a sweep's plots (gnuplot through src/common/plot.c): a result against one axis
 * (one line per value of a second), or a heat map over two; axes not on the plot are reduced
 * to the largest value over them */
#include "sweep/sweep.h"

#include "common/plot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int one_plot(const bhl_sweep *s, bhl_store *db, const bhl_sweep_plot *p, const char *dir,
                    volatile sig_atomic_t *stop, char *err, size_t errlen)
{
    bhl_store_points pts;
    if (bhl_store_points_get(db, s, p, &pts, err, errlen)) return -1;
    if (pts.n == 0) {
        snprintf(err, errlen, "%s: no finished case has the result \"%s\"", p->file, p->result);
        return -1;
    }
    char png[BHL_PATH_MAX + 128], title[400], sub[200] = "";
    snprintf(png, sizeof png, "%s/results/%s", dir, p->file);
    int others = s->n_axes - 1 - (p->lines[0] || p->y[0]);
    if (others > 0) snprintf(sub, sizeof sub, " (largest over the other axes)");
    int rc;
    if (p->y[0]) {
        snprintf(title, sizeof title, "%s over %s and %s%s", p->result, p->x, p->y, sub);
        /* a full grid draws as cells */
        long nx = 0, ny = 0;
        for (long k = 0; k < pts.n; k++) {
            if (k == 0 || pts.y[k] != pts.y[k - 1]) ny++;
            if (pts.y[k] == pts.y[0]) nx++;
        }
        bhl_plot_map m = {
            title,     p->x,       p->y,
            p->result, pts.x,      pts.y,
            pts.v,     (int)pts.n, !s->sampled && nx * ny == pts.n && nx > 1 && ny > 1,
            0,         0,          stop};
        rc = bhl_plot_map_write(&m, png, err, errlen);
    } else {
        bhl_plot pl;
        memset(&pl, 0, sizeof pl);
        snprintf(title, sizeof title, "%s against %s%s", p->result, p->x, sub);
        pl.title = title;
        pl.xlabel = p->x;
        pl.ylabel = p->result;
        pl.stop = stop;
        char names[BHL_PLOT_MAX_SERIES][96];
        const char *style = s->sampled ? "points pt 7 ps 1.2" : "linespoints lw 2 pt 7";
        long k = 0;
        while (k < pts.n) {
            long e = k;
            while (e < pts.n && pts.y[e] == pts.y[k]) e++;
            if (pl.n_series == BHL_PLOT_MAX_SERIES) {
                bhl_store_points_free(&pts);
                snprintf(err, errlen, "%s: more than %d values of \"%s\" (one line each)", p->file,
                         BHL_PLOT_MAX_SERIES, p->lines);
                return -1;
            }
            bhl_plot_series *se = &pl.series[pl.n_series];
            if (p->lines[0]) {
                char v[40];
                bhl_sweep_num_text(pts.y[k], v, sizeof v);
                snprintf(names[pl.n_series], sizeof names[0], "%s = %s", p->lines, v);
            } else {
                snprintf(names[pl.n_series], sizeof names[0], "%s", p->result);
            }
            se->title = names[pl.n_series];
            se->x = pts.x + k;
            se->y = pts.v + k;
            se->n = (int)(e - k);
            se->style = style;
            pl.n_series++;
            k = e;
        }
        rc = bhl_plot_write(&pl, png, err, errlen);
    }
    bhl_store_points_free(&pts);
    return rc;
}

int bhl_sweep_plots(const bhl_sweep *s, bhl_store *db, const char *dir, volatile sig_atomic_t *stop,
                    char *err, size_t errlen)
{
    if (s->n_plots == 0) return 0;
    if (!bhl_plot_available()) {
        snprintf(err, errlen,
                 "gnuplot is not installed: the plots were not drawn (Debian: "
                 "apt-get install gnuplot-nox)");
        return -1;
    }
    char p[BHL_PATH_MAX + 32];
    snprintf(p, sizeof p, "%s/results", dir);
    if (bhl_mkdirs(p) != 0) {
        snprintf(err, errlen, "%s: cannot create", p);
        return -1;
    }
    for (int i = 0; i < s->n_plots; i++)
        if (one_plot(s, db, &s->plots[i], dir, stop, err, errlen)) return -1;
    return 0;
}
