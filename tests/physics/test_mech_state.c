/* test_mech_state: checkpoints, determinism, allocation-free stepping, bad input.
 *  - a run stopped (bhl_mech_get_state) and resumed, in the same object or a new one,
 *    continues byte-identically (every output struct compared with memcmp) through friction,
 *    stop impacts and payload; the quaternions it stores are often not fixed points of ODE's
 *    normalisation (counted with the same arithmetic), which is why a naive save/restore of the
 *    body quaternion would not be exact;
 *  - no allocation in bhl_mech_step or the state calls (malloc counted, not under ASan);
 *  - bad arguments give NULL and a message, bad models are refused by bhl_model_compile (the
 *    checks bhl_mech_create relies on and asserts), non-finite inputs BHL_EINVAL, a state
 *    gone non-finite is rolled back; several mechanisms live and die in any order. */
#include "bhl/bhl.h"
#include "bhl/mech.h"
#include "check.h"
#include "mech_synth.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------- allocation counting */
#if defined(__SANITIZE_ADDRESS__)
#define COUNT_ALLOCS 0
#else
#define COUNT_ALLOCS 1
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void *__libc_memalign(size_t, size_t);
static long n_allocs = 0;
void *malloc(size_t n)
{
    n_allocs++;
    return __libc_malloc(n);
}
void *calloc(size_t a, size_t b)
{
    n_allocs++;
    return __libc_calloc(a, b);
}
void *realloc(void *p, size_t n)
{
    n_allocs++;
    return __libc_realloc(p, n);
}
void *aligned_alloc(size_t al, size_t n)
{
    n_allocs++;
    return __libc_memalign(al, n);
}
int posix_memalign(void **p, size_t al, size_t n)
{
    n_allocs++;
    *p = __libc_memalign(al, n);
    return *p ? 0 : 12;
}
#endif

static const double X1 = 0.2, X2 = 0.3, H = 1e-3, PAYLOAD = 700; /* m, m, s, kg */

/* inputs that make the run eventful: friction, stick-slip and both stops */
static bhl_mech_input input_at(const double f[2], long n)
{
    double t = n * H;
    bhl_mech_input in = {.f_lift = f[0] * (1 + 0.35 * sin(2.0 * t)),
                         .f_bucket = f[1] + 9000 * sin(3.0 * t),
                         .p_lift = {120e5 + 40e5 * sin(t), 8e5},
                         .p_bucket = {60e5, 30e5}};
    return in;
}

/* ODE's quaternion normalisation, the same arithmetic (dxSafeNormalize4) */
static void normalise4(const double q[4], double r[4])
{
    double l = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    l = 1.0 / sqrt(l);
    for (int k = 0; k < 4; k++) r[k] = q[k] * l;
}

static void test_checkpoint(int substeps)
{
    bhl_model *m = calloc(1, sizeof *m);
    CHECK(ml_model(m, X1, X2) == 0);
    double f[2];
    ml_virtual_work(m, X1, X2, PAYLOAD, f);
    char err[BHL_ERRLEN];
    bhl_mech_opts o = bhl_mech_default_opts();
    o.contact_substeps = substeps;
    bhl_mech *a = bhl_mech_create(m, X1, X2, PAYLOAD, H, &o, err, sizeof err);
    bhl_mech *b = bhl_mech_create(m, X1, X2, PAYLOAD, H, &o, err, sizeof err);
    CHECK(a && b);
    if (!a || !b) {
        bhl_mech_destroy(a);
        free(m);
        return;
    }
    const long n_cut = 3000, n_more = 3000;
    int ns = bhl_mech_state_size(a);
    double *s = calloc((size_t)ns, sizeof *s), *s2 = calloc((size_t)ns, sizeof *s2);
    bhl_mech_output *ref = calloc((size_t)n_more + 1, sizeof *ref);
    int contact = 0, not_fixed = 0, naive_off = 0, n_q = 0;
    for (long n = 0; n < n_cut; n++) {
        bhl_mech_input in = input_at(f, n);
        CHECK(bhl_mech_step(a, &in) == BHL_OK);
        contact |= bhl_mech_out(a)->stop_contact;
        /* how often is the stored quaternion not a fixed point of the normalisation, and how
         * often would re-setting ODE's own quaternion change it */
        bhl_mech_get_state(a, s);
        for (int i = 0; i < m->mech.n_bodies; i++) {
            const double *q = s + 1 + 13 * i + 3;
            double r[4], r2[4];
            normalise4(q, r);
            normalise4(r, r2);
            not_fixed += memcmp(q, r, sizeof r) != 0;
            naive_off += memcmp(r, r2, sizeof r) != 0;
            n_q++;
        }
    }
    bhl_mech_get_state(a, s);
    ref[0] = *bhl_mech_out(a);
    for (long n = 0; n < n_more; n++) {
        bhl_mech_input in = input_at(f, n_cut + n);
        CHECK(bhl_mech_step(a, &in) == BHL_OK);
        ref[n + 1] = *bhl_mech_out(a);
        contact |= ref[n + 1].stop_contact;
    }
    /* resume in a fresh object and in the same one */
    int same_b = 1, same_a = 1;
    CHECK(bhl_mech_set_state(b, s) == BHL_OK);
    same_b &= memcmp(bhl_mech_out(b), &ref[0], sizeof ref[0]) == 0;
    CHECK(bhl_mech_set_state(a, s) == BHL_OK);
    same_a &= memcmp(bhl_mech_out(a), &ref[0], sizeof ref[0]) == 0;
    bhl_mech_get_state(b, s2);
    CHECK(memcmp(s, s2, sizeof *s * (size_t)ns) == 0);
    for (long n = 0; n < n_more; n++) {
        bhl_mech_input in = input_at(f, n_cut + n);
        CHECK(bhl_mech_step(b, &in) == BHL_OK);
        CHECK(bhl_mech_step(a, &in) == BHL_OK);
        same_b &= memcmp(bhl_mech_out(b), &ref[n + 1], sizeof ref[0]) == 0;
        same_a &= memcmp(bhl_mech_out(a), &ref[n + 1], sizeof ref[0]) == 0;
    }
    fprintf(stderr,
            "checkpoint (contact sub-steps %d) at step %ld, %ld more: new object identical %d, "
            "same object identical %d; stop contacts 0x%x; stored quaternions not "
            "normalisation fixed points %d of %d, a naive re-set would change %d\n",
            substeps, n_cut, n_more, same_b, same_a, contact, not_fixed, n_q, naive_off);
    CHECK(same_b);
    CHECK(same_a);
    CHECK(contact == 3);
    CHECK(naive_off > 0); /* the test does exercise the renormalisation trap */

    /* a bad state is refused and changes nothing */
    s2[5] = NAN;
    CHECK(bhl_mech_set_state(b, s2) == BHL_EINVAL);
    bhl_mech_get_state(b, s2);
    for (int i = 0; i < 4; i++) s2[1 + 3 + i] = 0;
    CHECK(bhl_mech_set_state(b, s2) == BHL_EINVAL);
    free(s);
    free(s2);
    free(ref);
    bhl_mech_destroy(a);
    bhl_mech_destroy(b);
    free(m);
}

static void test_no_alloc(int substeps)
{
    bhl_model *m = calloc(1, sizeof *m);
    CHECK(ml_model(m, X1, X2) == 0);
    double f[2];
    ml_virtual_work(m, X1, X2, PAYLOAD, f);
    char err[BHL_ERRLEN];
    bhl_mech_opts o = bhl_mech_default_opts();
    o.contact_substeps = substeps;
    bhl_mech *mc = bhl_mech_create(m, X1, X2, PAYLOAD, H, &o, err, sizeof err);
    CHECK(mc != NULL);
    if (!mc) return free(m);
    double *s = calloc((size_t)bhl_mech_state_size(mc), sizeof *s);
#if COUNT_ALLOCS
    long before = n_allocs;
#endif
    int contact = 0;
    for (long n = 0; n < 4000; n++) {
        bhl_mech_input in = input_at(f, n);
        CHECK(bhl_mech_step(mc, &in) == BHL_OK);
        contact |= bhl_mech_out(mc)->stop_contact;
        if (n == 2000) {
            bhl_mech_get_state(mc, s);
            CHECK(bhl_mech_set_state(mc, s) == BHL_OK);
        }
    }
#if COUNT_ALLOCS
    fprintf(stderr,
            "allocations in 4000 steps (contact sub-steps %d) and a get/set state: %ld (stop "
            "contacts 0x%x)\n",
            substeps, n_allocs - before, contact);
    CHECK(n_allocs == before);
#else
    fprintf(stderr, "allocation count skipped under AddressSanitizer\n");
#endif
    free(s);
    bhl_mech_destroy(mc);
    free(m);
}

/* a bad model or argument: NULL with a message containing `what` */
static void expect_fail(const bhl_model *m, double x1, double x2, double payload, double h,
                        const bhl_mech_opts *o, const char *what)
{
    char err[BHL_ERRLEN] = "";
    bhl_mech *mc = bhl_mech_create(m, x1, x2, payload, h, o, err, sizeof err);
    CHECK(mc == NULL);
    CHECK(strstr(err, what) != NULL);
    if (mc || !strstr(err, what)) fprintf(stderr, "  expected '%s', got '%s'\n", what, err);
    bhl_mech_destroy(mc);
}

/* a broken model: bhl_model_compile refuses it with a message containing `what` */
static void expect_bad_model(bhl_model *m, const char *what)
{
    char err[BHL_ERRLEN] = "";
    int rc = bhl_model_compile(m, err, sizeof err);
    CHECK(rc == -1);
    CHECK(strstr(err, what) != NULL);
    if (rc != -1 || !strstr(err, what)) fprintf(stderr, "  expected '%s', got '%s'\n", what, err);
}

static void test_bad_input(void)
{
    bhl_model *m = calloc(1, sizeof *m), *b = calloc(1, sizeof *b);
    CHECK(ml_model(m, X1, X2) == 0);
    bhl_mech_opts o = bhl_mech_default_opts();
    expect_fail(NULL, X1, X2, 0, H, NULL, "no model");
    expect_fail(m, X1, X2, 0, 0, NULL, "step h");
    expect_fail(m, X1, X2, 0, NAN, NULL, "step h");
    expect_fail(m, X1, X2, -1, H, NULL, "payload");
    expect_fail(m, X1, X2, INFINITY, H, NULL, "payload");
    o.contact_substeps = -1;
    expect_fail(m, X1, X2, 0, H, &o, "contact_substeps");
    o.contact_substeps = 0; /* a zero-initialised option: off */
    bhl_mech *zero = bhl_mech_create(m, X1, X2, 0, H, &o, NULL, 0);
    CHECK(zero != NULL);
    bhl_mech_destroy(zero);
    o = bhl_mech_default_opts();
    expect_fail(m, -0.01, X2, 0, H, NULL, "outside the stroke");
    expect_fail(m, X1, NAN, 0, H, NULL, "outside the stroke");
    expect_fail(m, X1, 0.7, 0, H, NULL, "outside the stroke");
    /* broken models: the checks of the model's compile step (bhl_mech_create asserts them) */
    *b = *m, b->mech.n_bodies = 0;
    expect_bad_model(b, "no linkage");
    expect_fail(b, X1, X2, 0, H, NULL, "no linkage"); /* nothing to build: refused there too */
    *b = *m, b->mech.bodies[ML_BOOM].mass = 0;
    expect_bad_model(b, "body 'boom': mass");
    *b = *m, b->mech.bodies[ML_BUCKET].inertia[2] = -1;
    expect_bad_model(b, "body 'bucket': inertia");
    *b = *m, b->mech.bodies[ML_BUCKET].inertia[3] = 100; /* |Ixy| > sqrt(Ixx Iyy) */
    expect_bad_model(b, "positive definite");
    *b = *m, b->mech.bodies[ML_LROD].cog[1] = NAN;
    expect_bad_model(b, "pose is not finite");
    *b = *m, b->mech.joints[ML_J_LEYE].body[1] = 99;
    expect_bad_model(b, "joint 'lift_eye'");
    *b = *m, b->mech.joints[ML_J_LEYE].body[0] = -1, b->mech.joints[ML_J_LEYE].body[1] = -1;
    expect_bad_model(b, "joint 'lift_eye'");
    *b = *m, b->mech.joints[ML_J_BOOM_BUCKET].type = BHL_PRISMATIC;
    expect_bad_model(b, "is not a cylinder's");
    *b = *m, b->mech.lift.slider_joint = ML_J_LEYE;
    expect_bad_model(b, "lift cylinder: slider_joint");
    *b = *m, b->mech.bucket.rod_joint = ML_J_LEYE;
    expect_bad_model(b, "bucket cylinder: rod_joint");
    *b = *m, b->mech.joints[ML_J_LSLIDE].axis[0] = 1, b->mech.joints[ML_J_LSLIDE].axis[1] = 0;
    expect_bad_model(b, "slider axis");
    *b = *m, b->mech.lift.closed_length = 0;
    expect_bad_model(b, "closed_length");
    *b = *m, b->mech.lift.closed_length += 0.01;
    b->mech.lift.initial_extension = X1, b->mech.joints[0].pos[0] += 0;
    expect_bad_model(b, "pins give extension");
    *b = *m, b->hyd.lift.stop_stiffness = 0;
    expect_bad_model(b, "end stop");
    o.stops = 0;
    bhl_mech *ok = bhl_mech_create(b, X1, X2, 0, H, &o, NULL, 0); /* no stops: fine */
    CHECK(ok != NULL);
    bhl_mech_destroy(ok);
    *b = *m, b->hyd.bucket.v_threshold = 0;
    expect_bad_model(b, "friction");
    *b = *m, b->mech.payload_inertia[2] = 0;
    expect_bad_model(b, "payload inertia");
    /* NULL message buffer: still no crash */
    CHECK(bhl_mech_create(NULL, 0, 0, 0, H, NULL, NULL, 0) == NULL);
    bhl_mech_destroy(NULL);
    free(b);
    free(m);
}

static void test_bad_steps(void)
{
    bhl_model *m = calloc(1, sizeof *m);
    CHECK(ml_model(m, X1, X2) == 0);
    char err[BHL_ERRLEN];
    bhl_mech_opts o = bhl_mech_default_opts();
    o.stops = 0;
    bhl_mech *mc = bhl_mech_create(m, X1, X2, 0, H, &o, err, sizeof err);
    CHECK(mc != NULL);
    if (!mc) return free(m);
    int ns = bhl_mech_state_size(mc);
    double *s0 = calloc((size_t)ns, sizeof *s0), *s1 = calloc((size_t)ns, sizeof *s1);
    bhl_mech_input in = {.f_lift = NAN};
    bhl_mech_get_state(mc, s0);
    CHECK(bhl_mech_step(mc, &in) == BHL_EINVAL);
    in.f_lift = 0, in.p_bucket[1] = INFINITY;
    CHECK(bhl_mech_step(mc, &in) == BHL_EINVAL);
    bhl_mech_get_state(mc, s1);
    CHECK(memcmp(s0, s1, sizeof *s0 * (size_t)ns) == 0);
    /* absurd forces are refused; the largest accepted ones for a long time: the state
     * either stays finite or the step reports it, rolled back, and never a crash */
    in = (bhl_mech_input){.f_lift = 1e300};
    CHECK(bhl_mech_step(mc, &in) == BHL_EINVAL);
    in = (bhl_mech_input){.f_lift = 1e12, .f_bucket = -1e12};
    int rc = BHL_OK, n = 0;
    for (; n < 20000 && rc == BHL_OK; n++) {
        bhl_mech_get_state(mc, s0);
        rc = bhl_mech_step(mc, &in);
    }
    fprintf(stderr, "1e12 N forces: %d steps, last returned %d (%s), lift at %.3g m\n", n, rc,
            bhl_strerror(rc), bhl_mech_out(mc)->x_lift);
    CHECK(rc == BHL_OK || rc == BHL_ENONFINITE);
    if (rc == BHL_ENONFINITE) {
        bhl_mech_get_state(mc, s1);
        CHECK(memcmp(s0, s1, sizeof *s0 * (size_t)ns) == 0);
    }
    free(s0);
    free(s1);
    bhl_mech_destroy(mc);
    free(m);
}

/* ODE's global init is reference counted: objects created and destroyed in any order */
static void test_lifetimes(void)
{
    bhl_model *m = calloc(1, sizeof *m);
    CHECK(ml_model(m, X1, X2) == 0);
    double f[2];
    ml_virtual_work(m, X1, X2, 0, f);
    bhl_mech_input in = {.f_lift = f[0], .f_bucket = f[1]};
    for (int round = 0; round < 3; round++) {
        bhl_mech *a = bhl_mech_create(m, X1, X2, 0, H, NULL, NULL, 0);
        bhl_mech *b = bhl_mech_create(m, X1, X2, 0, H, NULL, NULL, 0);
        CHECK(a && b);
        if (!a || !b) break;
        CHECK(bhl_mech_step(a, &in) == BHL_OK);
        bhl_mech_destroy(a);
        CHECK(bhl_mech_step(b, &in) == BHL_OK);
        CHECK(fabs(bhl_mech_out(b)->x_lift - X1) < 1e-6);
        bhl_mech_destroy(b);
    }
    free(m);
}

int main(void)
{
    test_checkpoint(1);
    test_checkpoint(8);
    test_no_alloc(1);
    test_no_alloc(8);
    test_bad_input();
    test_bad_steps();
    test_lifetimes();
    return CHECK_DONE();
}
