/* host_sim/plant.h - the simulated vehicle: the seed's model (model/, double)
 * plus the extras the onboard model leaves out, each switchable.
 *
 * The plant never re-types the seed's equations: it computes the rail voltage
 * and an extra body wrench from its extras and hands them to model_deriv_d.
 * Extras (DESIGN.md section 3), all off by default:
 *   battery  pack sag: Vcc = V_oc - R_int I_bat, solved exactly each evaluation
 *   esc      ESC update rate (zero-order hold) and duty resolution
 *   gyro     rotor gyroscopic torque +omega x sum(J phi_i k*_i)
 *   drag     linear body drag and linear rotor (in-plane) drag */
#ifndef HOST_SIM_PLANT_H
#define HOST_SIM_PLANT_H

#include "model/model.h"

typedef struct {
    int battery;
    int esc;
    int gyro;
    int drag;
} plant_extras_t;

typedef struct {
    airframe_t af;
    model_params_d mp;
    plant_extras_t ex;
    model_state_d x;
    double t_s;
    double duty_cmd[AR_MAX_ROTORS];   /* last command from the controller */
    double duty_esc[AR_MAX_ROTORS];   /* what the ESC applies now */
    double motor_health[AR_MAX_ROTORS]; /* 1 healthy, 0 a dead motor (duty forced to 0) */
    double esc_next_update_s;
    double v_oc_v;                    /* battery open-circuit voltage */
    double vcc_v;                     /* rail voltage at the last evaluation */
    double i_bat_a;                   /* battery current at the last evaluation */
    double energy_j;                  /* battery energy drawn so far */
    double f_ext_w_n[3];              /* external force in the world frame (gusts) */
    double tau_ext_b_nm[3];           /* external body torque */
} plant_t;

/* Parse "battery,esc,gyro,drag", "all" or "none" into *ex; -1 on an unknown word. */
int plant_extras_parse(const char *list, plant_extras_t *ex);

/* Set up at rest at the origin, level, rotors stopped. -1 if the airframe's
 * inertia is singular (the parser already refuses that). */
int plant_init(plant_t *p, const airframe_t *af, const plant_extras_t *ex);

/* Command duties (clamped to [0, 1]; NaN -> 0). */
void plant_set_duty(plant_t *p, const double *duty);

/* Advance by dt_s with one RK4 step (commands held over the step). */
void plant_step(plant_t *p, double dt_s);

/* The extra body wrench the switched-on extras add at state x (drag,
 * rotor gyroscopic torque, the external force and torque), body frame:
 * what each RK4 stage hands to model_deriv_d besides the seed's model. */
void plant_extra_wrench(const plant_t *p, const model_state_d *x, double f_b_n[3], double tau_b_nm[3]);

/* Rail voltage and battery current for a state and applied duties. */
void plant_battery(const plant_t *p, const model_state_d *x, const double *duty, double *vcc_v,
                   double *i_bat_a);

#endif
