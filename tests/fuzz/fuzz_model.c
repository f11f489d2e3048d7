/* fuzz_model: the machine description loader (bhl_model_load_mem: JSON reader, hydraulics,
 * mechanism with its DOF check, render and operator blocks).  It only loads, never simulates.
 * Properties: a refusal is one line naming the file; an accepted model is self-consistent
 * (counts within limits, joints and cylinders naming bodies and joints that exist). */
#include "fuzz.h"

#include <math.h>
#include <string.h>

#define NAME "fuzz/machine.json"

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    return 0;
}

static void check_model(const bhl_model *m)
{
    const bhl_mechanism *me = &m->mech;
    FUZZ_CHECK(strcmp(m->path, NAME) == 0 && strlen(m->sha256) == 64);
    FUZZ_CHECK(me->n_bodies >= 1 && me->n_bodies <= BHL_MAX_BODIES);
    FUZZ_CHECK(me->n_joints >= 1 && me->n_joints <= BHL_MAX_JOINTS);
    FUZZ_CHECK(me->n_context >= 0 && me->n_context <= BHL_MAX_STATIC);
    for (int j = 0; j < me->n_joints; j++)
        for (int s = 0; s < 2; s++)
            FUZZ_CHECK(me->joints[j].body[s] >= -1 && me->joints[j].body[s] < me->n_bodies);
    const bhl_actuator *a[2] = {&me->lift, &me->bucket};
    for (int k = 0; k < 2; k++) {
        FUZZ_CHECK(a[k]->bore_body >= 0 && a[k]->bore_body < me->n_bodies);
        FUZZ_CHECK(a[k]->rod_body >= 0 && a[k]->rod_body < me->n_bodies);
        FUZZ_CHECK(a[k]->base_joint >= 0 && a[k]->base_joint < me->n_joints);
        FUZZ_CHECK(a[k]->rod_joint >= 0 && a[k]->rod_joint < me->n_joints);
        FUZZ_CHECK(a[k]->slider_joint >= 0 && a[k]->slider_joint < me->n_joints);
        FUZZ_CHECK(isfinite(a[k]->closed_length) && a[k]->closed_length > 0);
    }
    FUZZ_CHECK(me->bucket_body >= 0 && me->arm_body >= 0);
    for (int b = 0; b < me->n_bodies; b++) FUZZ_CHECK(me->bodies[b].mass > 0);
    FUZZ_CHECK(m->hyd.engine.n_curve >= 1 && m->hyd.engine.n_curve <= BHL_MAX_CURVE);
    if (m->render.present) {
        FUZZ_CHECK(m->render.n_materials >= 1 && m->render.n_materials <= BHL_MAX_MATERIALS);
        FUZZ_CHECK(m->render.n_parts >= 0 && m->render.n_parts <= BHL_MAX_PARTS);
        FUZZ_CHECK(m->render.default_material >= 0 &&
                   m->render.default_material < m->render.n_materials);
        for (int i = 0; i < m->render.n_parts; i++)
            FUZZ_CHECK(m->render.part_material[i] >= 0 &&
                       m->render.part_material[i] < m->render.n_materials);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char err[1024];
    bhl_model *m = bhl_model_load_mem(NAME, data, size, err, sizeof err);
    if (m) {
        FUZZ_CHECK(err[0] == '\0');
        check_model(m);
    } else {
        fuzz_check_message(err, NAME);
    }
    bhl_model_free(m);
    return 0;
}
