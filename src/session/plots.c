/* plots.c: the thesis' figures of a run, drawn from its timeseries.csv */
#include "session/plots.h"

#include "bhl/bhl.h"
#include "bhl/run.h"
#include "common/plot.h"
#include "common/util.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* one figure: a signal (or a few) against time, or one signal against another */
typedef struct figure {
    const char *file;     /* plots/FILE.png */
    const char *title;
    const char *thesis;   /* the thesis figures it corresponds to */
    const char *ylabel;
    double ymin, ymax;    /* ymax NAN: automatic above ymin; ymin == ymax: automatic */
    const char *y[3];     /* CSV columns plotted against t_s */
    const char *ytitle[3];
} figure;

static const figure figures[] = {
    {"engine_speed", "Engine rotational speed", "thesis Figs. 4.12, 5.3", "Speed (rpm)", 800, 2400,
     {"engine_speed_rpm"}, {"engine speed"}},
    {"engine_torque", "Engine output torque", "thesis Fig. 5.4", "Torque (N m)", 0, NAN,
     {"engine_torque_Nm", "pump_torque_Nm"}, {"engine", "pump"}},
    {"lift_head_flow", "Lift cylinder head side flow rate", "thesis Figs. 4.13, 5.6",
     "Flow rate (l/min)", 0, 160, {"lift_head_flow_lpm", "pump_flow_lpm", "relief_flow_lpm"},
     {"head side", "pump delivery", "main relief"}},
    {"lift_head_pressure", "Lift cylinder head side pressure", "thesis Figs. 4.14, 5.5",
     "Pressure (bar)", 0, 240, {"lift_head_pressure_bar", "pump_pressure_bar"},
     {"head side", "pump"}},
    {"lift_rod_pressure", "Lift cylinder rod side pressure", "thesis Fig. 4.15", "Pressure (bar)",
     0, 24, {"lift_rod_pressure_bar"}, {"rod side"}},
    {"lift_displacement", "Lift cylinder rod displacement", "thesis Figs. 4.16, 5.7",
     "Displacement (mm)", 0, 800, {"lift_extension_mm"}, {"lift cylinder"}},
    {"inputs", "Operator inputs", "thesis Figs. 4.10, 4.11", "Spool (mm) / throttle x 10", -9, 10,
     {"lift_spool_mm", "bucket_spool_mm"}, {"lift spool", "bucket spool"}},
    {"pin_F2", "Reaction force between lift cylinder and front arm (F2, on the arm)",
     "thesis Figs. 5.10, 5.11", "Force (kN)", 0, 0, {"liftrod_arm_Fx_kN", "liftrod_arm_Fy_kN"},
     {"F2x", "F2y"}},
    {"pin_F1", "Reaction force between chassis and front arm (F1, on the chassis)",
     "thesis Figs. 5.12, 5.13", "Force (kN)", 0, 0, {"chassis_arm_Fx_kN", "chassis_arm_Fy_kN"},
     {"F1x", "F1y"}},
    {"bucket_cylinder", "Bucket cylinder", "", "Extension (mm) / pressure (bar)", 0, 0,
     {"bucket_extension_mm", "bucket_head_pressure_bar", "bucket_rod_pressure_bar"},
     {"extension (mm)", "head side (bar)", "rod side (bar)"}},
};

static int column(char (*names)[48], int n, const char *name)
{
    for (int i = 0; i < n; i++)
        if (strcmp(names[i], name) == 0) return i + 1;
    return 0;
}

int bhl_plots_write(const bhl_model *m, const bhl_scenario *sc, const char *dir,
                    volatile sig_atomic_t *stop, char *err, size_t errlen)
{
    if (!bhl_plot_available()) {
        snprintf(err, errlen,
                 "gnuplot is not installed (apt-get install gnuplot-nox), or use --no-plots");
        return BHL_EUNAVAIL;
    }
    char pdir[BHL_PATH_MAX], csv[BHL_PATH_MAX], png[BHL_PATH_MAX + 64], sub[256];
    if (bhl_path_fmt(pdir, sizeof pdir, "%s/plots", dir) ||
        bhl_path_fmt(csv, sizeof csv, "%s/timeseries.csv", dir)) {
        snprintf(err, errlen, "%s: path too long", dir);
        return BHL_EINVAL;
    }
    if (bhl_mkdirs(pdir) != 0) {
        snprintf(err, errlen, "%s: %s", pdir, strerror(errno));
        return BHL_EIO;
    }
    char names[BHL_CSV_MAX_COLUMNS][48];
    int nc = bhl_csv_columns(m, names, BHL_CSV_MAX_COLUMNS);
    int tcol = column(names, nc, "t_s");
    for (size_t k = 0; k < sizeof figures / sizeof figures[0]; k++) {
        const figure *fg = &figures[k];
        bhl_plot p;
        memset(&p, 0, sizeof p);
        snprintf(sub, sizeof sub, "scenario %s%s%s", sc->name, fg->thesis[0] ? "; compare " : "",
                 fg->thesis);
        p.title = fg->title;
        p.subtitle = sub;
        p.xlabel = "Time (s)";
        p.ylabel = fg->ylabel;
        p.xmin = 0;
        p.xmax = sc->duration;
        p.ymin = fg->ymin;
        p.ymax = fg->ymax;
        for (int i = 0; i < 3 && fg->y[i]; i++) {
            int c = column(names, nc, fg->y[i]);
            if (!c) continue;
            bhl_plot_series *s = &p.series[p.n_series++];
            s->title = fg->ytitle[i];
            s->csv = csv;
            s->xcol = tcol;
            s->ycol = c;
        }
        /* the throttle on the inputs figure, scaled to share the axis */
        if (!strcmp(fg->file, "inputs")) {
            bhl_plot_series *s = &p.series[p.n_series++];
            s->title = "throttle x 10";
            s->csv = csv;
            s->xcol = tcol;
            s->ycol = column(names, nc, "throttle");
            s->yscale = 10;
        }
        if (p.n_series == 0) continue;
        snprintf(png, sizeof png, "%s/%s.png", pdir, fg->file);
        p.stop = stop;
        if (stop && *stop) return BHL_EINTR;
        if (bhl_plot_write(&p, png, err, errlen) != 0) return stop && *stop ? BHL_EINTR : BHL_EIO;
    }
    /* the bucket COG path (thesis Fig. 5.8) and F2y against F2x (Fig. 5.14) */
    const struct {
        const char *file, *title, *thesis, *xl, *yl, *xc, *yc;
        double xmin, xmax, ymin, ymax;
    } paths[] = {
        {"bucket_cog_path", "Bucket COG Y-coordinate vs. X-coordinate", "thesis Fig. 5.8",
         "X-coordinate (mm)", "Y-coordinate (mm)", "bucket_cog_x_mm", "bucket_cog_y_mm", 2200,
         3000, -1500, 2500},
        {"pin_F2_path", "Reaction force on the front arm, F2y vs. F2x", "thesis Fig. 5.14",
         "F2x (kN)", "F2y (kN)", "liftrod_arm_Fx_kN", "liftrod_arm_Fy_kN", 0, 0, 0, 0},
    };
    for (size_t k = 0; k < sizeof paths / sizeof paths[0]; k++) {
        int xc = column(names, nc, paths[k].xc), yc = column(names, nc, paths[k].yc);
        if (!xc || !yc) continue;
        bhl_plot p;
        memset(&p, 0, sizeof p);
        snprintf(sub, sizeof sub, "scenario %s; compare %s", sc->name, paths[k].thesis);
        p.title = paths[k].title;
        p.subtitle = sub;
        p.xlabel = paths[k].xl;
        p.ylabel = paths[k].yl;
        p.xmin = paths[k].xmin;
        p.xmax = paths[k].xmax;
        p.ymin = paths[k].ymin;
        p.ymax = paths[k].ymax;
        p.n_series = 1;
        p.series[0].title = sc->name;
        p.series[0].csv = csv;
        p.series[0].xcol = xc;
        p.series[0].ycol = yc;
        snprintf(png, sizeof png, "%s/%s.png", pdir, paths[k].file);
        p.stop = stop;
        if (stop && *stop) return BHL_EINTR;
        if (bhl_plot_write(&p, png, err, errlen) != 0) return stop && *stop ? BHL_EINTR : BHL_EIO;
    }
    return BHL_OK;
}
