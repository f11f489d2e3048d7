/* model_mech.c: the "mechanism" block of a machine description: bodies with their mass
 * properties and meshes, joints (pins) at the initial position, the cylinders' place in the
 * linkage, the payload and the static context meshes.  See docs/machine-format.md. */
#include "sim/model_load.h"

#include "bhl/kin.h"
#include "bhl/units.h"
#include "common/util.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define PIN_MIN_GAP     1e-3   /* pins of one body closer than this coincide, m */
#define LOOP_TOL        0.5e-3 /* closed length + initial extension vs pin distance, m */
#define REQUIRED_DOF    2      /* thesis §3: a two degree of freedom mechanism */
#define INERTIA_REL_TOL 1e-9   /* slack of the triangle inequalities, relative */

/* a body index by name; -1 for "chassis"; -2 when unknown */
static int body_index(const bhl_mechanism *me, const char *name)
{
    if (strcmp(name, "chassis") == 0) return -1;
    for (int i = 0; i < me->n_bodies; i++)
        if (strcmp(me->bodies[i].name, name) == 0) return i;
    return -2;
}

static int joint_index(const bhl_mechanism *me, const char *name)
{
    for (int i = 0; i < me->n_joints; i++)
        if (strcmp(me->joints[i].name, name) == 0) return i;
    return -1;
}

static const char *body_name(const bhl_mechanism *me, int b)
{
    return b < 0 ? "chassis" : me->bodies[b].name;
}

/* a required boolean */
static void read_bool(bhl_jobj *o, const char *key, int *out)
{
    if (bhl_jreader_failed(o->r)) return;
    if (!bhl_jobj_has(o, key)) {
        bhl_jobj_fail(o, key, "missing (required boolean)");
        return;
    }
    bhl_jobj_bool_opt(o, key, out);
}

/* a sha256 given as 64 lowercase hex digits */
static void read_sha(bhl_jobj *o, const char *key, char out[65])
{
    if (bhl_jobj_str(o, key, out, 65)) return;
    int ok = strlen(out) == 64;
    for (int i = 0; ok && i < 64; i++) ok = isxdigit((unsigned char)out[i]) && !isupper(out[i]);
    if (!ok) bhl_jobj_fail(o, key, "must be 64 lowercase hex digits (sha256 of the mesh file)");
}

/* a mesh file name: plain name in the mesh directory */
static void read_mesh_name(bhl_jobj *o, const char *key, char *out, size_t n)
{
    if (bhl_jobj_str(o, key, out, n)) return;
    if (!out[0] || strchr(out, '/') || strchr(out, '\\') || out[0] == '.')
        bhl_jobj_fail(o, key, "must be a file name in mesh_dir (no path)");
}

/* inertia tensor elements Ixx Iyy Izz Ixy Ixz Iyz: positive definite, triangle inequalities */
static void check_inertia(bhl_jobj *o, const char *key, const double I[6])
{
    if (bhl_jreader_failed(o->r)) return;
    double a = I[0], b = I[1], c = I[2], xy = I[3], xz = I[4], yz = I[5];
    double m2 = a * b - xy * xy;
    double det = a * (b * c - yz * yz) - xy * (xy * c - yz * xz) + xz * (xy * yz - b * xz);
    if (!(a > 0 && m2 > 0 && det > 0)) {
        bhl_jobj_fail(o, key, "inertia tensor must be positive definite");
        return;
    }
    /* principal moments obey the triangle inequality; the diagonal of any frame does too */
    double s = INERTIA_REL_TOL * (a + b + c);
    if (a + b < c - s || b + c < a - s || a + c < b - s)
        bhl_jobj_fail(o, key, "Ixx, Iyy, Izz violate the triangle inequality (%g, %g, %g)", a, b,
                      c);
}

static void load_body(bhl_jobj *bodies, const char *name, bhl_mechanism *me)
{
    bhl_jobj o;
    if (bhl_jobj_object(bodies, name, &o)) return;
    if (strlen(name) >= BHL_NAME_LEN || strcmp(name, "chassis") == 0) {
        bhl_jobj_fail(bodies, name,
                      strcmp(name, "chassis") == 0 ? "\"chassis\" is the ground, not a body"
                                                   : "body name too long");
        return;
    }
    if (me->n_bodies >= BHL_MAX_BODIES) {
        bhl_jobj_fail(bodies, name, "too many bodies (limit %d)", BHL_MAX_BODIES);
        return;
    }
    bhl_body *b = &me->bodies[me->n_bodies++];
    snprintf(b->name, sizeof b->name, "%s", name);
    read_bool(&o, "mirrored", &b->mirrored);
    if (b->mirrored)
        bhl_jobj_pnum(&o, "lateral_offset_mm", BHL_M_PER_MM, BHL_POSITIVE(5000), &b->z_offset);
    read_mesh_name(&o, "mesh", b->mesh, sizeof b->mesh);
    read_sha(&o, "mesh_sha256", b->mesh_sha256);
    bhl_jobj_pnum(&o, "mass_kg", 1.0, BHL_POSITIVE(1e6), &b->mass);
    int n = 0;
    bhl_jobj_pvec(&o, "cog_mm", BHL_M_PER_MM, BHL_RANGE(-1e5, 1e5), 2, 2, b->cog, &n);
    bhl_jobj_pnum(&o, "angle_deg", BHL_RAD_PER_DEG, BHL_RANGE(-360, 360), &b->angle);
    bhl_jobj_pvec(&o, "inertia_kg_m2", 1.0, BHL_RANGE(-1e6, 1e6), 6, 6, b->inertia, &n);
    check_inertia(&o, "inertia_kg_m2", b->inertia);
    bhl_jobj_skip(&o, "shape"); /* mesh generator inputs (tools/meshgen) */
    bhl_jobj_end(&o);
    b->member_mass = b->mirrored ? b->mass / 2 : b->mass;
}

static void load_joint(bhl_jobj *joints, const char *name, bhl_mechanism *me)
{
    bhl_jobj o;
    if (bhl_jobj_object(joints, name, &o)) return;
    if (strlen(name) >= BHL_NAME_LEN) {
        bhl_jobj_fail(joints, name, "joint name too long");
        return;
    }
    if (me->n_joints >= BHL_MAX_JOINTS) {
        bhl_jobj_fail(joints, name, "too many joints (limit %d)", BHL_MAX_JOINTS);
        return;
    }
    bhl_joint *j = &me->joints[me->n_joints++];
    snprintf(j->name, sizeof j->name, "%s", name);
    char type[16] = "", bn[2][BHL_NAME_LEN] = {"", ""};
    bhl_jobj_str(&o, "type", type, sizeof type);
    if (!bhl_jreader_failed(o.r) && strcmp(type, "revolute") && strcmp(type, "prismatic"))
        bhl_jobj_fail(&o, "type", "must be \"revolute\" or \"prismatic\" (is \"%s\")", type);
    j->type = strcmp(type, "prismatic") == 0 ? BHL_PRISMATIC : BHL_REVOLUTE;
    static const char *keys[2] = {"body0", "body1"};
    for (int s = 0; s < 2; s++) {
        if (bhl_jobj_str(&o, keys[s], bn[s], sizeof bn[s])) break;
        j->body[s] = body_index(me, bn[s]);
        if (j->body[s] == -2)
            bhl_jobj_fail(&o, keys[s], "no body named \"%s\" (bodies or \"chassis\")", bn[s]);
    }
    if (!bhl_jreader_failed(o.r) && j->body[0] == j->body[1])
        bhl_jobj_fail(&o, "body1", "must differ from body0 (\"%s\")", bn[0]);
    if (j->type == BHL_REVOLUTE) {
        int n = 0;
        bhl_jobj_pvec(&o, "pin_mm", BHL_M_PER_MM, BHL_RANGE(-1e5, 1e5), 2, 2, j->pos, &n);
    }
    bhl_jobj_end(&o);
}

/* a revolute joint named by key, which must hold body b */
static int cyl_joint(bhl_jobj *o, const char *key, const bhl_mechanism *me, int b, int type)
{
    char name[BHL_NAME_LEN] = "";
    if (bhl_jobj_str(o, key, name, sizeof name)) return -1;
    int j = joint_index(me, name);
    if (j < 0) {
        bhl_jobj_fail(o, key, "no joint named \"%s\"", name);
        return -1;
    }
    const bhl_joint *jt = &me->joints[j];
    if ((int)jt->type != type) {
        bhl_jobj_fail(o, key, "joint \"%s\" must be %s", name,
                      type == BHL_REVOLUTE ? "revolute" : "prismatic");
        return -1;
    }
    if (b > -2 && jt->body[0] != b && jt->body[1] != b) {
        bhl_jobj_fail(o, key, "joint \"%s\" does not hold body \"%s\"", name, body_name(me, b));
        return -1;
    }
    return j;
}

static void load_cylinder(bhl_jobj *cyls, const char *key, bhl_model *m, bhl_actuator *a,
                          double stroke)
{
    bhl_mechanism *me = &m->mech;
    bhl_jobj o;
    if (bhl_jobj_object(cyls, key, &o)) return;
    char bore[BHL_NAME_LEN] = "", rod[BHL_NAME_LEN] = "";
    if (!bhl_jobj_str(&o, "bore_body", bore, sizeof bore) &&
        (a->bore_body = body_index(me, bore)) < 0)
        bhl_jobj_fail(&o, "bore_body", "no body named \"%s\"", bore);
    if (!bhl_jobj_str(&o, "rod_body", rod, sizeof rod) && (a->rod_body = body_index(me, rod)) < 0)
        bhl_jobj_fail(&o, "rod_body", "no body named \"%s\"", rod);
    if (bhl_jreader_failed(o.r)) return;
    a->base_joint = cyl_joint(&o, "base_joint", me, a->bore_body, BHL_REVOLUTE);
    a->rod_joint = cyl_joint(&o, "rod_joint", me, a->rod_body, BHL_REVOLUTE);
    a->slider_joint = cyl_joint(&o, "slider_joint", me, -2, BHL_PRISMATIC);
    bhl_jobj_pnum(&o, "closed_length_mm", BHL_M_PER_MM, BHL_POSITIVE(1e5), &a->closed_length);
    bhl_jobj_pnum(&o, "initial_extension_mm", BHL_M_PER_MM, BHL_RANGE(-1e5, 1e5),
                  &a->initial_extension);
    bhl_jobj_end(&o);
    if (bhl_jreader_failed(o.r)) return;
    bhl_joint *sl = &me->joints[a->slider_joint];
    if (sl->body[0] != a->bore_body || sl->body[1] != a->rod_body) {
        bhl_jobj_fail(&o, "slider_joint", "joint \"%s\" must have body0 \"%s\", body1 \"%s\"",
                      sl->name, bore, rod);
        return;
    }
    a->stroke = stroke;
    if (a->initial_extension < 0 || a->initial_extension > stroke) {
        bhl_jobj_fail(&o, "initial_extension_mm",
                      "must lie within [0, stroke] = [0, %.1f] mm (is %.1f)", stroke / BHL_M_PER_MM,
                      a->initial_extension / BHL_M_PER_MM);
        return;
    }
    /* the loop must close at the initial position */
    const double *pb = me->joints[a->base_joint].pos, *pr = me->joints[a->rod_joint].pos;
    double d[2] = {pr[0] - pb[0], pr[1] - pb[1]}, len = hypot(d[0], d[1]);
    double want = a->closed_length + a->initial_extension;
    if (fabs(len - want) > LOOP_TOL) {
        bhl_jobj_fail(cyls, key,
                      "loop cannot close: closed_length_mm + initial_extension_mm = %.1f mm but "
                      "pins %s and %s are %.1f mm apart",
                      want / BHL_M_PER_MM, me->joints[a->base_joint].name,
                      me->joints[a->rod_joint].name, len / BHL_M_PER_MM);
        return;
    }
    /* within tolerance: the closed length that makes the initial position exact (the file's
     * value is rounded to its printed digits) */
    a->closed_length = len - a->initial_extension;
    /* the slide axis runs from the base pin to the rod pin */
    sl->pos[0] = pb[0];
    sl->pos[1] = pb[1];
    sl->axis[0] = d[0] / len;
    sl->axis[1] = d[1] / len;
}

static void load_payload(bhl_jobj *o, bhl_mechanism *me)
{
    int n = 0;
    bhl_jobj_pnum(o, "rated_kg", 1.0, BHL_NONNEG(1e6), &me->rated_payload);
    bhl_jobj_pnum(o, "design_pressure_bar", 1e5, BHL_POSITIVE(2000), &me->design_pressure);
    bhl_jobj_pvec(o, "cog_in_bucket_mm", BHL_M_PER_MM, BHL_RANGE(-1e5, 1e5), 2, 2, me->payload_cog,
                  &n);
    bhl_jobj_pvec(o, "inertia_per_kg_m2", 1.0, BHL_RANGE(-1e3, 1e3), 6, 6, me->payload_inertia, &n);
    check_inertia(o, "inertia_per_kg_m2", me->payload_inertia);
    bhl_jobj_end(o);
}

static void load_context(bhl_jobj *ctx, bhl_mechanism *me)
{
    int n = bhl_jobj_size(ctx);
    if (n > BHL_MAX_STATIC) {
        bhl_jobj_fail(ctx, NULL, "too many context meshes (limit %d)", BHL_MAX_STATIC);
        return;
    }
    for (int i = 0; i < n && !bhl_jreader_failed(ctx->r); i++) {
        const char *name = bhl_jobj_key(ctx, i);
        bhl_jobj o;
        if (bhl_jobj_object(ctx, name, &o)) return;
        if (strlen(name) >= BHL_NAME_LEN) {
            bhl_jobj_fail(ctx, name, "name too long");
            return;
        }
        bhl_static_mesh *s = &me->context[me->n_context++];
        snprintf(s->name, sizeof s->name, "%s", name);
        int k = 0;
        read_mesh_name(&o, "mesh", s->mesh, sizeof s->mesh);
        read_sha(&o, "mesh_sha256", s->mesh_sha256);
        bhl_jobj_pvec(&o, "pos_mm", BHL_M_PER_MM, BHL_RANGE(-1e5, 1e5), 3, 3, s->pos, &k);
        bhl_jobj_pnum(&o, "angle_deg", BHL_RAD_PER_DEG, BHL_RANGE(-360, 360), &s->angle);
        read_bool(&o, "mirrored", &s->mirrored);
        bhl_jobj_skip(&o, "shape");
        bhl_jobj_end(&o);
    }
}

/* pins of one body closer than PIN_MIN_GAP: an error naming both */
static void check_pins(bhl_jobj *joints, const bhl_mechanism *me)
{
    for (int a = 0; a < me->n_joints; a++)
        for (int b = a + 1; b < me->n_joints; b++) {
            const bhl_joint *ja = &me->joints[a], *jb = &me->joints[b];
            if (ja->type != BHL_REVOLUTE || jb->type != BHL_REVOLUTE) continue;
            for (int sa = 0; sa < 2; sa++)
                for (int sb = 0; sb < 2; sb++) {
                    int body = ja->body[sa];
                    if (body != jb->body[sb]) continue;
                    double d = hypot(ja->pos[0] - jb->pos[0], ja->pos[1] - jb->pos[1]);
                    if (d < PIN_MIN_GAP) {
                        bhl_jobj_fail(joints, jb->name,
                                      "pin coincides with pin %s on body %s (%.2f mm apart, "
                                      "pins of a body must be >= %.0f mm apart)",
                                      ja->name, body_name(me, body), d / BHL_M_PER_MM,
                                      PIN_MIN_GAP / BHL_M_PER_MM);
                        return;
                    }
                }
        }
}

/* a joint the rest of bhlsim reports by name (thesis Table 5.1) */
static void require_joint(bhl_jobj *joints, const bhl_mechanism *me, const char *name,
                          const char *b0, const char *b1, const char *what)
{
    if (bhl_jreader_failed(joints->r)) return;
    int j = joint_index(me, name);
    if (j < 0 || me->joints[j].type != BHL_REVOLUTE ||
        strcmp(body_name(me, me->joints[j].body[0]), b0) ||
        strcmp(body_name(me, me->joints[j].body[1]), b1))
        bhl_jobj_fail(joints, NULL,
                      "needs the revolute joint \"%s\" with body0 \"%s\", body1 \"%s\" (%s)", name,
                      b0, b1, what);
}

void bhl_model_load_mechanism(bhl_jobj *o, bhl_model *m)
{
    bhl_mechanism *me = &m->mech;
    memset(me, 0, sizeof *me);
    bhl_jobj bodies, joints, cyls, sub;
    char dir[256] = "";
    bhl_jobj_pnum(o, "gravity_m_per_s2", 1.0, BHL_POSITIVE(100), &me->gravity);
    bhl_jobj_pnum(o, "steel_density_kg_per_m3", 1.0, BHL_RANGE(1000, 30000), &me->density);
    if (!bhl_jobj_str(o, "mesh_dir", dir, sizeof dir) &&
        bhl_path_relative_to(m->path, dir, m->mesh_dir, sizeof m->mesh_dir) != 0)
        bhl_jobj_fail(o, "mesh_dir", "path too long with the machine file's directory (limit %zu "
                      "characters)", sizeof m->mesh_dir - 1);

    /* bodies, then the joints that name them */
    if (!bhl_jobj_object(o, "bodies", &bodies)) {
        int n = bhl_jobj_size(&bodies);
        for (int i = 0; i < n && !bhl_jreader_failed(o->r); i++)
            load_body(&bodies, bhl_jobj_key(&bodies, i), me);
        bhl_jobj_end(&bodies);
    }
    if (bhl_jreader_failed(o->r)) return;
    me->arm_body = body_index(me, "front_arm");
    me->bucket_body = body_index(me, "bucket");
    if (me->arm_body < 0 || me->bucket_body < 0) {
        bhl_jobj_fail(&bodies, NULL, "needs the bodies \"front_arm\" and \"bucket\"");
        return;
    }
    if (!bhl_jobj_object(o, "joints", &joints)) {
        int n = bhl_jobj_size(&joints);
        for (int i = 0; i < n && !bhl_jreader_failed(o->r); i++)
            load_joint(&joints, bhl_jobj_key(&joints, i), me);
        bhl_jobj_end(&joints);
    }
    if (bhl_jreader_failed(o->r)) return;
    check_pins(&joints, me);
    require_joint(&joints, me, "chassis_arm", "chassis", "front_arm", "thesis F1");
    require_joint(&joints, me, "liftrod_arm", "front_arm", "lift_rod", "thesis F2");
    for (int b = 0; b < me->n_bodies && !bhl_jreader_failed(o->r); b++) {
        int used = 0;
        for (int j = 0; j < me->n_joints; j++)
            used |= me->joints[j].body[0] == b || me->joints[j].body[1] == b;
        if (!used) bhl_jobj_fail(&bodies, me->bodies[b].name, "no joint holds this body");
    }

    /* the cylinders' place in the linkage; strokes come from the hydraulics block */
    if (!bhl_jobj_object(o, "cylinders", &cyls)) {
        load_cylinder(&cyls, "lift", m, &me->lift, m->hyd.lift.stroke);
        load_cylinder(&cyls, "bucket", m, &me->bucket, m->hyd.bucket.stroke);
        bhl_jobj_end(&cyls);
    }
    for (int j = 0; j < me->n_joints && !bhl_jreader_failed(o->r); j++)
        if (me->joints[j].type == BHL_PRISMATIC && j != me->lift.slider_joint &&
            j != me->bucket.slider_joint)
            bhl_jobj_fail(&joints, me->joints[j].name,
                          "prismatic joint used by no cylinder (its axis is the cylinder's)");
    if (!bhl_jobj_object(o, "payload", &sub)) load_payload(&sub, me);
    if (!bhl_jobj_object(o, "context", &sub)) {
        load_context(&sub, me);
        bhl_jobj_end(&sub);
    }
    bhl_jobj_end(o);
    if (bhl_jreader_failed(o->r)) return;

    /* thesis §3: a two degree of freedom mechanism */
    int dof = bhl_kin_dof(m);
    if (dof != REQUIRED_DOF)
        bhl_jobj_fail(&joints, NULL, "the linkage has %d degrees of freedom (must be %d)", dof,
                      REQUIRED_DOF);
    me->track = 2 * me->bodies[me->lift.bore_body].z_offset;
}
