/* cmd_check.c: bhlsim check MACHINE */
#include "app/app.h"
#include "app/opts.h"

#include "bhl/hydraulics.h"
#include "bhl/kin.h"
#include "bhl/model.h"

#include <math.h>
#include <stdio.h>

static const char ABOUT[] =
    "Validates a machine description and prints what follows from it: provenance counts,\n"
    "mass properties of every body, degrees of freedom, the static cylinder forces and pin\n"
    "loads at the initial position, and the design loads (thesis eq. 5.1-5.3: the lift\n"
    "cylinder fully extended at system pressure); with a drivetrain, the converter's stall\n"
    "point and per gear the axle torque at stall and the axle speed at rated engine speed.\n";

static const char NOTES[] = "exit codes: 0 valid, 2 invalid (one line: FILE: key.path: reason)\n";

static void print_pins(const bhl_model *m, const bhl_statics *s)
{
    printf("  %-22s %10s %10s %10s\n", "pin (on bodies[0])", "Fx kN", "Fy kN", "|F| kN");
    for (int j = 0; j < m->mech.n_joints; j++) {
        const bhl_joint *jt = &m->mech.joints[j];
        if (jt->type != BHL_REVOLUTE) continue;
        printf("  %-22s %10.3f %10.3f %10.3f\n", jt->name, s->pin[j][0] / 1e3, s->pin[j][1] / 1e3,
               hypot(s->pin[j][0], s->pin[j][1]) / 1e3);
    }
}

/* the drivetrain's figures that need no chassis: the converter's stall (turbine held, full
 * throttle, pump unloaded); per gear the torque on the driven axle at stall and its speed with
 * the engine at the curve's rated point (the last before the governor's run-out) without slip;
 * rimpull = torque / rolling radius, travel speed = axle speed x rolling radius */
static void print_drivetrain(const bhl_model *m)
{
    const bhl_drivetrain *d = &m->drive;
    double w_stall, t_stall;
    if (!d->present || bhl_drive_stall_point(m, &w_stall, &t_stall) != BHL_OK) return;
    const bhl_engine *e = &m->hyd.engine;
    double w_rated = e->curve_speed[e->n_curve - 2];
    int a = d->axle[BHL_AXLE_REAR].driven ? BHL_AXLE_REAR : BHL_AXLE_FRONT;
    double tr0 = bhl_converter_torque_ratio(&d->conv, 0.0);
    printf("\ndrivetrain: converter stall at %.0f rpm, impeller %.1f N m, turbine %.1f N m "
           "(TR %.2f); %s axle driven%s\n",
           w_stall * 30 / M_PI, t_stall, tr0 * t_stall, tr0, a == BHL_AXLE_REAR ? "rear" : "front",
           d->axle[0].driven && d->axle[1].driven ? " (and the front: 4WD)" : "");
    printf("  %-6s %8s %24s %22s\n", "gear", "ratio", "axle torque at stall", "axle speed at");
    printf("  %-6s %8s %24s %18.0f rpm\n", "", "", "kN m", w_rated * 30 / M_PI);
    for (int dir = 1; dir >= -1; dir -= 2)
        for (int g = 1; g <= d->n_gears; g++) {
            double r = bhl_drive_ratio(d, dir, g, a);
            double eta = d->gear_efficiency * d->axle[a].efficiency;
            printf("  %c%-5d %8.2f %24.2f %18.1f rpm\n", dir > 0 ? 'F' : 'R', g, fabs(r),
                   tr0 * t_stall * fabs(r) * eta / 1e3, w_rated / fabs(r) * 30 / M_PI);
        }
}

int cmd_check(int argc, char **argv)
{
    const char *path = NULL;
    const app_cli cli = {.verb = "check",
                         .args = "MACHINE",
                         .noun = "machine",
                         .arg = &path,
                         .arg_required = 1,
                         .about = ABOUT,
                         .notes = NOTES};
    int code;
    if (!app_parse(&cli, argc, argv, &code)) return code;
    char err[1024];
    bhl_model *m = bhl_model_load(path, err, sizeof err);
    if (!m) {
        fprintf(stderr, "%s\n", err);
        return APP_USAGE;
    }
    if (app_interrupted("check")) {
        bhl_model_free(m);
        return APP_INTR;
    }
    printf("%s: valid (%s)\n", path, m->name);
    printf("  sha256 %s\n", m->sha256);
    printf("  parameters: %d stated in the thesis [T], %d derived [D], %d estimated [E]\n",
           m->n_tagged[0], m->n_tagged[1], m->n_tagged[2]);
    const bhl_mechanism *me = &m->mech;
    double total = 0;
    printf("\nbodies (mass of both members for mirrored pairs):\n");
    printf("  %-14s %9s %10s %10s %8s %10s\n", "body", "mass kg", "cog x mm", "cog y mm", "deg",
           "Izz kg m2");
    for (int i = 0; i < me->n_bodies; i++) {
        const bhl_body *b = &me->bodies[i];
        printf("  %-14s %9.2f %10.1f %10.1f %8.2f %10.3f%s\n", b->name, b->mass, b->cog[0] * 1e3,
               b->cog[1] * 1e3, b->angle * 180 / M_PI, b->inertia[2],
               b->mirrored ? "  (pair)" : "");
        total += b->mass;
    }
    printf("  %-14s %9.2f\n", "total", total);
    printf("\ndegrees of freedom: %d\n", bhl_kin_dof(m));
    bhl_pose poses[BHL_MAX_BODIES];
    bhl_kin_initial(m, poses);
    bhl_statics s;
    int rc = APP_OK;
    if (bhl_kin_statics(m, poses, 0.0, &s, err, sizeof err) == 0) {
        printf("\nstatic equilibrium at the initial position (empty bucket):\n");
        printf("  lift cylinder %.3f kN (head %.2f bar), bucket cylinder %.3f kN\n", s.f_lift / 1e3,
               s.f_lift / m->hyd.lift.area_head / 1e5, s.f_bucket / 1e3);
        print_pins(m, &s);
    } else {
        fprintf(stderr, "%s: statics: %s\n", path, err);
        rc = APP_USAGE;
    }
    bhl_relief_point rp;
    if (rc == APP_OK && bhl_relief_operating_point(m, &rp) == 0 &&
        bhl_kin_solve(m, m->hyd.lift.stroke, me->bucket.initial_extension, NULL, poses, err,
                      sizeof err) == 0 &&
        bhl_kin_statics_design(m, poses, 0.0, me->design_pressure * m->hyd.lift.area_head, &s, err,
                               sizeof err) == 0) {
        printf("\nrelief operating point: %.2f bar at the valve, %.2f bar at the pump, %.0f rpm, "
               "%.1f N m, %.1f l/min\n",
               rp.p_inlet / 1e5, rp.p_pump / 1e5, rp.speed * 30 / M_PI, rp.torque, rp.flow * 60000);
        printf("design case (eq. 5.1-5.3): lift cylinder fully extended at %.1f bar = %.1f kN, "
               "holding %.1f kN at the bucket\n",
               me->design_pressure / 1e5, me->design_pressure * m->hyd.lift.area_head / 1e3,
               s.extra_load / 1e3);
        print_pins(m, &s);
    }
    if (rc == APP_OK) print_drivetrain(m);
    bhl_model_free(m);
    return rc;
}
