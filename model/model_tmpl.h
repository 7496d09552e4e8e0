/* model/model_tmpl.h - the generic rotorcraft of the seed paper (template, see real_begin.h).
 *
 * State x = (p^w, v^b, q_b^w, omega^b, phi), 13 + N (seed Eq. 14), input u = duty
 * alpha_i in [0, 1]. The equations are DESIGN.md section 3's corrected forms of
 * seed Eq. 9, 15, 16-17; the plant (host_sim/) adds its extras through the
 * external wrench and the rail voltage of model_input, never by re-typing these. */

typedef struct {
    int n_rotors;
    real_t mass_kg;
    real_t inertia_kg_m2[3][3];      /* I, seed Eq. 5 (products of inertia negated) */
    real_t inertia_inv[3][3];
    real_t c_lift;                   /* C_L, N/(rad/s)^2 */
    real_t kappa_m;                  /* kappa = C_D/C_L, m */
    real_t k_t;                      /* K_t, V s/rad */
    real_t r_motor_ohm;              /* R */
    real_t j_rotor_kg_m2;            /* J */
    real_t vcc_v;                    /* nominal rail voltage */
    real_t pos_m[AR_MAX_ROTORS][3];  /* P columns, body frame (Eq. 8) */
    real_t axis0[AR_MAX_ROTORS][3];  /* k_i0: thrust axis at zero tilt */
    real_t tilt_axis[AR_MAX_ROTORS][3]; /* n_i (Eq. 10), zero for a fixed rotor */
    real_t spin[AR_MAX_ROTORS];      /* +1 cw (k* = k), -1 ccw (k* = -k) */
    real_t tilt_rad[AR_MAX_ROTORS];  /* theta_i (Eq. 11) */
    /* derived once from the above (no divisions in the hot path): */
    real_t inv_mass;                 /* 1/m */
    real_t kt_over_r;                /* K_t/R */
    real_t inv_r;                    /* 1/R */
    real_t inv_j;                    /* 1/J */
    real_t load_coef;                /* (R/K_t) kappa C_L, the load term of the steady state */
    /* derived by NAME(model_set_tilt): */
    real_t k_f[AR_MAX_ROTORS][3];    /* K_f columns k_i = Rot(theta_i n_i) k_i0 */
    real_t k_tau[AR_MAX_ROTORS][3];  /* K_tau columns k*_i = spin_i k_i */
    real_t p_x_k[AR_MAX_ROTORS][3];  /* p_i x k_i, the (P x K_f) columns */
    int axes_z;                      /* every k_i is exactly body z (most frames): K_f, K_tau
                                      * and P x K_f have known zeros that model_deriv skips.
                                      * Set by model_set_tilt in the double (plant) variant
                                      * only (model_d.c); always 0 in float (size first) */
} NAME(model_params);

/* The state as named fields; it is also read as a flat array of 13 + N reals
 * (in this order) by the integrators: see NAME(model_state_as_array). */
typedef struct {
    real_t p_w_m[3];                 /* position of the body frame in the world, m */
    real_t v_b_m_s[3];               /* velocity in body axes, m/s */
    real_t q_bw[4];                  /* attitude q_b^w, [w, x, y, z] */
    real_t w_b_rad_s[3];             /* body rates, rad/s */
    real_t phi_rad_s[AR_MAX_ROTORS]; /* rotor speeds, rad/s, >= 0 */
} NAME(model_state);

typedef struct {
    real_t duty[AR_MAX_ROTORS];      /* alpha_i in [0, 1] as the motor sees it */
    real_t vcc_v;                    /* rail voltage the ESCs switch */
    real_t f_ext_b_n[3];             /* extra body force (plant extras, gusts), N */
    real_t tau_ext_b_nm[3];          /* extra body torque, N m */
} NAME(model_input);

/* x' = f(x, u) for integrators working on flat arrays */
typedef void (*NAME(deriv_fn))(void *ctx, const real_t *x, real_t *xdot);

/* Parameters from a parsed airframe (tilt angles 0). Returns 0, or -1 when the
 * inertia is singular. */
int NAME(model_params_from_airframe)(NAME(model_params) *mp, const airframe_t *af);

/* Set tilt angles theta_i (rad, NULL = all zero) and rebuild K_f, K_tau, P x K_f. */
void NAME(model_set_tilt)(NAME(model_params) *mp, const real_t *tilt_rad);

/* Rotor (motor + propeller), per rotor, seed Eq. 7, 18-19 with the load of DESIGN.md 3: */
real_t NAME(rotor_thrust_n)(const NAME(model_params) *mp, real_t phi_rad_s);      /* C_L phi^2 */
real_t NAME(rotor_drag_torque_nm)(const NAME(model_params) *mp, real_t phi_rad_s);/* kappa C_L phi^2 */
/* electromagnetic torque (K_t/R)(Vcc alpha - K_t phi), N m */
real_t NAME(rotor_motor_torque_nm)(const NAME(model_params) *mp, real_t phi_rad_s, real_t duty,
                                   real_t vcc_v);
/* phi' = [(K_t/R)(Vcc alpha - K_t phi) - kappa C_L phi^2] / J, rad/s^2 */
real_t NAME(rotor_accel_rad_s2)(const NAME(model_params) *mp, real_t phi_rad_s, real_t duty,
                                real_t vcc_v);
/* motor current (Vcc alpha - K_t phi)/R, A (negative when regenerating) */
real_t NAME(rotor_current_a)(const NAME(model_params) *mp, real_t phi_rad_s, real_t duty,
                             real_t vcc_v);
/* steady speed: the root phi >= 0 of Vcc alpha = K_t phi + (R/K_t) kappa C_L phi^2 */
real_t NAME(rotor_speed_steady_rad_s)(const NAME(model_params) *mp, real_t duty, real_t vcc_v);
/* duty that holds phi steady: (K_t phi + (R/K_t) kappa C_L phi^2) / Vcc (not clamped) */
real_t NAME(rotor_duty_for_speed)(const NAME(model_params) *mp, real_t phi_rad_s, real_t vcc_v);
/* time constant of the linearised motor at phi: J / (K_t^2/R + 2 kappa C_L phi), s */
real_t NAME(rotor_time_constant_s)(const NAME(model_params) *mp, real_t phi_rad_s);

/* Body wrench from rotor speeds and duties, seed Eq. 9 with the reaction torque
 * K_tau (K_t/R)(Vcc alpha - K_t phi) (= K_tau (kappa C_L phi^2 + J phi')). */
void NAME(model_wrench)(const NAME(model_params) *mp, const real_t *phi_rad_s, const real_t *duty,
                        real_t vcc_v, real_t f_b_n[3], real_t tau_b_nm[3]);

/* x' = f(x, u): DESIGN.md section 3 (seed Eq. 15 corrected). */
void NAME(model_deriv)(const NAME(model_params) *mp, const NAME(model_state) *x,
                       const NAME(model_input) *u, NAME(model_state) *xdot);

/* Affine split x' = f(x) + g(x) u (seed Eq. 16-17 corrected) at rail voltage vcc_v
 * and the extra wrench of u_ext (its duties are ignored). g is (13+N) x N,
 * row-major with AR_MAX_ROTORS columns. */
void NAME(model_affine)(const NAME(model_params) *mp, const NAME(model_state) *x,
                        const NAME(model_input) *u_ext, NAME(model_state) *f,
                        real_t g[AR_STATE_MAX][AR_MAX_ROTORS]);

static inline int NAME(model_state_len)(const NAME(model_params) *mp)
{
    return AR_STATE_BASE + mp->n_rotors;
}
static inline real_t *NAME(model_state_as_array)(NAME(model_state) *x) { return &x->p_w_m[0]; }

/* One classical RK4 step of x' = fn(ctx, x) over n reals (inputs held). */
void NAME(rk4_step)(real_t *x, int n, real_t dt_s, NAME(deriv_fn) fn, void *ctx);

/* The same step, inline: a caller passing its own static fn gets fn inlined
 * into the four stages (the plant's hot path). rk4_step is this, out of line.
 * The stage buffer's tail past n is left undefined: fn reads x[0..n). */
static inline void NAME(rk4_step_inline)(real_t *x, int n, real_t dt_s, NAME(deriv_fn) fn, void *ctx)
{
    /* the four slopes kept apart and summed once at the end, in the order
     * ((k1 + 2 k2) + 2 k3) + k4 of a running sum: the same numbers, one pass fewer */
    real_t k1[AR_STATE_MAX], k2[AR_STATE_MAX], k3[AR_STATE_MAX], k4[AR_STATE_MAX], tmp[AR_STATE_MAX];
    real_t half = RC(0.5) * dt_s, sixth = dt_s / 6;
    fn(ctx, x, k1);
    for (int i = 0; i < n; i++) tmp[i] = x[i] + half * k1[i];
    fn(ctx, tmp, k2);
    for (int i = 0; i < n; i++) tmp[i] = x[i] + half * k2[i];
    fn(ctx, tmp, k3);
    for (int i = 0; i < n; i++) tmp[i] = x[i] + dt_s * k3[i];
    fn(ctx, tmp, k4);
    for (int i = 0; i < n; i++) x[i] += sixth * (((k1[i] + 2 * k2[i]) + 2 * k3[i]) + k4[i]);
}

/* A state at rest at the origin, level, rotors stopped. */
void NAME(model_state_rest)(NAME(model_state) *x);

/* One RK4 step of the seed model under constant input; the quaternion is
 * renormalised and rotor speeds kept >= 0 afterwards. */
void NAME(model_step_rk4)(const NAME(model_params) *mp, NAME(model_state) *x,
                          const NAME(model_input) *u, real_t dt_s);
