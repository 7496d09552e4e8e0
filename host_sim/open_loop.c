/* host_sim/open_loop.c - see open_loop.h. */
#include <math.h>
#include "host_sim/open_loop.h"

double open_loop_step_s(const airframe_t *af, const open_loop_cfg_t *cfg, long *steps_per_row)
{
    /* RK4 needs steps well below the fastest motor time constant (at full
     * speed): a stiff small motor would otherwise be integrated wrongly */
    double dt = cfg->dt_s;
    model_params_d mp;
    if (model_params_from_airframe_d(&mp, af) == 0) {
        double tau = rotor_time_constant_s_d(&mp, rotor_speed_steady_rad_s_d(&mp, 1.0, mp.vcc_v));
        if (dt > tau / OPEN_LOOP_STEPS_PER_TAU) dt = tau / OPEN_LOOP_STEPS_PER_TAU;
    }
    /* whole steps per logged row, so rows land exactly on t = k / rate */
    long n = (long)ceil(1.0 / (cfg->rate_hz * dt) - 1e-9);
    if (n < 1) n = 1;
    *steps_per_row = n;
    return 1.0 / (cfg->rate_hz * (double)n);
}

int open_loop_run(const airframe_t *af, const open_loop_cfg_t *cfg, plant_t *p, flight_log_t *log)
{
    if (!(cfg->rate_hz > 0) || !(cfg->dt_s > 0) || !(cfg->duration_s > 0)) return -1;
    long steps_per_row;
    double dt = open_loop_step_s(af, cfg, &steps_per_row);
    long rows = (long)floor(cfg->duration_s * cfg->rate_hz + 1e-9);
    if (plant_init(p, af, &cfg->extras)) return -1;
    plant_set_duty(p, cfg->duty);
    flight_log_add_state_cols(log, af->n_rotors);
    double row_s = 1.0 / cfg->rate_hz;
    for (long r = 0; r <= rows; r++) {
        if (r > 0) {
            /* A tumbling vehicle (equal duties on an asymmetric frame) can spin
             * at hundreds of rad/s: keep the attitude advance per step below
             * OPEN_LOOP_MAX_ANGLE_STEP_RAD so RK4 stays accurate there too. */
            double w = vec3_norm_d(p->x.w_b_rad_s);
            long n = steps_per_row;
            if (w * dt > OPEN_LOOP_MAX_ANGLE_STEP_RAD)
                n = (long)ceil(w * row_s / OPEN_LOOP_MAX_ANGLE_STEP_RAD);
            double h = row_s / (double)n;
            for (long k = 0; k < n; k++) plant_step(p, h);
        }
        p->t_s = (double)r / cfg->rate_hz; /* no drift of the clock over long runs */
        double *row = flight_log_new_row(log);
        if (!row) return -1;
        flight_log_put_state(log, row, p);
    }
    return 0;
}
