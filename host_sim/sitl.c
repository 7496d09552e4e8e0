/* host_sim/sitl.c - the lockstep runner (sitl.h). */
#include <math.h>
#include <string.h>
#include "host_sim/sitl.h"

void sitl_cfg_default(sitl_cfg_t *c)
{
    memset(c, 0, sizeof *c);
    c->dt_s = 0.001;
    c->substeps = 1;
    plant_extras_parse("all", &c->extras);
    sensors_cfg_default(&c->sensors, 1);
    c->seed = 1;
    c->ground = 1;
    rc_sim_cfg_default(&c->rc);
    loop_cfg_default(&c->loop);
}

int sitl_init(sitl_t *s, const airframe_t *af, const sitl_cfg_t *cfg)
{
    memset(s, 0, sizeof *s);
    s->cfg = *cfg;
    if (s->cfg.substeps < 1) s->cfg.substeps = 1;
    if (!(s->cfg.dt_s > 0)) s->cfg.dt_s = 0.001;
    s->af = *af;
    if (plant_init(&s->plant, af, &s->cfg.extras)) return -1;
    loop_init(&s->loop, af, (float)s->cfg.dt_s, &s->cfg.loop);
    sensors_init(&s->sens, &s->cfg.sensors, s->cfg.seed, &s->plant);
    fc_cmd_neutral(&s->in.cmd);
    s->on_ground = s->cfg.ground;
    return 0;
}

/* the floor: below z = 0 the vehicle is held at z = 0 and its sink stopped
 * at no more than SITL_FLOOR_STOP_G (landing gear, not a rigid wall: a 1 ms
 * stop would read tens of g on the accelerometer); once stopped it sits level
 * with its heading kept and no rates */
#define SITL_FLOOR_STOP_G 5.0

static int ground_clamp(plant_t *p, double h)
{
    model_state_d *x = &p->x;
    if (x->p_w_m[2] > 0.0) return 0;
    double v_w[3];
    quat_rotate_d(x->q_bw, x->v_b_m_s, v_w);
    x->p_w_m[2] = 0.0;
    if (v_w[2] < 0.0) {
        double dv = SITL_FLOOR_STOP_G * AR_GRAVITY_M_S2 * h, sink = -v_w[2];
        double keep = sink > dv ? (sink - dv) / sink : 0.0;
        for (int k = 0; k < 3; k++) v_w[k] *= keep; /* friction stops the slide with the sink */
        if (keep == 0.0) {
            memset(x->w_b_rad_s, 0, sizeof x->w_b_rad_s);
            double e[3];
            quat_to_euler_zyx_d(x->q_bw, e);
            x->q_bw[0] = cos(0.5 * e[2]);
            x->q_bw[1] = 0.0;
            x->q_bw[2] = 0.0;
            x->q_bw[3] = sin(0.5 * e[2]);
        }
        quat_rotate_inv_d(x->q_bw, v_w, x->v_b_m_s);
    }
    return 1;
}

/* the period's samples as the board's HAL gives them: IMU in the sensor frame,
 * eRPM, battery, position */
void sitl_loop_sample(const sitl_t *s, loop_sample_t *smp)
{
    const fc_input_t *in = &s->in;
    memset(smp, 0, sizeof *smp);
    smp->t_us = (uint32_t)(uint64_t)(s->t_s * 1e6 + 0.5);
    /* the simulated chip is mounted as the board config says (cfg.loop.rotation):
     * v_sensor = R^T v_body, exact (R is a signed permutation) */
    const uint8_t rot = s->cfg.loop.rotation;
    for (int j = 0; j < 3; j++) {
        float e[3] = {0.0f, 0.0f, 0.0f}, col[3];
        e[j] = 1.0f;
        loop_rotate(rot, e, col); /* column j of R */
        int i = col[0] != 0.0f ? 0 : (col[1] != 0.0f ? 1 : 2);
        smp->gyro_rad_s[j] = col[i] > 0.0f ? in->gyro_rad_s[i] : -in->gyro_rad_s[i];
        smp->accel_m_s2[j] = col[i] > 0.0f ? in->accel_m_s2[i] : -in->accel_m_s2[i];
    }
    smp->vbat_v = in->vbat_v;
    smp->ibat_a = in->ibat_a;
    smp->erpm_valid = in->rotor_speed_valid;
    /* eRPM = phi (poles / 2) 60 / (2 pi) */
    const double erpm_per_rad_s = 0.5 * s->loop.fc.motor_poles * 60.0 / (2.0 * 3.14159265358979323846);
    for (int i = 0; i < AR_MAX_ROTORS; i++)
        smp->erpm[i] = (in->rotor_speed_valid & (1u << i)) ? (float)(in->rotor_speed_rad_s[i] * erpm_per_rad_s) : 0.0f;
    smp->ext_pos_new = in->ext_pos_new;
    memcpy(smp->ext_pos_w_m, in->ext_pos_w_m, sizeof smp->ext_pos_w_m);
    smp->ext_vel_new = in->ext_vel_new;
    memcpy(smp->ext_vel_w_m_s, in->ext_vel_w_m_s, sizeof smp->ext_vel_w_m_s);
    smp->ext_yaw_new = in->ext_yaw_new;
    smp->ext_yaw_rad = in->ext_yaw_rad;
    smp->bench_start = in->bench_start;
    smp->bench_stop = in->bench_stop;
}

void sitl_step(sitl_t *s)
{
    double dt = s->cfg.dt_s;
    if (s->io_fn) s->io_fn(s->io_ctx, s);
    sensors_sample(&s->sens, &s->plant, s->step == 0 ? dt : dt, &s->in);
    loop_sample_t smp;
    sitl_loop_sample(s, &smp);
    loop_put_cmd(&s->loop, CMD_SRC_LINK, &s->in.cmd, smp.t_us);
    if (s->fc_step_fn) {
        /* PIL: the loop body here, its fc_step on the target */
        loop_prepare(&s->loop, &smp);
        s->fc_step_fn(s->fc_step_ctx, &s->loop.in, &s->out);
        loop_finish(&s->loop, &s->out);
    } else {
        loop_step(&s->loop, &smp, &s->out);
    }
    double duty[AR_MAX_ROTORS];
    for (int i = 0; i < s->plant.mp.n_rotors; i++) duty[i] = (double)s->out.duty[i];
    plant_set_duty(&s->plant, duty);
    double h = dt / s->cfg.substeps;
    int grounded = 0;
    for (int k = 0; k < s->cfg.substeps; k++) {
        plant_step(&s->plant, h);
        if (s->cfg.ground) grounded |= ground_clamp(&s->plant, h);
    }
    s->on_ground = grounded;
    s->step++;
    s->t_s = (double)s->step * dt;
    s->plant.t_s = s->t_s; /* no drift of the clock over long runs */
}
