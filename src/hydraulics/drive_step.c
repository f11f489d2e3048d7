/* drive_step.c: the drivetrain's exchange step around the circuit's advance (issue 12): the
 * turbine speed the wheels impose goes to the circuit before it; after it, the turbine's torque
 * through the gears to the axles, the brakes' capacities and the 4WD wind-up.  Apart from
 * drivetrain.c's laws, which the circuit itself uses. */
#include "bhl/hydraulics.h"

/* the controls as the gearbox takes them: an unknown direction or gear is neutral */
static int engaged(const bhl_drivetrain *d, const bhl_drive_control *u)
{
    return d->present && (u->direction == 1 || u->direction == -1) && u->gear >= 1 &&
           u->gear <= d->n_gears;
}

int bhl_drive_begin(const bhl_drivetrain *d, bhl_circuit *c, const bhl_drive_control *u,
                    double w_front, double w_rear)
{
    /* the turbine speed the wheels impose now, held over the step (the wheels' speeds are the
     * mechanics' at the step's start, as the cylinders' are) */
    if (!engaged(d, u)) return bhl_circuit_set_drive(c, 0, 0.0, 0.0);
    double wt = bhl_drive_turbine_speed(d, u->direction, u->gear, w_front, w_rear);
    return bhl_circuit_set_drive(c, 1, wt, wt);
}

void bhl_drive_end(const bhl_drivetrain *d, const bhl_circuit *c, bhl_drive_state *st,
                   const bhl_drive_control *u, double w_front, double w_rear, double h,
                   bhl_drive_output *out)
{
    const bhl_circuit_output *o = bhl_circuit_out(c);
    int on = engaged(d, u);
    out->engaged = on;
    out->turbine_speed = o->turbine_speed;
    out->turbine_torque = o->turbine_torque;
    out->impeller_torque = o->impeller_torque;
    /* the front drive line's torque at the twist reached, then the twist over the step */
    double tw = bhl_drive_windup_torque(d, st->windup, w_front, w_rear);
    bhl_drive_axle_torques(d, on ? u->direction : 0, on ? u->gear : 0, o->turbine_torque,
                           o->turbine_speed, tw, w_front, out->axle_torque);
    st->windup += h * bhl_drive_windup_rate(d, w_front, w_rear);
    bhl_drive_brake_capacity(d, u->brake_pedal, u->parking_brake, out->brake_capacity);
}
