/* firmware/fc_mixer_tmp.c - TEMPORARY allocation until mixer_t lands (see .h). */
#include <string.h>
#include "firmware/fc_mixer_tmp.h"
#include "mixer/thrust_bounds.h"
#include "model/config.h"

static int inv6(float a[6][6], float out[6][6])
{
    float m[6][12];
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 12; j++) m[i][j] = j < 6 ? a[i][j] : (j - 6 == i ? 1.0f : 0.0f);
    for (int c = 0; c < 6; c++) {
        int piv = c;
        for (int r = c + 1; r < 6; r++)
            if (fm_fabsf(m[r][c]) > fm_fabsf(m[piv][c])) piv = r;
        if (!(fm_fabsf(m[piv][c]) > 1e-20f)) return -1;
        if (piv != c)
            for (int j = 0; j < 12; j++) { float t = m[c][j]; m[c][j] = m[piv][j]; m[piv][j] = t; }
        float inv = 1.0f / m[c][c];
        for (int j = 0; j < 12; j++) m[c][j] *= inv;
        for (int r = 0; r < 6; r++) {
            if (r == c) continue;
            float f = m[r][c];
            if (f == 0.0f) continue;
            for (int j = 0; j < 12; j++) m[r][j] -= f * m[c][j];
        }
    }
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++) out[i][j] = m[i][j + 6];
    return 0;
}

static void build_pinv(tmpmix_t *mx, uint32_t failed)
{
    int n = mx->n;
    float a[6][AR_MAX_ROTORS], s[6], aat[6][6], inv[6][6];
    for (int r = 0; r < 6; r++) {
        float nn = 0.0f;
        for (int i = 0; i < n; i++) {
            a[r][i] = (failed & (1u << i)) ? 0.0f : mx->b[r][i];
            nn += a[r][i] * a[r][i];
        }
        s[r] = nn > 1e-12f ? 1.0f / fm_sqrtf(nn) : 0.0f;
        for (int i = 0; i < n; i++) a[r][i] *= s[r];
    }
    for (int r = 0; r < 6; r++)
        for (int c = 0; c < 6; c++) {
            float acc = 0.0f;
            for (int i = 0; i < n; i++) acc += a[r][i] * a[c][i];
            aat[r][c] = acc + (r == c ? 1e-4f : 0.0f);
        }
    if (inv6(aat, inv)) memset(inv, 0, sizeof inv);
    for (int i = 0; i < n; i++)
        for (int c = 0; c < 6; c++) {
            float acc = 0.0f;
            for (int r = 0; r < 6; r++) acc += a[r][i] * inv[r][c];
            mx->pinv[i][c] = acc * s[c];
        }
    mx->failed_mask = failed;
    /* null vector (I - B^+ B) 1 (live rotors only) */
    float nn = 0.0f;
    for (int i = 0; i < n; i++) {
        float acc = (failed & (1u << i)) ? 0.0f : 1.0f;
        for (int c = 0; c < 6; c++) {
            float bi = 0.0f;
            for (int j = 0; j < n; j++) bi += mx->pinv[i][c] * ((failed & (1u << j)) ? 0.0f : mx->b[c][j]);
            acc -= bi;
        }
        mx->null_vec[i] = (failed & (1u << i)) ? 0.0f : acc;
        nn += acc * acc;
    }
    mx->has_null = nn > 0.01f * (float)n;
}

/* shift f along the null vector to the largest smallest margin to the bounds
 * (a concave piecewise-linear function of the shift: ternary search) */
static float margin(const tmpmix_t *mx, const float *f, const float *lo, const float *hi, float a)
{
    float m = 1e30f;
    for (int i = 0; i < mx->n; i++) {
        if (mx->null_vec[i] == 0.0f) continue;
        float v = f[i] + a * mx->null_vec[i];
        float d = v - lo[i] < hi[i] - v ? v - lo[i] : hi[i] - v;
        if (d < m) m = d;
    }
    return m;
}

static void null_shift(const tmpmix_t *mx, float *f, const float *lo, const float *hi)
{
    if (!mx->has_null) return;
    float a0 = -4.0f * mx->f_max_nom_n, a1 = 4.0f * mx->f_max_nom_n;
    for (int it = 0; it < 40; it++) {
        float m1 = a0 + (a1 - a0) / 3.0f, m2 = a1 - (a1 - a0) / 3.0f;
        if (margin(mx, f, lo, hi, m1) < margin(mx, f, lo, hi, m2)) a0 = m1; else a1 = m2;
    }
    float a = 0.5f * (a0 + a1);
    for (int i = 0; i < mx->n; i++) f[i] += a * mx->null_vec[i];
}

int tmpmix_init(tmpmix_t *mx, const model_params_f *mp, float duty_min, float duty_max)
{
    memset(mx, 0, sizeof *mx);
    mx->n = mp->n_rotors;
    for (int i = 0; i < mx->n; i++)
        for (int k = 0; k < 3; k++) {
            mx->b[k][i] = mp->k_f[i][k];
            mx->b[3 + k][i] = mp->p_x_k[i][k] + mp->kappa_m * mp->k_tau[i][k];
        }
    mx->mic.duty_min = duty_min;
    mx->mic.duty_max = duty_max;
    mx->mic.lag_time_s = 0.0f;
    float fmin;
    thrust_bounds_steady(mp, duty_min, duty_max, mp->vcc_v, &fmin, &mx->f_max_nom_n);
    build_pinv(mx, 0);
    return 0;
}

static void apply(const tmpmix_t *mx, const float w[6], float f[AR_MAX_ROTORS])
{
    for (int i = 0; i < mx->n; i++) {
        float acc = 0.0f;
        for (int c = 0; c < 6; c++) acc += mx->pinv[i][c] * w[c];
        f[i] = acc;
    }
}

void tmpmix_run(tmpmix_t *mx, const model_params_f *mp, const float w[6], float vcc_v,
                const float *phi_est, uint32_t failed, float dt_s, tmpmix_out_t *out)
{
    int n = mx->n;
    if (failed != mx->failed_mask) build_pinv(mx, failed);
    float fmin[AR_MAX_ROTORS], fmax[AR_MAX_ROTORS];
    thrust_bounds_all(mp, mx->mic.duty_min, mx->mic.duty_max, vcc_v, NULL, 0.0f, failed, fmin, fmax);
    /* alternating projections between {B f = w} (the pseudo-inverse) and the
     * thrust box: converges to a feasible allocation when there is one */
    float f0[AR_MAX_ROTORS], e[6];
    apply(mx, w, f0);
    null_shift(mx, f0, fmin, fmax);
    for (int it = 0; it < 30; it++) {
        int clipped = 0;
        for (int i = 0; i < n; i++) {
            if (f0[i] < fmin[i]) { f0[i] = fmin[i]; clipped = 1; }
            if (f0[i] > fmax[i]) { f0[i] = fmax[i]; clipped = 1; }
        }
        if (!clipped) break;
        for (int r = 0; r < 6; r++) {
            float acc = 0.0f;
            for (int i = 0; i < n; i++) acc += mx->b[r][i] * f0[i];
            e[r] = w[r] - acc;
        }
        float df[AR_MAX_ROTORS];
        apply(mx, e, df);
        for (int i = 0; i < n; i++) f0[i] += df[i];
    }
    out->saturated = 0;
    for (int i = 0; i < n; i++) {
        float f = f0[i];
        if (f <= fmin[i]) { f = fmin[i]; out->saturated = 1; }
        if (f >= fmax[i]) { f = fmax[i]; out->saturated = 1; }
        out->thrust_n[i] = f;
        float phi_t;
        int sat;
        out->duty[i] = (failed & (1u << i)) ? 0.0f
                       : motor_inverse_duty_f(mp, &mx->mic, f, phi_est ? phi_est[i] : -1.0f, vcc_v, dt_s,
                                              &phi_t, &sat);
    }
    out->unmet_axes = 0;
    for (int r = 0; r < 6; r++) {
        float acc = 0.0f;
        for (int i = 0; i < n; i++) acc += mx->b[r][i] * out->thrust_n[i];
        out->achieved[r] = acc;
        float tol = r < 3 ? 0.02f * mx->f_max_nom_n : 0.002f * mx->f_max_nom_n;
        if (fm_fabsf(acc - w[r]) > tol) out->unmet_axes |= (uint8_t)(1u << r);
    }
}

void tmpmix_actuation(tmpmix_t *mx, const model_params_f *mp, ctl_actuation_t *act,
                      float *hover_speed_rad_s)
{
    int n = mx->n;
    memset(act, 0, sizeof *act);
    /* force block of the projector B B^+ onto the reachable wrenches */
    float m3[3][3];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            float acc = 0.0f;
            for (int i = 0; i < n; i++) acc += mx->b[r][i] * mx->pinv[i][c];
            m3[r][c] = acc;
        }
    for (int c = 0; c < 3; c++) {
        float v[3] = {m3[0][c], m3[1][c], m3[2][c]};
        for (int j = 0; j < act->force_rank; j++) {
            float d = vec3_dot_f(v, act->force_basis_b[j]);
            for (int k = 0; k < 3; k++) v[k] -= d * act->force_basis_b[j][k];
        }
        float nv = vec3_norm_f(v);
        if (nv > 0.5f) {
            for (int k = 0; k < 3; k++) act->force_basis_b[act->force_rank][k] = v[k] / nv;
            act->force_rank++;
        }
    }
    act->torque_rank = 3;
    float u[3] = {0, 0, 0};
    for (int i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) u[k] += mp->k_f[i][k];
    float nu = vec3_norm_f(u);
    if (nu < 0.3f * (float)n) { u[0] = 0; u[1] = 0; u[2] = 1; } else for (int k = 0; k < 3; k++) u[k] /= nu;
    memcpy(act->thrust_axis_b, u, sizeof u);
    float tmax = 0.0f;
    for (int i = 0; i < n; i++) {
        float c = vec3_dot_f(mp->k_f[i], u);
        if (c > 0.0f) tmax += c * mx->f_max_nom_n;
    }
    act->thrust_max_n = tmax;
    /* hover: weight along body z */
    float weight = mp->mass_kg * (float)AR_GRAVITY_M_S2;
    float w[6] = {0, 0, weight, 0, 0, 0}, f[AR_MAX_ROTORS];
    apply(mx, w, f);
    float f_lo[AR_MAX_ROTORS], f_hi[AR_MAX_ROTORS];
    thrust_bounds_all(mp, mx->mic.duty_min, mx->mic.duty_max, mp->vcc_v, NULL, 0.0f, 0, f_lo, f_hi);
    null_shift(mx, f, f_lo, f_hi);
    float sp = 0.0f;
    for (int i = 0; i < n; i++) sp += motor_speed_for_thrust_f(mp, f[i]);
    *hover_speed_rad_s = n > 0 ? sp / (float)n : 0.0f;
    /* side force while hovering (fully actuated): bisection on y and x */
    if (act->force_rank >= 3) {
        float lat = 1e9f;
        for (int ax = 0; ax < 2; ax++) {
            float lo = 0.0f, hi = 2.0f * weight;
            for (int it = 0; it < 30; it++) {
                float mid = 0.5f * (lo + hi), ww[6] = {0, 0, weight, 0, 0, 0};
                ww[ax] = mid;
                tmpmix_out_t o;
                tmpmix_run(mx, mp, ww, mp->vcc_v, NULL, 0, 0.001f, &o);
                if (o.unmet_axes) hi = mid; else lo = mid;
            }
            if (lo < lat) lat = lo;
        }
        act->lateral_max_n = lat;
    }
}
