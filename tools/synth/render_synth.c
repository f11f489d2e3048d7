/* render_synth.c: the synthetic loader-like machine of render_synth.h */
#include "render_synth.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------- mesh building */

typedef struct tri_list {
    float *pos, *nrm;
    int n, cap;
} tri_list;

static int tl_add(tri_list *t, const double a[3], const double b[3], const double c[3])
{
    if (t->n == t->cap) {
        int cap = t->cap ? 2 * t->cap : 64;
        float *p = realloc(t->pos, (size_t)cap * 9 * sizeof *p);
        if (!p) return -1;
        t->pos = p;
        float *q = realloc(t->nrm, (size_t)cap * 9 * sizeof *q);
        if (!q) return -1;
        t->nrm = q;
        t->cap = cap;
    }
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len > 0)
        for (int k = 0; k < 3; k++) n[k] /= len;
    const double *pts[3] = {a, b, c};
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) {
            t->pos[9 * t->n + 3 * i + k] = (float)pts[i][k];
            t->nrm[9 * t->n + 3 * i + k] = (float)n[k];
        }
    t->n++;
    return 0;
}

/* a box centred at c, sides s, turned by angle about z; outward counter-clockwise faces */
static int tl_box(tri_list *t, const double c[3], const double s[3], double angle)
{
    double ca = cos(angle), sa = sin(angle), v[8][3];
    for (int i = 0; i < 8; i++) {
        double x = (i & 1 ? 0.5 : -0.5) * s[0], y = (i & 2 ? 0.5 : -0.5) * s[1];
        double z = (i & 4 ? 0.5 : -0.5) * s[2];
        v[i][0] = c[0] + ca * x - sa * y;
        v[i][1] = c[1] + sa * x + ca * y;
        v[i][2] = c[2] + z;
    }
    static const int f[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (int i = 0; i < 6; i++) {
        if (tl_add(t, v[f[i][0]], v[f[i][1]], v[f[i][2]])) return -1;
        if (tl_add(t, v[f[i][0]], v[f[i][2]], v[f[i][3]])) return -1;
    }
    return 0;
}

/* a closed cylinder from a to b (any direction), radius r, seg facets */
static int tl_cylinder(tri_list *t, const double a[3], const double b[3], double r, int seg)
{
    double ax[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double len = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
    for (int k = 0; k < 3; k++) ax[k] /= len;
    /* two unit vectors across the axis */
    double h[3] = {fabs(ax[2]) < 0.9 ? 0 : 1, 0, fabs(ax[2]) < 0.9 ? 1 : 0};
    double u[3] = {ax[1] * h[2] - ax[2] * h[1], ax[2] * h[0] - ax[0] * h[2],
                   ax[0] * h[1] - ax[1] * h[0]};
    double ul = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (int k = 0; k < 3; k++) u[k] /= ul;
    double w[3] = {ax[1] * u[2] - ax[2] * u[1], ax[2] * u[0] - ax[0] * u[2],
                   ax[0] * u[1] - ax[1] * u[0]};
    for (int i = 0; i < seg; i++) {
        double t0 = 2 * M_PI * i / seg, t1 = 2 * M_PI * (i + 1) / seg;
        double p0[3], p1[3], q0[3], q1[3];
        for (int k = 0; k < 3; k++) {
            double d0 = r * (cos(t0) * u[k] + sin(t0) * w[k]);
            double d1 = r * (cos(t1) * u[k] + sin(t1) * w[k]);
            p0[k] = a[k] + d0;
            p1[k] = a[k] + d1;
            q0[k] = b[k] + d0;
            q1[k] = b[k] + d1;
        }
        if (tl_add(t, p0, p1, q1) || tl_add(t, p0, q1, q0)) return -1;
        if (tl_add(t, a, p1, p0) || tl_add(t, b, q0, q1)) return -1;
    }
    return 0;
}

static bhl_mesh *tl_mesh(tri_list *t)
{
    bhl_mesh *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->n_tris = t->n;
    m->pos = t->pos;
    m->nrm = t->nrm;
    for (int k = 0; k < 3; k++) {
        m->bbox_min[k] = INFINITY;
        m->bbox_max[k] = -INFINITY;
    }
    for (int i = 0; i < 3 * t->n; i++)
        for (int k = 0; k < 3; k++) {
            double v = t->pos[3 * i + k];
            if (v < m->bbox_min[k]) m->bbox_min[k] = v;
            if (v > m->bbox_max[k]) m->bbox_max[k] = v;
        }
    memset(t, 0, sizeof *t);
    return m;
}

void synth_mesh_free(bhl_mesh *m)
{
    if (!m) return;
    free(m->pos);
    free(m->nrm);
    free(m);
}

bhl_mesh *synth_box_mesh(double sx, double sy, double sz)
{
    tri_list t = {0};
    double c[3] = {0, 0, 0}, s[3] = {sx, sy, sz};
    if (tl_box(&t, c, s, 0)) {
        free(t.pos);
        free(t.nrm);
        return NULL;
    }
    return tl_mesh(&t);
}

/* ---------------------------------------------------------------- the machine */

/* pins in the thesis frame at the lowered position, m */
static const double ARM_TIP[2] = {2.60, -1.10};    /* arm -> bucket pin */
static const double LIFT_BASE[2] = {0.25, -0.85};  /* chassis -> lift bore */
static const double LIFT_ROD[2] = {1.15, -0.30};   /* lift rod -> arm */
static const double BKT_BASE[2] = {0.95, 0.05};    /* arm -> bucket bore */
static const double BKT_ROD[2] = {2.35, -0.55};    /* bucket rod -> link */
static const double BUCKET_COG[2] = {2.95, -1.30}; /* bucket COG */
#define ARM_Z         0.60
#define CYL_Z         0.42
#define LIFT_BORE_LEN 0.70
#define LIFT_ROD_LEN  0.65
#define BKT_BORE_LEN  0.85
#define BKT_ROD_LEN   0.80

static void set_body(bhl_body *b, const char *name, int mirrored, double z, double x, double y,
                     double angle)
{
    snprintf(b->name, sizeof b->name, "%s", name);
    b->mirrored = mirrored;
    b->z_offset = z;
    b->cog[0] = x;
    b->cog[1] = y;
    b->angle = angle;
    b->mass = 100;
}

static void rot(double a, const double p[2], const double c[2], double out[2])
{
    double x = p[0] - c[0], y = p[1] - c[1];
    out[0] = c[0] + cos(a) * x - sin(a) * y;
    out[1] = c[1] + sin(a) * x + cos(a) * y;
}

/* a cylinder pair between two pins: bore from base, rod from the rod eye */
static void cyl_poses(const double base[2], const double eye[2], double lb, double lr,
                      bhl_pose *bore, bhl_pose *rod)
{
    double dx = eye[0] - base[0], dy = eye[1] - base[1], l = sqrt(dx * dx + dy * dy);
    double a = atan2(dy, dx);
    bore->x = base[0] + 0.5 * lb * dx / l;
    bore->y = base[1] + 0.5 * lb * dy / l;
    bore->angle = a;
    rod->x = eye[0] - 0.5 * lr * dx / l;
    rod->y = eye[1] - 0.5 * lr * dy / l;
    rod->angle = a;
}

void synth_poses(const synth_machine *s, double u, bhl_pose *p)
{
    (void)s;
    const double origin[2] = {0, 0};
    double lift = (60.0 * M_PI / 180.0) * pow(sin(M_PI * u), 2);
    double curl = 0.6 * sin(2 * M_PI * u);
    double tip[2], bcog[2], lrod[2], bbase[2], brod[2];
    rot(lift, ARM_TIP, origin, tip);
    /* the arm */
    double mid[2] = {0.5 * ARM_TIP[0], 0.5 * ARM_TIP[1]}, arm[2];
    rot(lift, mid, origin, arm);
    p[SYN_ARM].x = arm[0];
    p[SYN_ARM].y = arm[1];
    p[SYN_ARM].angle = atan2(ARM_TIP[1], ARM_TIP[0]) + lift;
    /* the bucket about its pin */
    double b0[2];
    rot(lift, BUCKET_COG, origin, b0);
    rot(curl, b0, tip, bcog);
    p[SYN_BUCKET].x = bcog[0];
    p[SYN_BUCKET].y = bcog[1];
    p[SYN_BUCKET].angle = lift + curl;
    /* the cylinders between their pins */
    rot(lift, LIFT_ROD, origin, lrod);
    cyl_poses(LIFT_BASE, lrod, LIFT_BORE_LEN, LIFT_ROD_LEN, &p[SYN_LIFT_BORE], &p[SYN_LIFT_ROD]);
    rot(lift, BKT_BASE, origin, bbase);
    double r0[2];
    rot(lift, BKT_ROD, origin, r0);
    rot(curl, r0, tip, brod);
    cyl_poses(bbase, brod, BKT_BORE_LEN, BKT_ROD_LEN, &p[SYN_BUCKET_BORE], &p[SYN_BUCKET_ROD]);
    /* the link between the bucket rod's eye and the bucket */
    p[SYN_LINK].x = 0.5 * (brod[0] + tip[0]);
    p[SYN_LINK].y = 0.5 * (brod[1] + tip[1]);
    p[SYN_LINK].angle = atan2(tip[1] - brod[1], tip[0] - brod[0]);
}

static void add_material(bhl_render_def *rd, const char *name, double r, double g, double b,
                         double spec, double shin)
{
    bhl_material *m = &rd->materials[rd->n_materials++];
    snprintf(m->name, sizeof m->name, "%s", name);
    m->color[0] = r;
    m->color[1] = g;
    m->color[2] = b;
    m->specular = spec;
    m->shininess = shin;
}

static void add_part(bhl_render_def *rd, const char *name, int material)
{
    snprintf(rd->part_name[rd->n_parts], BHL_NAME_LEN, "%s", name);
    rd->part_material[rd->n_parts++] = material;
}

static void add_context(bhl_mechanism *me, const char *name, double x, double y, double z,
                        int mirrored)
{
    bhl_static_mesh *c = &me->context[me->n_context++];
    snprintf(c->name, sizeof c->name, "%s", name);
    c->pos[0] = x;
    c->pos[1] = y;
    c->pos[2] = z;
    c->mirrored = mirrored;
}

int synth_create(synth_machine *s, int segments)
{
    memset(s, 0, sizeof *s);
    if (segments < 6) segments = 6;
    bhl_model *m = calloc(1, sizeof *m);
    if (!m) return -1;
    s->model = m;
    snprintf(m->name, sizeof m->name, "synthetic loader");
    snprintf(m->path, sizeof m->path, "synthetic");

    /* hydraulic scales the HUD reads */
    m->hyd.spool_stroke = 8.73e-3;
    m->hyd.main_relief.p_crack = 215e5;
    m->hyd.main_relief.p_max = 230e5;
    m->hyd.engine.n_curve = 2;
    m->hyd.engine.curve_speed[0] = 800 * M_PI / 30;
    m->hyd.engine.curve_speed[1] = 2260 * M_PI / 30;

    /* bodies at the lowered position */
    bhl_mechanism *me = &m->mech;
    me->n_bodies = SYN_N_BODIES;
    set_body(&me->bodies[SYN_ARM], "front_arm", 1, ARM_Z, 0, 0, 0);
    set_body(&me->bodies[SYN_BUCKET], "bucket", 0, 0, 0, 0, 0);
    set_body(&me->bodies[SYN_LIFT_BORE], "lift_bore", 1, CYL_Z, 0, 0, 0);
    set_body(&me->bodies[SYN_LIFT_ROD], "lift_rod", 1, CYL_Z, 0, 0, 0);
    set_body(&me->bodies[SYN_BUCKET_BORE], "bucket_bore", 1, CYL_Z, 0, 0, 0);
    set_body(&me->bodies[SYN_BUCKET_ROD], "bucket_rod", 1, CYL_Z, 0, 0, 0);
    set_body(&me->bodies[SYN_LINK], "bucket_link", 1, CYL_Z, 0, 0, 0);
    bhl_pose p[SYN_N_BODIES];
    synth_poses(s, 0, p);
    for (int b = 0; b < SYN_N_BODIES; b++) {
        me->bodies[b].cog[0] = p[b].x;
        me->bodies[b].cog[1] = p[b].y;
        me->bodies[b].angle = p[b].angle;
    }
    add_context(me, "chassis_front", -0.9, -0.55, 0, 0);
    add_context(me, "front_wheel", -0.6, -0.85, 0.85, 1);
    add_context(me, "cab", -1.3, 0.55, 0, 0);

    /* the render block */
    bhl_render_def *rd = &m->render;
    rd->present = 1;
    add_material(rd, "yellow", 0.95, 0.72, 0.05, 0.25, 40);
    add_material(rd, "dark", 0.16, 0.16, 0.17, 0.3, 30);
    add_material(rd, "chrome", 0.80, 0.80, 0.82, 0.7, 120);
    add_material(rd, "rubber", 0.06, 0.06, 0.06, 0.05, 8);
    add_material(rd, "glass", 0.25, 0.32, 0.36, 0.6, 90);
    rd->default_material = 0;
    add_part(rd, "lift_bore", 1);
    add_part(rd, "bucket_bore", 1);
    add_part(rd, "lift_rod", 2);
    add_part(rd, "bucket_rod", 2);
    add_part(rd, "front_wheel", 3);
    add_part(rd, "cab", 4);
    rd->ground_y = -1.40;
    const double vmin[3] = {-2.3, -1.45, -1.2}, vmax[3] = {3.9, 3.2, 1.2};
    memcpy(rd->view_min, vmin, sizeof vmin);
    memcpy(rd->view_max, vmax, sizeof vmax);

    /* meshes in each body's COG frame */
    tri_list t = {0};
    int bad = 0;
    double o[3] = {0, 0, 0};
    /* arm: a plate along its x axis with a boss at each end */
    double al = sqrt(ARM_TIP[0] * ARM_TIP[0] + ARM_TIP[1] * ARM_TIP[1]);
    double sz[3] = {al, 0.28, 0.10};
    bad |= tl_box(&t, o, sz, 0);
    for (int e = -1; e <= 1; e += 2) {
        double a[3] = {0.5 * e * al, 0, -0.09}, b[3] = {0.5 * e * al, 0, 0.09};
        bad |= tl_cylinder(&t, a, b, 0.10, segments);
    }
    s->body_mesh[SYN_ARM] = tl_mesh(&t);
    /* bucket: back, floor and two side plates, 2.2 m wide */
    double back_c[3] = {-0.20, 0.20, 0}, back_s[3] = {0.06, 0.85, 2.2};
    double floor_c[3] = {0.15, -0.25, 0}, floor_s[3] = {0.75, 0.06, 2.2};
    bad |= tl_box(&t, back_c, back_s, -0.25);
    bad |= tl_box(&t, floor_c, floor_s, 0.1);
    for (int e = -1; e <= 1; e += 2) {
        double c[3] = {0.05, 0.0, 1.1 * e}, s3[3] = {0.75, 0.75, 0.03};
        bad |= tl_box(&t, c, s3, 0);
    }
    double edge_a[3] = {0.55, -0.25, -1.1}, edge_b[3] = {0.55, -0.25, 1.1};
    bad |= tl_cylinder(&t, edge_a, edge_b, 0.04, segments);
    s->body_mesh[SYN_BUCKET] = tl_mesh(&t);
    /* cylinders along their body x axis */
    const double lens[4] = {LIFT_BORE_LEN, LIFT_ROD_LEN, BKT_BORE_LEN, BKT_ROD_LEN};
    const double radii[4] = {0.065, 0.035, 0.055, 0.03};
    for (int i = 0; i < 4; i++) {
        double a[3] = {-0.5 * lens[i], 0, 0}, b[3] = {0.5 * lens[i], 0, 0};
        bad |= tl_cylinder(&t, a, b, radii[i], segments);
        s->body_mesh[SYN_LIFT_BORE + i] = tl_mesh(&t);
    }
    /* link: a short bar */
    double lsz[3] = {0.45, 0.10, 0.05};
    bad |= tl_box(&t, o, lsz, 0);
    s->body_mesh[SYN_LINK] = tl_mesh(&t);
    /* context: the chassis front frame, a front wheel (mirrored), the cab */
    double ch_s[3] = {2.6, 0.9, 0.8};
    bad |= tl_box(&t, o, ch_s, 0);
    s->context_mesh[0] = tl_mesh(&t);
    double wa[3] = {0, 0, -0.2}, wb[3] = {0, 0, 0.2};
    bad |= tl_cylinder(&t, wa, wb, 0.55, 2 * segments);
    s->context_mesh[1] = tl_mesh(&t);
    double cab_s[3] = {1.2, 1.4, 1.1};
    bad |= tl_box(&t, o, cab_s, 0);
    s->context_mesh[2] = tl_mesh(&t);
    for (int k = 0; k < 3; k++) {
        if (!s->context_mesh[k]) bad = 1;
        s->context_mesh_c[k] = s->context_mesh[k];
        if (s->context_mesh[k]) s->n_tris += s->context_mesh[k]->n_tris;
    }
    for (int b = 0; b < SYN_N_BODIES; b++) {
        if (!s->body_mesh[b]) bad = 1;
        s->body_mesh_c[b] = s->body_mesh[b];
        if (s->body_mesh[b]) s->n_tris += s->body_mesh[b]->n_tris;
    }
    if (bad) {
        synth_destroy(s);
        return -1;
    }
    return 0;
}

void synth_destroy(synth_machine *s)
{
    for (int b = 0; b < BHL_MAX_BODIES; b++) synth_mesh_free(s->body_mesh[b]);
    for (int k = 0; k < BHL_MAX_STATIC; k++) synth_mesh_free(s->context_mesh[k]);
    free(s->model);
    memset(s, 0, sizeof *s);
}

void synth_render_opts(const synth_machine *s, bhl_render_opts *o)
{
    o->body_meshes = s->body_mesh_c;
    o->context_meshes = s->context_mesh_c;
}
