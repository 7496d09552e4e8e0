/* host_sim/benchfit_fit.h - identification of the motor + propeller from a
 * bench log (issue 6), with the loaded motor of DESIGN.md section 3:
 *
 *   thrust   f = C_L phi^2                          -> C_L   (LS through the origin)
 *   torque   tau = kappa f (steady)                 -> kappa (LS through the origin)
 *   steady   Vcc alpha = K_t phi + c2 phi^2,  c2 = (R/K_t) kappa C_L -> K_t, c2
 *   current  i = i0 + sum_m alpha (Vcc alpha - K_t phi_m) / R        -> R, i0
 *            (a PWM drive draws alpha times the motor current, as the plant's battery)
 *   dynamics J phi' = (K_t/R)(Vcc alpha - K_t phi) - kappa C_L phi^2 -> J
 *            (the ODE of model/, rotor_accel_rad_s2_d, integrated along the
 *            logged duty and fitted to the logged speed after every duty step)
 *
 * Where only two of kappa, R, c2 are measured the third follows from
 * c2 = (R/K_t) kappa C_L. The dynamics depend on J only through J R / K_t,
 * so the time constant is identifiable even when R is not.
 * Each estimate comes with a 95 % interval from its LS covariance (conditional
 * on the parameters it takes as fixed) and the RMS residual of its fit. */
#ifndef HOST_SIM_BENCHFIT_FIT_H
#define HOST_SIM_BENCHFIT_FIT_H

#include "host_sim/benchfit_read.h"
#include "model/model.h"

#define BF_MAX_BINS 40
#define BF_MAX_STEPS 64

typedef enum { BF_TARE_NONE = 0, BF_TARE_ZERO, BF_TARE_FIT } bf_tare_t;

typedef struct {
    double settle_s;          /* steady: duty held (within steady_tol) at least this long (0.4 s) */
    double steady_tol;        /* duty change tolerated within a hold (0.002) */
    double step_min;          /* a duty step for the J fit: at least this change (0.02) */
    double bin_width;         /* duty bin of the K_t(alpha) table (0.05) */
    double duty_min;          /* K_t, c2 and current fits use duties >= this (0; an ESC's
                                 dead band or a brushed motor's stiction sits below) */
    bf_tare_t tare;           /* thrust/torque offset: none (through the origin), zero-speed mean, or fitted */
    double hover_thrust_n;    /* per rotor, for the hover time constant (0 = none) */
    double delay_s;           /* fixed input delay for the J fit (s) */
    int fit_delay;            /* fit the delay together with J */
} bf_fit_opts_t;

typedef struct {
    int ok;                   /* identified */
    double value, ci95;       /* estimate and half-width of its 95 % interval */
    double rms;               /* RMS residual of the fit that gave it (its own unit) */
    size_t n;                 /* points used */
    char how[200];            /* where it came from, or why it is missing */
} bf_est_t;

typedef struct {
    double duty_lo, duty_hi;
    size_t n;
    double phi_mean;          /* rad/s */
    double kt_eff_mean;       /* Vcc alpha / phi: what the unloaded Eq. 20 calls K_t */
    double kt_eff_sd;
    double kt_loaded;         /* K_t + c2 phi averaged over the bin: the loaded model */
} bf_bin_t;

typedef struct {
    double t_s;               /* time of the first sample at the new duty */
    double duty0, duty1;
    int motor;
    size_t k0, k1;            /* sample range [k0, k1] of its window */
    double phi0, phi_inf;     /* measured start and settled speed */
    double t63_meas_s;        /* measured 63 % time (NaN when the hold is too short) */
    double t63_model_s;       /* the fitted ODE's 63 % time at the same samples */
    double tau_lin_s;         /* rotor_time_constant_s_d at the settled speed */
} bf_step_t;

typedef struct {
    size_t n_samples, n_steady;
    size_t n_points;          /* steady points: one per hold (timed logs) or per row (sweeps) */
    int steady_fallback;      /* no holds found: every sample treated as steady */
    double thrust_zero_n;     /* mean thrust at zero speed (NaN without such samples) */
    size_t n_thrust_zero;
    bf_est_t c_lift, thrust_offset, kappa, torque_offset;
    bf_est_t k_t, c2;         /* loaded steady state */
    double kt_c2_cov[2][2];   /* their covariance */
    bf_est_t r_current, i0_a; /* current fit */
    bf_est_t k_t_current;     /* K_t from the current alone (check) */
    bf_est_t r_motor, kappa_final; /* the values for the airframe and where they came from */
    bf_est_t theta;           /* J R / K_t, s V / ... (the identifiable dynamics) */
    bf_est_t j_rotor, delay;
    bf_est_t tau_hover;       /* time constant at hover */
    double phi_hover;         /* rad/s, NaN when no hover thrust */
    double duty_hover;        /* at the mean logged voltage */
    double vcc_mean;
    int n_bins;
    bf_bin_t bin[BF_MAX_BINS];
    int n_steps;
    bf_step_t step[BF_MAX_STEPS];
    double *phi_sim;          /* fitted ODE speed per sample and motor (n x n_motors, NaN outside windows) */
    unsigned char *steady;    /* per sample */
    char notes[1024];
} bf_result_t;

void bf_fit_opts_default(bf_fit_opts_t *o);

/* Fit everything the data supports. Returns 0 when at least one parameter was
 * identified, -1 otherwise (why: in r->notes and the bf_est_t.how fields). */
int bf_fit(const bf_data_t *d, const bf_fit_opts_t *o, bf_result_t *r);
void bf_result_free(bf_result_t *r);

/* The J fit alone (benchfit_dyn.c), given r->k_t and r->c2 (and r->r_motor
 * for J itself). */
void bf_fit_dynamics(const bf_data_t *d, const bf_fit_opts_t *o, bf_result_t *r);

/* Model parameters equivalent to the fit (for rotor_* of model/): K_t, R
 * (1 ohm when unknown), C_L (1 when unknown), kappa and J chosen so that
 * (R/K_t) kappa C_L = c2 and J R / K_t = theta. */
void bf_equivalent_params(const bf_result_t *r, double theta, model_params_d *mp);
/* the same from numbers: r_ohm and c_lift 0 when unknown */
void bf_equivalent_params_of(double k_t, double c2, double r_ohm, double c_lift, double theta,
                             double vcc_v, model_params_d *mp);

#endif
