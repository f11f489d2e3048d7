/* massprops.h: mass, centre of gravity and inertia tensor of a closed triangle mesh of uniform
 * density (divergence theorem over the surface; Eberly, "Polyhedral Mass Properties").  Used by
 * the mesh generator and by the tests that recompute the machine description's values. */
#ifndef BHL_PHYSICS_MASSPROPS_H
#define BHL_PHYSICS_MASSPROPS_H

typedef struct bhl_massprops {
    double volume;     /* m^3 (negative: the triangles wind inwards) */
    double mass;       /* kg */
    double cog[3];     /* m, in the mesh frame */
    double inertia[6]; /* about the COG, mesh axes: Ixx Iyy Izz Ixy Ixz Iyz (tensor elements,
                        * Ixy = -integral x y dm), kg m^2 */
} bhl_massprops;

/* mass properties of n_tris triangles (9 coordinates each, counter-clockwise seen from outside)
 * at a density (kg/m^3); 0, or -1 when the volume is not positive */
int bhl_massprops_tris_f(const float *xyz, int n_tris, double density, bhl_massprops *out);
int bhl_massprops_tris_d(const double *xyz, int n_tris, double density, bhl_massprops *out);

#endif
