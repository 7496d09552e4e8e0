/* model/model_tmpl.inc - definitions of model_tmpl.h (template, see real_begin.h; included by model_d.c and model_f.c, never compiled alone).
 *
 * Implements the seed paper's end-to-end dynamics as DESIGN.md section 3
 * corrects them. Equation numbers are the seed's. */

int NAME(model_params_from_airframe)(NAME(model_params) *mp, const airframe_t *af)
{
    const double *in = af->inertia_kg_m2; /* Ixx Iyy Izz Ixy Ixz Iyz */
    real_t inertia[3][3] = {
        {(real_t)in[0], (real_t)-in[3], (real_t)-in[4]},   /* Eq. 5 */
        {(real_t)-in[3], (real_t)in[1], (real_t)-in[5]},
        {(real_t)-in[4], (real_t)-in[5], (real_t)in[2]},
    };
    real_t inv[3][3];
    if (NAME(mat3_inverse)(inertia, inv) == 0) return -1;

    memset(mp, 0, sizeof *mp);
    mp->n_rotors = af->n_rotors;
    mp->mass_kg = (real_t)af->mass_kg;
    memcpy(mp->inertia_kg_m2, inertia, sizeof inertia);
    memcpy(mp->inertia_inv, inv, sizeof inv);
    mp->c_lift = (real_t)af->c_lift;
    mp->kappa_m = (real_t)af->kappa_m;
    mp->k_t = (real_t)af->k_t;
    mp->r_motor_ohm = (real_t)af->r_motor_ohm;
    mp->j_rotor_kg_m2 = (real_t)af->j_rotor_kg_m2;
    mp->vcc_v = (real_t)af->vcc_v;
    mp->inv_mass = 1 / mp->mass_kg;
    mp->kt_over_r = mp->k_t / mp->r_motor_ohm;
    mp->inv_j = 1 / mp->j_rotor_kg_m2;
    mp->inv_r = 1 / mp->r_motor_ohm;
    mp->load_coef = mp->r_motor_ohm / mp->k_t * mp->kappa_m * mp->c_lift;
    for (int i = 0; i < af->n_rotors; i++) {
        for (int k = 0; k < 3; k++) {
            mp->pos_m[i][k] = (real_t)af->rotor[i].pos_m[k];
            mp->axis0[i][k] = (real_t)af->rotor[i].axis[k];
            mp->tilt_axis[i][k] = (real_t)af->rotor[i].tilt_axis[k];
        }
        mp->spin[i] = (real_t)af->rotor[i].spin;
    }
    NAME(model_set_tilt)(mp, NULL);
    return 0;
}

void NAME(model_set_tilt)(NAME(model_params) *mp, const real_t *tilt_rad)
{
    for (int i = 0; i < mp->n_rotors; i++) {
        real_t theta = tilt_rad ? tilt_rad[i] : 0;
        mp->tilt_rad[i] = theta;
        if (theta != 0) /* k_i = Rot(theta_i n_i) k_i0, Eq. 10-11 */
            NAME(vec3_rotate_axis_angle)(mp->axis0[i], mp->tilt_axis[i], theta, mp->k_f[i]);
        else
            memcpy(mp->k_f[i], mp->axis0[i], sizeof mp->k_f[i]);
        for (int k = 0; k < 3; k++) mp->k_tau[i][k] = mp->spin[i] * mp->k_f[i][k]; /* Eq. 8 */
        NAME(vec3_cross)(mp->pos_m[i], mp->k_f[i], mp->p_x_k[i]);
    }
    NAME(axes_hint)(mp);
}

real_t NAME(rotor_thrust_n)(const NAME(model_params) *mp, real_t phi_rad_s)
{
    return mp->c_lift * phi_rad_s * phi_rad_s; /* Eq. 7 */
}

real_t NAME(rotor_drag_torque_nm)(const NAME(model_params) *mp, real_t phi_rad_s)
{
    return mp->kappa_m * mp->c_lift * phi_rad_s * phi_rad_s; /* Eq. 7 */
}

real_t NAME(rotor_motor_torque_nm)(const NAME(model_params) *mp, real_t phi_rad_s, real_t duty,
                                   real_t vcc_v)
{
    return mp->kt_over_r * (vcc_v * duty - mp->k_t * phi_rad_s); /* Eq. 12-13 */
}

real_t NAME(rotor_accel_rad_s2)(const NAME(model_params) *mp, real_t phi_rad_s, real_t duty,
                                real_t vcc_v)
{
    /* Eq. 15 row 5: the motor with the propeller's drag as its load */
    return (NAME(rotor_motor_torque_nm)(mp, phi_rad_s, duty, vcc_v) -
            NAME(rotor_drag_torque_nm)(mp, phi_rad_s)) * mp->inv_j;
}

real_t NAME(rotor_current_a)(const NAME(model_params) *mp, real_t phi_rad_s, real_t duty,
                             real_t vcc_v)
{
    return (vcc_v * duty - mp->k_t * phi_rad_s) * mp->inv_r;
}

real_t NAME(rotor_speed_steady_rad_s)(const NAME(model_params) *mp, real_t duty, real_t vcc_v)
{
    /* a phi^2 + K_t phi - Vcc alpha = 0 with a = (R/K_t) kappa C_L; the root
     * 2c / (b + sqrt(b^2 + 4ac)) has no cancellation (and handles a = 0). */
    real_t a = mp->load_coef;
    real_t c = vcc_v * duty;
    if (!(c > 0)) return 0;
    return 2 * c / (mp->k_t + R_SQRT(mp->k_t * mp->k_t + 4 * a * c));
}

real_t NAME(rotor_duty_for_speed)(const NAME(model_params) *mp, real_t phi_rad_s, real_t vcc_v)
{
    real_t a = mp->load_coef;
    return (mp->k_t * phi_rad_s + a * phi_rad_s * phi_rad_s) / vcc_v;
}

real_t NAME(rotor_time_constant_s)(const NAME(model_params) *mp, real_t phi_rad_s)
{
    /* d(phi')/d(phi) = -(K_t^2/R + 2 kappa C_L phi) / J */
    return mp->j_rotor_kg_m2 /
           (mp->k_t * mp->k_t / mp->r_motor_ohm + 2 * mp->kappa_m * mp->c_lift * phi_rad_s);
}

void NAME(model_wrench)(const NAME(model_params) *mp, const real_t *phi_rad_s, const real_t *duty,
                        real_t vcc_v, real_t f_b_n[3], real_t tau_b_nm[3])
{
    /* six sums in registers, the axes written out (the same operations in
     * the same order as a loop over k: the same bits) */
    real_t f0 = 0, f1 = 0, f2 = 0, t0 = 0, t1 = 0, t2 = 0;
    const real_t kt_r = mp->kt_over_r, cl = mp->c_lift, kt = mp->k_t;
    for (int i = 0; i < mp->n_rotors; i++) {
        const real_t phi = phi_rad_s[i], thrust = cl * phi * phi;
        const real_t react = kt_r * (vcc_v * duty[i] - kt * phi); /* Eq. 9 via Eq. 15 row 5 */
        const real_t *kf = mp->k_f[i], *pk = mp->p_x_k[i], *ktau = mp->k_tau[i];
        f0 += kf[0] * thrust;
        f1 += kf[1] * thrust;
        f2 += kf[2] * thrust;
        t0 += pk[0] * thrust + ktau[0] * react;
        t1 += pk[1] * thrust + ktau[1] * react;
        t2 += pk[2] * thrust + ktau[2] * react;
    }
    f_b_n[0] = f0;
    f_b_n[1] = f1;
    f_b_n[2] = f2;
    tau_b_nm[0] = t0;
    tau_b_nm[1] = t1;
    tau_b_nm[2] = t2;
}

/* The rigid-body rows shared by model_deriv and model_affine: given the body
 * force and torque, fill p', v', q', omega' (seed Eq. 3). */
static inline void NAME(body_deriv)(const NAME(model_params) *mp, const NAME(model_state) *x,
                             const real_t f_b[3], const real_t tau_b[3], NAME(model_state) *xdot)
{
    real_t r[3][3];
    NAME(quat_to_rotm)(x->q_bw, r);
    NAME(mat3_mul_vec)(r, x->v_b_m_s, xdot->p_w_m);               /* p' = R v */
    real_t wxv[3];
    NAME(vec3_cross)(x->w_b_rad_s, x->v_b_m_s, wxv);
    real_t inv_m = mp->inv_mass;
    real_t g = RC(AR_GRAVITY_M_S2);
    for (int k = 0; k < 3; k++)                                     /* v' = f/m - w x v + R^T g */
        xdot->v_b_m_s[k] = f_b[k] * inv_m - wxv[k] - r[2][k] * g;
    NAME(quat_deriv)(x->q_bw, x->w_b_rad_s, xdot->q_bw);            /* q' = 1/2 q (x) (0, w) */
    real_t iw[3], wxiw[3], net[3];
    const real_t *w = x->w_b_rad_s;
    const real_t (*in)[3] = mp->inertia_kg_m2;
    const int diag = in[0][1] == 0 && in[0][2] == 0 && in[1][2] == 0; /* I symmetric: so is I^-1 */
    if (diag) { /* the same numbers as the full products (their other terms are 0) */
        for (int k = 0; k < 3; k++) iw[k] = mp->inertia_kg_m2[k][k] * w[k];
    } else {
        NAME(mat3_mul_vec)(mp->inertia_kg_m2, w, iw);
    }
    NAME(vec3_cross)(w, iw, wxiw);
    for (int k = 0; k < 3; k++) net[k] = tau_b[k] - wxiw[k];
    if (diag) {                                                      /* w' = I^-1 (tau - w x I w) */
        for (int k = 0; k < 3; k++) xdot->w_b_rad_s[k] = mp->inertia_inv[k][k] * net[k];
    } else {
        NAME(mat3_mul_vec)(mp->inertia_inv, net, xdot->w_b_rad_s);
    }
}

/* model_deriv's rotor rows and body wrench for n rotors; inlined with n a
 * constant for the common counts, so the loop unrolls with no run-time trip
 * count */
static inline void NAME(rotor_rows_n)(const NAME(model_params) *mp, const NAME(model_state) *x,
                                      const NAME(model_input) *u, NAME(model_state) *xdot,
                                      real_t f[3], real_t t[3], const int n)
{
    real_t fx = u->f_ext_b_n[0], fy = u->f_ext_b_n[1], fz = u->f_ext_b_n[2];
    real_t tx = u->tau_ext_b_nm[0], ty = u->tau_ext_b_nm[1], tz = u->tau_ext_b_nm[2];
    const real_t kt_r = mp->kt_over_r, inv_j = mp->inv_j, kt = mp->k_t, cl = mp->c_lift;
    const real_t kappa = mp->kappa_m, vcc = u->vcc_v;
    if (mp->axes_z) {
        /* k_i = (0, 0, 1): k*_i = (0, 0, spin_i), p_i x k_i = (y_i, -x_i, 0);
         * the terms left out below are exact zeros (the same numbers) */
        for (int i = 0; i < n; i++) {
            real_t phi = x->phi_rad_s[i];
            real_t thrust = cl * phi * phi;
            real_t react = kt_r * (vcc * u->duty[i] - kt * phi);
            const real_t *pk = mp->p_x_k[i];
            fz += thrust;
            tx += pk[0] * thrust;
            ty += pk[1] * thrust;
            tz += mp->k_tau[i][2] * react;
            xdot->phi_rad_s[i] = (react - kappa * thrust) * inv_j;
        }
        f[0] = fx; f[1] = fy; f[2] = fz;
        t[0] = tx; t[1] = ty; t[2] = tz;
        return;
    }
    for (int i = 0; i < n; i++) {
        real_t phi = x->phi_rad_s[i];
        real_t thrust = cl * phi * phi;                              /* Eq. 7 */
        real_t react = kt_r * (vcc * u->duty[i] - kt * phi);         /* motor torque, Eq. 13 */
        const real_t *k = mp->k_f[i], *ks = mp->k_tau[i], *pk = mp->p_x_k[i];
        fx += k[0] * thrust;                                         /* Eq. 9, DESIGN.md 3 */
        fy += k[1] * thrust;
        fz += k[2] * thrust;
        tx += pk[0] * thrust + ks[0] * react;
        ty += pk[1] * thrust + ks[1] * react;
        tz += pk[2] * thrust + ks[2] * react;
        xdot->phi_rad_s[i] = (react - kappa * thrust) * inv_j;      /* Eq. 15 row 5 */
    }
    f[0] = fx; f[1] = fy; f[2] = fz;
    t[0] = tx; t[1] = ty; t[2] = tz;
}

void NAME(model_deriv)(const NAME(model_params) *mp, const NAME(model_state) *x,
                       const NAME(model_input) *u, NAME(model_state) *xdot)
{
    /* the plant's hot path: written out per component */
    real_t f[3], t[3];
    switch (mp->n_rotors) {
    case 4: NAME(rotor_rows_n)(mp, x, u, xdot, f, t, 4); break;
    case 6: NAME(rotor_rows_n)(mp, x, u, xdot, f, t, 6); break;
    case 8: NAME(rotor_rows_n)(mp, x, u, xdot, f, t, 8); break;
    default: NAME(rotor_rows_n)(mp, x, u, xdot, f, t, mp->n_rotors); break;
    }
    NAME(body_deriv)(mp, x, f, t, xdot);
}

void NAME(model_affine)(const NAME(model_params) *mp, const NAME(model_state) *x,
                        const NAME(model_input) *u_ext, NAME(model_state) *fx,
                        real_t g[AR_STATE_MAX][AR_MAX_ROTORS])
{
    int n = mp->n_rotors;
    real_t kt_r = mp->kt_over_r;
    real_t inv_j = mp->inv_j;
    /* f(x): x' at zero duty (Eq. 17 corrected: -K_t^2/R phi in the torque
     * rows, and -kappa C_L phi^2 / J in the rotor rows), by model_deriv itself */
    NAME(model_input) u0 = *u_ext;
    for (int i = 0; i < n; i++) u0.duty[i] = 0;
    NAME(model_deriv)(mp, x, &u0, fx);

    /* g(x): rows 0..9 zero, 10..12 (K_t Vcc / R) I^-1 K_tau, 13.. (K_t Vcc / (R J)) I_N */
    for (int r = 0; r < AR_STATE_BASE + n; r++)
        for (int c = 0; c < AR_MAX_ROTORS; c++) g[r][c] = 0;
    real_t gain = kt_r * u_ext->vcc_v;
    for (int i = 0; i < n; i++) {
        real_t col[3];
        NAME(mat3_mul_vec)(mp->inertia_inv, mp->k_tau[i], col);
        for (int k = 0; k < 3; k++) g[10 + k][i] = gain * col[k];
        g[AR_STATE_BASE + i][i] = gain * inv_j;
    }
}

void NAME(rk4_step)(real_t *x, int n, real_t dt_s, NAME(deriv_fn) fn, void *ctx)
{
    NAME(rk4_step_inline)(x, n, dt_s, fn, ctx);
}

void NAME(model_state_rest)(NAME(model_state) *x)
{
    memset(x, 0, sizeof *x);
    x->q_bw[0] = 1;
}

void NAME(model_step_rk4)(const NAME(model_params) *mp, NAME(model_state) *x,
                          const NAME(model_input) *u, real_t dt_s)
{
    /* rk4_step with model_deriv called directly: the plant's hot path */
    /* (the slopes kept apart and summed once, as in rk4_step_inline) */
    NAME(model_state) k1, k2, k3, k4, tmp = *x; /* (the copy also defines the unused tail) */
    real_t *xa = NAME(model_state_as_array)(x), *ta = NAME(model_state_as_array)(&tmp);
    const real_t *a1 = NAME(model_state_as_array)(&k1), *a2 = NAME(model_state_as_array)(&k2);
    const real_t *a3 = NAME(model_state_as_array)(&k3), *a4 = NAME(model_state_as_array)(&k4);
    int n = NAME(model_state_len)(mp);
    real_t half = RC(0.5) * dt_s, sixth = dt_s / 6;
    NAME(model_deriv)(mp, x, u, &k1);
    for (int i = 0; i < n; i++) ta[i] = xa[i] + half * a1[i];
    NAME(model_deriv)(mp, &tmp, u, &k2);
    for (int i = 0; i < n; i++) ta[i] = xa[i] + half * a2[i];
    NAME(model_deriv)(mp, &tmp, u, &k3);
    for (int i = 0; i < n; i++) ta[i] = xa[i] + dt_s * a3[i];
    NAME(model_deriv)(mp, &tmp, u, &k4);
    for (int i = 0; i < n; i++) xa[i] += sixth * (((a1[i] + 2 * a2[i]) + 2 * a3[i]) + a4[i]);
    NAME(quat_normalize)(x->q_bw);
    for (int i = 0; i < mp->n_rotors; i++)
        if (x->phi_rad_s[i] < 0) x->phi_rad_s[i] = 0;
}
