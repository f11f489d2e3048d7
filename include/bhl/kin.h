/* kin.h: kinematics and statics of the planar linkage, independent of ODE.
 *
 * Poses are body COG positions and angles in the thesis frame (origin at the chassis-front
 * arm pin, x forward, y up).  The position solver is a Newton iteration on the joint
 * constraints of the machine description plus the two cylinder lengths, so it works for any
 * topology the description defines.  The statics are a free-body solution: every body's force
 * and moment balance, solved for every pin reaction and both cylinder forces.
 */
#ifndef BHL_KIN_H
#define BHL_KIN_H

#include "bhl/bhl.h"
#include "bhl/model.h"

#include <stddef.h>

typedef struct bhl_pose {
    double x, y;  /* COG, m */
    double angle; /* body frame x axis to world x, rad */
} bhl_pose;

/* the poses at the machine description's initial position */
void bhl_kin_initial(const bhl_model *m, bhl_pose *poses);

/* positions of every body for the given cylinder extensions (m); `guess` may be NULL (the
 * initial position).  BHL_OK, or BHL_EINVAL with the reason in err (non-finite, out of reach,
 * at a toggle) */
int bhl_kin_solve(const bhl_model *m, double lift_ext, double bucket_ext, const bhl_pose *guess,
                  bhl_pose *out, char *err, size_t errlen);

/* world position of joint j's pin on body b (b = joint.body[0] or [1]) at these poses */
void bhl_kin_pin(const bhl_model *m, const bhl_pose *poses, int joint, int side, double p[2]);

/* cylinder extension (m) at these poses: 0 = lift, 1 = bucket */
double bhl_kin_extension(const bhl_model *m, const bhl_pose *poses, int cyl);

/* largest joint-constraint residual at these poses (loop closure), m or rad */
double bhl_kin_residual(const bhl_model *m, const bhl_pose *poses);

/* degrees of freedom of the linkage (3 n_bodies - rank of the joint constraint Jacobian) */
int bhl_kin_dof(const bhl_model *m);

/* bucket COG with a payload spread in it (payload_kg >= 0), m */
void bhl_kin_bucket_cog(const bhl_model *m, const bhl_pose *poses, double payload_kg,
                        double cog[2]);

/* static equilibrium under gravity (and payload), at these poses */
typedef struct bhl_statics {
    double f_lift, f_bucket;       /* cylinder forces, + pushes the rod out, N */
    double pin[BHL_MAX_JOINTS][2]; /* reaction on joint.body[0] from joint.body[1], N */
    double slider_moment[2];       /* moment carried by each prismatic joint, N m */
    double extra_load;             /* design case: vertical load at the bucket COG, N (+ down) */
} bhl_statics;

/* holding case: gravity and payload; unknowns are the pin reactions and both cylinder forces.
 * BHL_OK, or BHL_EINVAL with the reason in err (a linkage without 2 DOF, a singular position) */
int bhl_kin_statics(const bhl_model *m, const bhl_pose *poses, double payload_kg, bhl_statics *s,
                    char *err, size_t errlen);

/* design case (thesis eq. 5.1-5.3): the lift cylinder force is fixed at f_lift (system
 * pressure x head area); the unknown vertical load at the bucket COG that it holds is solved
 * for together with every pin reaction and the bucket cylinder force (BHL_OK or BHL_EINVAL, as
 * bhl_kin_statics) */
int bhl_kin_statics_design(const bhl_model *m, const bhl_pose *poses, double payload_kg,
                           double f_lift, bhl_statics *s, char *err, size_t errlen);

#endif
