/* test_peer: the MJCF generator of tools/bench_peer compares the same physics (ctest -L peer).
 *
 *   test_peer MACHINE OUTDIR
 *
 * - the spanning tree: every body, 10 tree joints, the 4 loop-closing revolutes;
 * - MuJoCo compiles the generated model with as many moving bodies as ours (the payload fused
 *   into the bucket), the same total mass, 10 degrees of freedom and 4 connect constraints;
 * - a static hold: with the holding cylinder forces of our free-body statics (bhl_kin_statics,
 *   no ODE) the MuJoCo model stays put for 1 s, empty and with 1000 kg, and its pin loads are
 *   our statics' pin loads; 2 % less lift force does move it (the hold is not trivial);
 * - the same settled loads read both ways (cfrc_int for tree joints, efc_force for connects)
 *   balance: the chassis pins carry the total weight.
 */
#include "peer_mjcf.h"
#include "peer_mujoco.h"

#include "bhl/bhl.h"
#include "bhl/kin.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static int failures;

#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            failures++;                                                                            \
            printf("FAIL %s:%d: ", __FILE__, __LINE__);                                            \
            printf(__VA_ARGS__);                                                                   \
            printf("\n");                                                                          \
        }                                                                                          \
    } while (0)

typedef struct hold {
    double drift;   /* largest displacement of the extensions and the bucket COG over 1 s, m */
    double pin_err; /* largest |F_mj - F_statics| over the revolutes / the largest static load */
    double chassis_err; /* |sum of chassis pin loads + total weight| / total weight */
} hold;

static int run_hold(const bhl_model *m, const peer_tree *t, const char *xml, double payload,
                    double lift_scale, hold *r)
{
    char err[BHL_ERRLEN];
    bhl_pose p0[BHL_MAX_BODIES];
    bhl_statics st;
    const bhl_mechanism *me = &m->mech;
    if (bhl_kin_solve(m, me->lift.initial_extension, me->bucket.initial_extension, NULL, p0, err,
                      sizeof err) ||
        bhl_kin_statics(m, p0, payload, &st, err, sizeof err)) {
        printf("FAIL statics: %s\n", err);
        return -1;
    }
    peer_mj *p = peer_mj_open(xml, m, t, err, sizeof err);
    if (!p) {
        printf("FAIL %s\n", err);
        return -1;
    }
    peer_mj_set_poses(p, p0);
    double cog0[2];
    bhl_kin_bucket_cog(m, p0, payload, cog0);
    peer_mj_out o;
    memset(r, 0, sizeof *r);
    for (int k = 0; k < 1000; k++) {
        peer_mj_step(p, lift_scale * st.f_lift, st.f_bucket, 1, &o);
        double d = fmax(fabs(o.x_lift - me->lift.initial_extension),
                        fabs(o.x_bucket - me->bucket.initial_extension));
        d = fmax(d, hypot(o.bucket_cog[0] - cog0[0], o.bucket_cog[1] - cog0[1]));
        if (d > r->drift) r->drift = d;
    }
    double fmax_ = 0, emax = 0, sum[2] = {0, 0}, w = 0;
    for (int j = 0; j < me->n_joints; j++) {
        if (me->joints[j].type != BHL_REVOLUTE) continue;
        fmax_ = fmax(fmax_, hypot(st.pin[j][0], st.pin[j][1]));
        emax = fmax(emax, hypot(o.pin[j][0] - st.pin[j][0], o.pin[j][1] - st.pin[j][1]));
        if (me->joints[j].body[0] < 0) sum[0] += o.pin[j][0], sum[1] += o.pin[j][1];
    }
    for (int b = 0; b < me->n_bodies; b++) w += me->bodies[b].mass;
    w = (w + payload) * me->gravity;
    r->pin_err = emax / fmax_;
    r->chassis_err = hypot(sum[0], sum[1] + w) / w;
    peer_mj_close(p);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: test_peer MACHINE OUTDIR\n");
        return 2;
    }
    if (mkdir(argv[2], 0777) && errno != EEXIST) {
        fprintf(stderr, "test_peer: %s: %s\n", argv[2], strerror(errno));
        return 2;
    }
    char err[BHL_ERRLEN];
    bhl_model *m = bhl_model_load(argv[1], err, sizeof err);
    if (!m) {
        fprintf(stderr, "%s\n", err);
        return 2;
    }
    const bhl_mechanism *me = &m->mech;
    peer_tree t;
    CHECK(peer_tree_build(m, &t, err, sizeof err) == 0, "tree: %s", err);
    int n_rev = 0;
    for (int j = 0; j < me->n_joints; j++) n_rev += me->joints[j].type == BHL_REVOLUTE;
    CHECK(me->n_bodies == 10 && n_rev == 12, "the HMK 102B has 10 bodies, 12 revolutes");
    /* tree joints + loops = every joint; each slider a tree joint */
    CHECK(t.n_loops == me->n_joints - me->n_bodies, "%d loops for %d joints and %d bodies",
          t.n_loops, me->n_joints, me->n_bodies);
    for (int l = 0; l < t.n_loops; l++)
        CHECK(me->joints[t.loop[l]].type == BHL_REVOLUTE, "loop joint %s is not a revolute",
              me->joints[t.loop[l]].name);

    peer_mj_settings s = peer_mj_default_settings();
    s.name = "stiff";
    s.solref[0] = 2e-3;
    s.solimp[0] = s.solimp[1] = 0.9999;
    const double payloads[2] = {0, 1000};
    for (int pi = 0; pi < 2; pi++) {
        double payload = payloads[pi];
        char xml[1100];
        snprintf(xml, sizeof xml, "%s/hmk102b_%gkg.xml", argv[2], payload);
        peer_mjcf_opts o;
        memset(&o, 0, sizeof o);
        o.h = 1e-3;
        o.payload = payload;
        o.mj = s;
        if (peer_mjcf_write(m, &t, &o, xml, err, sizeof err)) {
            printf("FAIL %s\n", err);
            failures++;
            continue;
        }
        peer_mj *p = peer_mj_open(xml, m, &t, err, sizeof err);
        if (!p) {
            printf("FAIL %s\n", err);
            failures++;
            continue;
        }
        double mass = payload;
        for (int b = 0; b < me->n_bodies; b++) mass += me->bodies[b].mass;
        int nv, neq;
        peer_mj_sizes(p, &nv, &neq, NULL);
        printf("payload %g kg: MuJoCo %s: %d bodies, %.6f kg (ours %.6f), nv %d, %d equalities\n",
               payload, peer_mj_version(), peer_mj_nbody(p), peer_mj_mass(p), mass, nv, neq);
        CHECK(peer_mj_nbody(p) == me->n_bodies, "%d MuJoCo bodies, %d of ours", peer_mj_nbody(p),
              me->n_bodies);
        CHECK(fabs(peer_mj_mass(p) - mass) < 1e-9 * mass, "mass %.9f, ours %.9f", peer_mj_mass(p),
              mass);
        CHECK(nv == me->n_bodies && neq == t.n_loops, "nv %d, %d equalities", nv, neq);
        peer_mj_close(p);

        hold h, moved;
        if (run_hold(m, &t, xml, payload, 1.0, &h) || run_hold(m, &t, xml, payload, 0.98, &moved)) {
            failures++;
            continue;
        }
        printf("  static hold 1 s: drift %.3g m; pins vs bhl_kin_statics %.3g of the largest; "
               "chassis pins vs weight %.3g; with 2 %% less lift force it moves %.3g m\n",
               h.drift, h.pin_err, h.chassis_err, moved.drift);
        CHECK(h.drift < 1e-5, "the model drifts %.3g m under the holding forces", h.drift);
        CHECK(h.pin_err < 1e-4, "pin loads %.3g off our statics", h.pin_err);
        CHECK(h.chassis_err < 1e-6, "chassis pins carry the weight to %.3g", h.chassis_err);
        CHECK(moved.drift > 1e-3, "2 %% less lift force moved it only %.3g m", moved.drift);
    }
    bhl_model_free(m);
    printf("%s\n", failures ? "test_peer: FAILED" : "test_peer: all checks passed");
    return failures ? 1 : 0;
}
