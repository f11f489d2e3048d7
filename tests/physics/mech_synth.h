/* mech_synth.h: synthetic linkages for the mechanism tests, with their own closed-form
 * kinematics and statics (independent of ODE and of src/physics/kin.c).
 *
 * "mini loader": chassis - boom - bucket, a lift cylinder (chassis -> boom) and a bucket
 * cylinder (boom -> bucket), 6 bodies, 6 revolutes + 2 prismatics, 2 degrees of freedom.
 * Positions follow from the two cylinder lengths by the law of cosines.
 */
#ifndef BHL_TESTS_MECH_SYNTH_H
#define BHL_TESTS_MECH_SYNTH_H

#include "bhl/kin.h"
#include "bhl/model.h"

/* body indices of the mini loader */
enum { ML_BOOM, ML_LBORE, ML_LROD, ML_BUCKET, ML_BBORE, ML_BROD, ML_NB };
/* joint indices */
enum {
    ML_J_CHASSIS_BOOM, /* (chassis, boom) */
    ML_J_LBASE,        /* (lift bore, chassis) */
    ML_J_LEYE,         /* (boom, lift rod) */
    ML_J_LSLIDE,       /* (lift bore, lift rod) prismatic */
    ML_J_BOOM_BUCKET,  /* (boom, bucket) */
    ML_J_BBASE,        /* (boom, bucket bore) */
    ML_J_BEYE,         /* (bucket rod, bucket) */
    ML_J_BSLIDE,       /* (bucket rod, bucket bore) prismatic */
    ML_NJ
};

/* fill a hydraulic cylinder with plausible parameters (stroke m) */
void synth_cylinder(bhl_cylinder *c, double stroke);

/* the mini loader's poses at cylinder extensions x1 (lift), x2 (bucket); 0 or -1 */
int ml_poses(double x1, double x2, bhl_pose p[ML_NB]);

/* a model of the mini loader whose initial position is at extensions x1, x2 */
int ml_model(bhl_model *m, double x1, double x2);

/* world position of joint j's pin (at these poses) as carried by side 0 or 1 */
void ml_pin(const bhl_model *m, const bhl_pose *p, int j, int side, double w[2]);

/* potential energy (J) of the linkage with payload at extensions x1, x2 */
double ml_potential(const bhl_model *m, double x1, double x2, double payload);

/* cylinder forces holding the linkage, + pushing the rod out (virtual work: F_k dL_k = dV, so
 * F_k = dV/dL_k = sum m_i g dy_i/dL_k; central differences) */
void ml_virtual_work(const bhl_model *m, double x1, double x2, double payload, double f[2]);

/* free-body statics at extensions x1, x2: pin loads (on body[0] from body[1]; prismatic:
 * transverse force) and cylinder forces; 0 or -1 (singular) */
int ml_statics(const bhl_model *m, double x1, double x2, double payload,
               double pin[BHL_MAX_JOINTS][2], double fcyl[2]);

/* a model of one or two compound pendulums on chassis revolutes (no cylinders): body 0
 * joined as (body, chassis), body 1 as (chassis, body) */
void pendulum_model(bhl_model *m, double mass, double izz, double d, double angle0);

#endif
