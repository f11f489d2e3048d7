/* model_compile.c: what follows from a machine's parameters, and the checks that make it one
 * the simulation can take, in one place (bhl_model_compile, model.h).  The loader calls it last
 * (its own keyed checks, with the file and key in each message, come first and are stricter);
 * a model built by hand (the synthetic test machines) calls it the same way.  The simulation
 * objects (bhl_mech in src/physics/mech.c) then only assert. */
#include "bhl/bhl.h"
#include "bhl/hydraulics.h"
#include "bhl/model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define AXIS_TOL                                                                                   \
    1e-9 /* a model's slide axis may differ from the pin-to-pin direction by this, rad */
#define LOOP_TOL 1e-6 /* closed length + initial extension against the pins' distance, m */

/* ---------------------------------------------------------------- derived quantities */

static void derive_cylinder(bhl_cylinder *c)
{
    c->area_head = c->count * M_PI / 4.0 * c->bore * c->bore;
    c->area_rod = c->count * M_PI / 4.0 * (c->bore * c->bore - c->rod * c->rod);
}

static void derive(bhl_model *m)
{
    bhl_hydraulics *h = &m->hyd;
    derive_cylinder(&h->lift);
    derive_cylinder(&h->bucket);
    /* the pump's constants, eq. 2.5-2.8 (a model without a pump: none) */
    if (h->pump.displacement > 0) {
        h->pump.k_leak = bhl_pump_leak_coefficient(&h->pump, &h->fluid);
        h->pump.eff_mech = h->pump.eff_total_nom / h->pump.eff_vol_nom;
    }
    bhl_mechanism *me = &m->mech;
    for (int i = 0; i < me->n_bodies && i < BHL_MAX_BODIES; i++) {
        bhl_body *b = &me->bodies[i];
        b->member_mass = b->mirrored ? b->mass / 2 : b->mass;
    }
    if (me->lift.slider_joint >= 0 && me->lift.bore_body >= 0 && me->lift.bore_body < me->n_bodies)
        me->track = 2 * me->bodies[me->lift.bore_body].z_offset;
}

/* ---------------------------------------------------------------- checks */

/* symmetric 3x3 tensor from Ixx Iyy Izz Ixy Ixz Iyz, all finite, positive definite (Sylvester) */
static int inertia_ok(const double in[6])
{
    for (int k = 0; k < 6; k++)
        if (!isfinite(in[k])) return 0;
    double t[9] = {in[0], in[3], in[4], in[3], in[1], in[5], in[4], in[5], in[2]};
    double d1 = t[0], d2 = t[0] * t[4] - t[1] * t[3];
    double d3 = t[0] * (t[4] * t[8] - t[5] * t[7]) - t[1] * (t[3] * t[8] - t[5] * t[6]) +
                t[2] * (t[3] * t[7] - t[4] * t[6]);
    return d1 > 0 && d2 > 0 && d3 > 0;
}

static int is_body(const bhl_mechanism *me, int b)
{
    return b >= 0 && b < me->n_bodies;
}

/* does joint j connect bodies a and b (either order) */
static int joins(const bhl_joint *j, int a, int b)
{
    return (j->body[0] == a && j->body[1] == b) || (j->body[0] == b && j->body[1] == a);
}

static int joint_has(const bhl_joint *j, int b)
{
    return j->body[0] == b || j->body[1] == b;
}

static int check_actuator(const bhl_model *m, const bhl_actuator *a, const char *name, char *err,
                          size_t errlen)
{
    const bhl_mechanism *me = &m->mech;
    if (a->slider_joint < 0) return 0; /* absent */
    if (a->slider_joint >= me->n_joints || me->joints[a->slider_joint].type != BHL_PRISMATIC) {
        snprintf(err, errlen, "mechanism: %s cylinder: slider_joint is not a prismatic joint",
                 name);
        return -1;
    }
    if (!is_body(me, a->bore_body) || !is_body(me, a->rod_body) || a->bore_body == a->rod_body) {
        snprintf(err, errlen, "mechanism: %s cylinder: bore and rod must be two bodies", name);
        return -1;
    }
    if (!joins(&me->joints[a->slider_joint], a->bore_body, a->rod_body)) {
        snprintf(err, errlen,
                 "mechanism: %s cylinder: slider joint '%s' does not join bore and rod", name,
                 me->joints[a->slider_joint].name);
        return -1;
    }
    if (a->base_joint < 0 || a->base_joint >= me->n_joints ||
        me->joints[a->base_joint].type != BHL_REVOLUTE ||
        !joint_has(&me->joints[a->base_joint], a->bore_body)) {
        snprintf(err, errlen, "mechanism: %s cylinder: base_joint is not a revolute on the bore",
                 name);
        return -1;
    }
    if (a->rod_joint < 0 || a->rod_joint >= me->n_joints ||
        me->joints[a->rod_joint].type != BHL_REVOLUTE ||
        !joint_has(&me->joints[a->rod_joint], a->rod_body)) {
        snprintf(err, errlen, "mechanism: %s cylinder: rod_joint is not a revolute on the rod",
                 name);
        return -1;
    }
    if (!(isfinite(a->closed_length) && a->closed_length > 0)) {
        snprintf(err, errlen, "mechanism: %s cylinder: closed_length must be > 0", name);
        return -1;
    }
    /* a slide axis given by the model must be the pins' (ODE's slider takes the pins') */
    const double *ax = me->joints[a->slider_joint].axis;
    const double *pb = me->joints[a->base_joint].pos, *pr = me->joints[a->rod_joint].pos;
    double dx = pr[0] - pb[0], dy = pr[1] - pb[1], len = hypot(dx, dy);
    if ((ax[0] != 0 || ax[1] != 0) &&
        !(len > 0 && fabs(ax[0] * dy - ax[1] * dx) <= AXIS_TOL * len &&
          ax[0] * dx + ax[1] * dy > 0)) {
        snprintf(err, errlen, "mechanism: %s cylinder: slider axis is not base pin -> rod pin",
                 name);
        return -1;
    }
    /* the loop closes at the initial position: the pins give the initial extension */
    if (!(len > 0) || fabs(len - a->closed_length - a->initial_extension) > LOOP_TOL) {
        snprintf(err, errlen, "mechanism: %s cylinder: pins give extension %.6f m, expected %.6f m",
                 name, len - a->closed_length, a->initial_extension);
        return -1;
    }
    return 0;
}

static int check_cylinder(const bhl_cylinder *c, const bhl_actuator *a, const char *name, char *err,
                          size_t errlen)
{
    if (!(isfinite(c->stroke) && c->stroke > 0)) {
        snprintf(err, errlen, "mechanism: %s cylinder: stroke must be > 0", name);
        return -1;
    }
    if (!(isfinite(a->initial_extension) && a->initial_extension >= 0 &&
          a->initial_extension <= c->stroke)) {
        snprintf(err, errlen,
                 "mechanism: %s cylinder initial extension %g m outside the stroke 0..%g m", name,
                 a->initial_extension, c->stroke);
        return -1;
    }
    if (!(isfinite(c->stop_stiffness) && c->stop_stiffness > 0 && isfinite(c->stop_damping) &&
          c->stop_damping >= 0)) {
        snprintf(err, errlen, "mechanism: %s cylinder: end stop needs stiffness > 0, damping >= 0",
                 name);
        return -1;
    }
    if (!(isfinite(c->v_threshold) && c->v_threshold > 0 && isfinite(c->f_preload) &&
          c->f_preload >= 0 && isfinite(c->f_pressure) && c->f_pressure >= 0 &&
          isfinite(c->k_breakaway) && c->k_breakaway >= 1 && isfinite(c->c_v) && c->c_v >= 0 &&
          isfinite(c->f_viscous) && c->f_viscous >= 0)) {
        snprintf(err, errlen, "mechanism: %s cylinder: friction parameters out of range (eq. 3.1)",
                 name);
        return -1;
    }
    return 0;
}

static int check_bodies_joints(const bhl_mechanism *me, char *err, size_t errlen)
{
    if (me->n_bodies < 1 || me->n_bodies > BHL_MAX_BODIES || me->n_joints < 1 ||
        me->n_joints > BHL_MAX_JOINTS) {
        snprintf(err, errlen, "mechanism: the model has no linkage (%d bodies, %d joints)",
                 me->n_bodies, me->n_joints);
        return -1;
    }
    if (!(isfinite(me->gravity) && me->gravity >= 0)) {
        snprintf(err, errlen, "mechanism: gravity must be >= 0");
        return -1;
    }
    /* bodies: positive mass, finite pose, positive-definite inertia */
    for (int i = 0; i < me->n_bodies; i++) {
        const bhl_body *b = &me->bodies[i];
        if (!(isfinite(b->mass) && b->mass > 0)) {
            snprintf(err, errlen, "mechanism: body '%s': mass must be > 0", b->name);
            return -1;
        }
        if (!(isfinite(b->cog[0]) && isfinite(b->cog[1]) && isfinite(b->angle))) {
            snprintf(err, errlen, "mechanism: body '%s': pose is not finite", b->name);
            return -1;
        }
        if (!inertia_ok(b->inertia)) {
            snprintf(err, errlen, "mechanism: body '%s': inertia tensor is not positive definite",
                     b->name);
            return -1;
        }
    }
    /* joints: bodies in range, two different ones, finite pins */
    for (int j = 0; j < me->n_joints; j++) {
        const bhl_joint *jt = &me->joints[j];
        int a = jt->body[0], b = jt->body[1];
        if (!(a == -1 || is_body(me, a)) || !(b == -1 || is_body(me, b)) || a == b) {
            snprintf(err, errlen, "mechanism: joint '%s': bodies %d, %d are not two of 0..%d or -1",
                     jt->name, a, b, me->n_bodies - 1);
            return -1;
        }
        if (jt->type != BHL_REVOLUTE && jt->type != BHL_PRISMATIC) {
            snprintf(err, errlen, "mechanism: joint '%s': unknown type", jt->name);
            return -1;
        }
        if (jt->type == BHL_REVOLUTE && !(isfinite(jt->pos[0]) && isfinite(jt->pos[1]))) {
            snprintf(err, errlen, "mechanism: joint '%s': pin position is not finite", jt->name);
            return -1;
        }
    }
    return 0;
}

/* the linkage as bhl_mech and kin.h take it */
static int check_mechanism(const bhl_model *m, char *err, size_t errlen)
{
    const bhl_mechanism *me = &m->mech;
    if (check_bodies_joints(me, err, errlen) || check_actuator(m, &me->lift, "lift", err, errlen) ||
        check_actuator(m, &me->bucket, "bucket", err, errlen))
        return -1;
    /* every prismatic joint is a cylinder's: its axis comes from the cylinder's pins */
    for (int j = 0; j < me->n_joints; j++) {
        if (me->joints[j].type == BHL_PRISMATIC &&
            !(j == me->lift.slider_joint || j == me->bucket.slider_joint)) {
            snprintf(err, errlen, "mechanism: prismatic joint '%s' is not a cylinder's",
                     me->joints[j].name);
            return -1;
        }
    }
    if (me->lift.slider_joint >= 0 && me->lift.slider_joint == me->bucket.slider_joint) {
        snprintf(err, errlen, "mechanism: lift and bucket cylinders share a slider joint");
        return -1;
    }
    if (me->lift.slider_joint >= 0 && check_cylinder(&m->hyd.lift, &me->lift, "lift", err, errlen))
        return -1;
    if (me->bucket.slider_joint >= 0 &&
        check_cylinder(&m->hyd.bucket, &me->bucket, "bucket", err, errlen))
        return -1;
    /* a bucket carries a payload: its inertia per kg */
    if (is_body(me, me->bucket_body) &&
        !(isfinite(me->payload_cog[0]) && isfinite(me->payload_cog[1]) &&
          inertia_ok(me->payload_inertia))) {
        snprintf(err, errlen, "mechanism: payload inertia per kg is not positive definite");
        return -1;
    }
    return 0;
}

int bhl_model_compile(bhl_model *m, char *err, size_t errlen)
{
    char scratch[BHL_ERRLEN];
    if (!err || errlen == 0) err = scratch, errlen = sizeof scratch;
    err[0] = '\0';
    if (!m) {
        snprintf(err, errlen, "no model");
        return -1;
    }
    /* a model without a linkage (the circuit alone) has nothing of it to check */
    if ((m->mech.n_bodies != 0 || m->mech.n_joints != 0) && check_mechanism(m, err, errlen))
        return -1;
    derive(m);
    return 0;
}
