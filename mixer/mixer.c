/* mixer/mixer.c - the mixer chain: bounds -> allocation -> motor inversion ->
 * ESC values -> observer (mixer.h). */
#include <string.h>
#include "mixer/dshot.h"
#include "mixer/effectiveness.h"
#include "mixer/mixer.h"
#include "mixer/thrust_bounds.h"

/* positive and finite, without a call (x - x is NaN for inf) */
static int finite_pos(float x) { return x > 0.0f && x - x == 0.0f; }

/* allocator p from B and its weights (the configuration is built here, not
 * kept: a second copy of B in mixer_t would cost RAM on the target) */
static int configure_alloc(mixer_t *mx, int p)
{
    alloc_config_t c;
    memset(&c, 0, sizeof c);
    c.n_rotors = mx->n_rotors;
    memcpy(c.B, mx->B, sizeof c.B);
    memcpy(c.weight, mx->al_weight[p], sizeof c.weight);
    c.no_demand_clip = mx->al_no_demand_clip;
    int ok = alloc_configure(&mx->al[p], &c) == 0;
    if (ok) mx->prio_ready |= 1u << p;
    else mx->prio_ready &= ~(1u << p);
    return ok ? MIXER_OK : MIXER_ERR_ALLOC;
}

/* Both priority orders for the current B: DEFAULT with the weights asked
 * for; FORCE_OVER_YAW (unless weights were given) with the default
 * allocator's normalised weights, the force and yaw groups swapped - derived
 * once, at mixer_init, and kept as explicit weights (so they survive a tilt
 * change). Returns the DEFAULT order's result; the other order may be
 * missing (mixer_set_priority then refuses it). */
static int configure_orders(mixer_t *mx, int derive)
{
    int rc = configure_alloc(mx, MIXER_PRIO_DEFAULT);
    if (rc != MIXER_OK || mx->weights_given) return rc;
    if (derive) {
        float *w = mx->al_weight[MIXER_PRIO_FORCE_OVER_YAW];
        for (int k = 0; k < ALLOC_AXES; k++) w[k] = mx->al[MIXER_PRIO_DEFAULT].w[k];
        for (int k = 0; k < 3; k++) w[k] *= 1e3f; /* forces: 1 -> 1e3 */
        w[5] *= 1e-3f;                            /* yaw: 1e3 -> 1 */
    }
    (void)configure_alloc(mx, MIXER_PRIO_FORCE_OVER_YAW);
    return MIXER_OK;
}

/* the backend's copy of the set-up, again (after a priority or tilt change) */
static int prepare_backend(mixer_t *mx)
{
    if (mx->be->prepare(&mx->fx, mx, mx->be_dt_s) == 0) return MIXER_OK;
    mx->be = &mixer_backend_float;
    return MIXER_ERR_ALLOC;
}

static alloc_t *alloc_in_use(mixer_t *mx) { return &mx->al[mx->prio]; }

int mixer_init(mixer_t *mx, const airframe_t *af, const mixer_config_t *cfg)
{
    static const mixer_config_t defaults = {0.0f, 0.0f, 0, 0, 0, 0};
    if (!cfg) cfg = &defaults;
    memset(mx, 0, sizeof *mx);
    mx->be = &mixer_backend_float;
    mx->be_dt_s = MIXER_DT_DEFAULT_S;
    if (af->n_rotors < 1 || af->n_rotors > AR_MAX_ROTORS) return MIXER_ERR_AIRFRAME;
    if (model_params_from_airframe_f(&mx->mp, af) != 0) return MIXER_ERR_AIRFRAME;
    mx->n_rotors = af->n_rotors;
    effectiveness_from_params_f(&mx->mp, mx->B);

    mx->al_no_demand_clip = cfg->weighted_only != 0;
    for (int k = 0; k < ALLOC_AXES; k++) /* 0 asks the allocator for its default */
        mx->al_weight[MIXER_PRIO_DEFAULT][k] = cfg->weight ? cfg->weight[k]
                                               : af->has_alloc_weight ? (float)af->alloc_weight[k] : 0.0f;
    mx->weights_given = cfg->weight || af->has_alloc_weight;
    mx->prio = MIXER_PRIO_DEFAULT;
    int rc = configure_orders(mx, 1);
    if (rc != MIXER_OK) return rc;

    mx->inv.duty_min = (float)af->duty_min;
    mx->inv.duty_max = (float)af->duty_max;
    mx->inv.lag_time_s = cfg->lag_time_s > 0.0f ? cfg->lag_time_s
                         : cfg->lag_time_s < 0.0f ? 0.0f : MOTOR_LAG_TIME_DEFAULT_S;
    rotor_observer_init(&mx->obs, mx->n_rotors, cfg->observer_gain, NULL);
    mx->rate_bounds = cfg->rate_bounds != 0;
    mx->al_realtime = cfg->alloc_realtime != 0;

    const esc_protocol_info_t *info = esc_protocol_info(af->esc_protocol);
    if (!info) return MIXER_ERR_ESC;
    mx->esc_is_dshot = info->is_dshot;
    if (!info->is_dshot) {
        /* analog: the frame rate only matters for the range check here; the HAL
         * keeps its own esc_pulse_t for its timer */
        float rate = (float)af->esc_frame_hz; /* airframe_t is double: convert once, here */
        if (!(rate > 0.0f)) rate = af->esc_protocol == AF_ESC_PWM ? 400.0f : 1000.0f;
        float lo = 0.0f, hi = 0.0f;
        if (af->esc_protocol == AF_ESC_PWM) { lo = (float)af->pwm_min_us; hi = (float)af->pwm_max_us; }
        if (esc_pulse_init(&mx->pulse, af->esc_protocol, lo, hi, rate, MIXER_ESC_CLOCK_HZ) != ESC_OK)
            return MIXER_ERR_ESC;
    }
    return MIXER_OK;
}

int mixer_use_backend(mixer_t *mx, const mixer_backend_t *backend, float dt_s)
{
    mx->be = backend ? backend : &mixer_backend_float;
    mx->be_dt_s = dt_s;
    return prepare_backend(mx) == MIXER_OK ? MIXER_OK : -1;
}

const mixer_backend_t *mixer_backend(const mixer_t *mx) { return mx->be; }

int mixer_set_priority(mixer_t *mx, mixer_priority_t prio)
{
    if (mx->weights_given || (int)prio == mx->prio) return MIXER_OK;
    if ((unsigned)prio >= MIXER_PRIO_COUNT || !(mx->prio_ready & (1u << prio))) return MIXER_ERR_ALLOC;
    mx->prio = prio;
    alloc_reset(alloc_in_use(mx));
    (void)prepare_backend(mx); /* the fixed copy is quantised from the allocator in use */
    return MIXER_OK;
}

mixer_priority_t mixer_priority(const mixer_t *mx) { return (mixer_priority_t)mx->prio; }

int mixer_set_tilt(mixer_t *mx, const float *tilt_rad)
{
    float prev[AR_MAX_ROTORS];
    memcpy(prev, mx->mp.tilt_rad, sizeof prev);
    if (tilt_rad)
        for (int i = 0; i < mx->n_rotors; i++)
            if (!fm_isfinitef(tilt_rad[i])) return MIXER_ERR_ALLOC;
    model_set_tilt_f(&mx->mp, tilt_rad);
    effectiveness_from_params_f(&mx->mp, mx->B);
    int rc = configure_orders(mx, 0);
    if (rc != MIXER_OK) { /* keep a working mixer: back to the previous angles */
        model_set_tilt_f(&mx->mp, prev);
        effectiveness_from_params_f(&mx->mp, mx->B);
        configure_orders(mx, 0);
    }
    if (!(mx->prio_ready & (1u << mx->prio))) mx->prio = MIXER_PRIO_DEFAULT;
    (void)prepare_backend(mx);
    return rc;
}

/* the float backend's period (mixer.h chain, steps 1-5) */
static int step_float(mixer_t *mx, const mixer_input_t *in, mixer_output_t *out)
{
    const int n = mx->n_rotors;
    const model_params_f *mp = &mx->mp;
    /* disarmed, the whole record is zeroed. Armed, everything is written
     * below for rotors 0..n-1, the ESC value the protocol does not use as 0
     * too; only the outputs beyond rotor n (duties and ESC values) are zeroed
     * here, as mixer.h promises (none for n = AR_MAX_ROTORS). Not a ~400 B
     * memset every period, nor a 120 B one. */
    if (!in->armed) memset(out, 0, sizeof *out);
    else
        for (int i = n; i < AR_MAX_ROTORS; i++) {
            out->duty[i] = 0.0f;
            out->dshot_value[i] = 0;
            out->pulse_us[i] = 0.0f;
        }
    memcpy(out->wrench_wanted, in->wrench, sizeof out->wrench_wanted);
    float vcc = finite_pos(in->vcc_v) ? in->vcc_v : mp->vcc_v;
    float dt = (finite_pos(in->dt_s) && in->dt_s <= 1.0f) ? in->dt_s : MIXER_DT_DEFAULT_S;
    const float *phi_est = in->phi_est_rad_s ? in->phi_est_rad_s : mx->obs.phi_rad_s;
    uint32_t failed = in->failed_mask & ((1u << n) - 1u);

    if (!in->armed) {
        mixer_esc_outputs(mx, out, 0xffffffffu);   /* duties 0 */
        memcpy(out->wrench_unmet, in->wrench, sizeof out->wrench_unmet);
        rotor_observer_predict(&mx->obs, mp, out->duty, vcc, dt);
        out->alloc_status = ALLOC_OK;
        return ALLOC_OK;
    }

    thrust_bounds_all(mp, mx->inv.duty_min, mx->inv.duty_max, vcc, mx->rate_bounds ? phi_est : 0,
                      dt, failed, out->thrust_min_n, out->thrust_max_n);
    alloc_result_t res;
    out->alloc_status = alloc_solve_bounded(alloc_in_use(mx), in->wrench, out->thrust_min_n, out->thrust_max_n,
                                            mx->al_realtime ? ALLOC_RT_MAX_ITER : 0,
                                            mx->al_realtime ? ALLOC_RT_COUNT_FACTOR : 0, &res);

    memcpy(out->wrench_achieved, res.wrench, sizeof out->wrench_achieved);
    memcpy(out->wrench_unmet, res.unmet, sizeof out->wrench_unmet);
    out->at_min_mask = res.at_min;
    out->at_max_mask = res.at_max;
    out->sat_axes = res.sat_axes;
    /* stages 3-5 in one pass per rotor, so its numbers stay in registers:
     * the allocated thrust (0 for a failed rotor), motor inversion
     * (motor_inverse_duties_f's step), ESC value (mixer_esc_outputs';
     * failed: duty 0, stop value) and the observer's prediction under that
     * duty (rotor_observer_predict's; vcc and dt are valid here). A rotor's
     * inversion reads its speed estimate before its prediction replaces it. */
    motor_inverse_k_t mk0;
    motor_inverse_factors_f(mp, &mx->inv, 1, vcc, dt, &mk0);
    const motor_inverse_k_t mk = mk0; /* a copy no pointer escapes to: its fields stay in registers */
    const rotor_quad_t rq = rotor_quad(mp, vcc);
    const int dshot = mx->esc_is_dshot;
    /* the duty is in [duty_min, duty_max] (0 for a failed rotor, never NaN);
     * with the parser's range, inside [0, 1], the [0, 1] clamps of the ESC
     * value and the observer change nothing and are skipped */
    const int unit_range = mk.duty_min >= 0.0f && mk.duty_max <= 1.0f;
    uint32_t sat = 0;
    for (int i = 0; i < n; i++) {
        int run = !(failed & (1u << i)), clipped = 0;
        float phi_t = 0.0f, d = 0.0f, f = run ? res.f_n[i] : 0.0f;
        out->thrust_n[i] = f;
        if (run) d = motor_inverse_step_f(&mk, f, mk.k_lag != 0.0f ? phi_est[i] : -1.0f, &phi_t,
                                          &clipped);
        out->duty[i] = d;
        out->speed_rad_s[i] = phi_t;
        sat |= (uint32_t)clipped << i;
        float d01 = unit_range ? d : (d > 1.0f ? 1.0f : (d >= 0.0f ? d : 0.0f));
        if (dshot) {
            out->dshot_value[i] = run ? dshot_throttle_of_duty(d01) : DSHOT_VALUE_STOP;
            out->pulse_us[i] = 0.0f;
        } else {
            out->dshot_value[i] = 0;
            out->pulse_us[i] = esc_pulse_us(&mx->pulse, d);
        }
        mx->obs.phi_rad_s[i] = rotor_rk4(&rq, rq.ku * d01, mx->obs.phi_rad_s[i], dt);
    }
    out->duty_sat_mask = sat;
    return out->alloc_status;
}

void mixer_esc_value(const mixer_t *mx, float duty, int run, uint16_t *dshot_value, float *pulse_us)
{
    if (mx->esc_is_dshot) {
        *dshot_value = dshot_value_of_duty(duty, run);
        *pulse_us = 0.0f;
    } else {
        *dshot_value = 0;
        *pulse_us = esc_pulse_us(&mx->pulse, run ? duty : 0.0f);
    }
}

void mixer_esc_outputs(const mixer_t *mx, mixer_output_t *out, uint32_t stopped)
{
    /* a stopped rotor's duty is 0: its analog pulse is the minimum either way */
    for (int i = 0; i < mx->n_rotors; i++)
        mixer_esc_value(mx, out->duty[i], !(stopped & (1u << i)), &out->dshot_value[i], &out->pulse_us[i]);
}

int mixer_step(mixer_t *mx, const mixer_input_t *in, mixer_output_t *out)
{
    return mx->be->step(mx, &mx->fx, in, out);
}

void mixer_observe(mixer_t *mx, const float *phi_meas_rad_s, uint32_t valid_mask)
{
    mx->be->observe(mx, &mx->fx, phi_meas_rad_s, valid_mask);
}

void mixer_advance(mixer_t *mx, const float *duty, float vcc_v, float dt_s)
{
    mx->be->advance(mx, &mx->fx, duty, vcc_v, dt_s);
}

const alloc_t *mixer_allocator(const mixer_t *mx) { return &mx->al[mx->prio]; }

void mixer_nominal_bounds(const mixer_t *mx, uint32_t failed_mask, float *f_min_n, float *f_max_n)
{
    for (int i = 0; i < mx->n_rotors; i++) {
        thrust_bounds_steady(&mx->mp, mx->inv.duty_min, mx->inv.duty_max, mx->mp.vcc_v, &f_min_n[i], &f_max_n[i]);
        if (failed_mask & (1u << i)) { f_min_n[i] = 0.0f; f_max_n[i] = 0.0f; }
    }
}

int mixer_probe(mixer_t *mx, mixer_priority_t prio, const float w[ALLOC_AXES], const float *f_min_n,
                const float *f_max_n, alloc_result_t *res)
{
    if (mx->weights_given) prio = MIXER_PRIO_DEFAULT;
    if ((unsigned)prio >= MIXER_PRIO_COUNT || !(mx->prio_ready & (1u << prio))) {
        memset(res, 0, sizeof *res);
        res->status = ALLOC_ERR_CONFIG;
        return ALLOC_ERR_CONFIG;
    }
    alloc_t *al = &mx->al[prio];
    alloc_reset(al);
    alloc_solve(al, w, f_min_n, f_max_n, res);
    alloc_reset(al);
    return res->status;
}

int mixer_rank(const mixer_t *mx, alloc_rank_t *rk)
{
    return alloc_rank_report(mx->B, mx->n_rotors, 0.0f, rk);
}

int mixer_rank_without(const mixer_t *mx, uint32_t failed_mask, alloc_rank_t *rk)
{
    float b[ALLOC_AXES][AR_MAX_ROTORS];
    memcpy(b, mx->B, sizeof b);
    for (int i = 0; i < mx->n_rotors; i++)
        if (failed_mask & (1u << i))
            for (int k = 0; k < ALLOC_AXES; k++) b[k][i] = 0.0f;
    return alloc_rank_report(b, mx->n_rotors, 0.0f, rk);
}

void mixer_reset(mixer_t *mx, const float *phi_rad_s)
{
    rotor_observer_init(&mx->obs, mx->n_rotors, mx->obs.gain, phi_rad_s);
    alloc_reset(alloc_in_use(mx));
}

/* the float backend (mixer.h): the functions of this file, fx unused */
static int float_prepare(mixer_fx_t *fx, const mixer_t *mx, float dt_s)
{
    (void)fx; (void)mx; (void)dt_s;
    return 0;
}
static int float_step(mixer_t *mx, mixer_fx_t *fx, const mixer_input_t *in, mixer_output_t *out)
{
    (void)fx;
    return step_float(mx, in, out);
}
static void float_observe(mixer_t *mx, mixer_fx_t *fx, const float *phi_meas_rad_s, uint32_t valid_mask)
{
    (void)fx;
    rotor_observer_correct(&mx->obs, phi_meas_rad_s, valid_mask);
}
static void float_advance(mixer_t *mx, mixer_fx_t *fx, const float *duty, float vcc_v, float dt_s)
{
    (void)fx;
    rotor_observer_predict(&mx->obs, &mx->mp, duty, vcc_v, dt_s);
}
const mixer_backend_t mixer_backend_float = {"float", float_prepare, float_step, float_observe, float_advance};
