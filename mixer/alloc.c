/* mixer/alloc.c - bounded wrench allocation by an exact lexicographic active-set
 * method (problem, weights and clipping: see alloc.h).
 *
 * Coordinates. With x = f - f_pref and the SVD W^1/2 B = U S V^T (rank r, V
 * N x r with orthonormal columns, row i = V_i), the primary is
 *   J1 = ||S (V^T x - c)||^2 + const,   c = S^-1 U^T W^1/2 (v - B f_pref),
 * the secondary J2 = ||x||^2, and the bounds l = f_min - f_pref <= x <= u.
 *
 * Face solve. With a working set W of rotors held at a bound and F the free
 * rest, the face optimum is x_F = V_F w where w solves, on the r x r Gram
 * G = V_F^T V_F (= I - V_W^T V_W), either G w = c_F exactly when G has full
 * rank (then the wrench is met and J1 is at its global minimum), or, when the
 * pivoted Cholesky of G finds rank k < r with pivots P, the small weighted
 * least-squares problem min ||S (G[:,P] w_P - c_F)||. Either way x_F lies in
 * range(V_F), which is the least-norm condition: this is the exact
 * lexicographic face optimum, not a regularised one, and it is independent of
 * S when the face can meet the wrench. Working in V's orthonormal coordinates
 * keeps G well conditioned (eigenvalues in [0, 1]); the weights only enter the
 * small r x k problem, solved by Householder QR so their spread is not squared.
 *
 * Multipliers. For a rotor i at a bound, the primary gradient g1_i =
 * V_i . S^2 rho (rho = V^T x - c) decides when it is clearly nonzero; when it
 * vanishes (always on a full-rank face) the secondary multiplier
 * s_i = x_i - V_i . eta decides, eta being the least-S^-1-norm solution of
 * V_F eta = x_F (the limit of the multipliers of J1 + eps J2 as eps -> 0). A
 * rotor whose multiplier has the wrong sign is released; primary violations
 * first. Blocked steps add the first bound hit. The objective never increases
 * along the iterates, so the current iterate is always the best so far.
 *
 * Float32 guards: a rotor released on a multiplier that the next step
 * contradicts at once is held for the rest of the call; a working set met
 * twice stops secondary (tie) releases; faces with a weak direction get one
 * step of iterative refinement on x. The desaturation passes (alloc.h) re-run
 * the active set from the warm set with a relaxed demand. */
#include "mixer/alloc.h"

#include <string.h>
#include "model/fmath.h"

#define R_MAX ALLOC_AXES

/* Tolerances (float32, relative). */
#define SVD_RANK_TOL 1e-5f     /* singular value <= this * s_max counts as zero */
#define GRAM_PIVOT_TOL 1e-6f   /* face Gram pivot (squared distance, V scale 1): below,
                                  the direction counts as out of the face's reach */
#define REFINE_PIVOT 0.1f      /* smallest pivot below this: one refinement step */
#define TIE_TOL 1e-5f          /* |g1_i| <= this * |S V_i| |S rho|: primary indifferent */
#define MULT_TOL 1e-6f         /* stage-2 multiplier noise, times the largest bound range */
#define FEAS_TOL 1e-6f         /* bound slack accepted (and clamped), times the range */
#define ALLOC_SEEN_MAX 32      /* working sets remembered for cycle detection */
#define DESAT_PASSES 2         /* default re-solves with the lower-priority misses relaxed */
#define DESAT_TOL 1e-6f        /* a miss above this * reach counts for the desaturation */
#define DESAT_TRIGGER 1e-5f    /* ... and a pass runs while the top missed axis misses more */
#define SAT_TOL 1e-4f          /* unmet part above this * axis reach: saturated */

/* Normalised default priorities fx fy fz tx ty tz (see alloc.h). */
static const float alloc_default_prio[ALLOC_AXES] = {1.0f, 1.0f, 1.0f, 1e4f, 1e4f, 1e2f};

static float clampf(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }

/* finite test as a bit test, inline (fm_isfinitef is out of line) */
static inline int finite_f(float x)
{
    uint32_t b;
    memcpy(&b, &x, sizeof b);
    return (b & 0x7f800000u) != 0x7f800000u;
}

/* One-sided (Hestenes) Jacobi on the n x 6 matrix Y: on return its columns
 * are orthogonal, Y_out = Y_in J, and J (6 x 6, orthogonal) is returned.
 * For Y_in = A^T: A = J S V^T with S = column norms, V = normalised columns. */
static void jacobi_columns(float Y[AR_MAX_ROTORS][R_MAX], int n, float J[R_MAX][R_MAX])
{
    float f2 = 0.0f;
    for (int p = 0; p < R_MAX; p++)
        for (int q = 0; q < R_MAX; q++) J[p][q] = (p == q) ? 1.0f : 0.0f;
    for (int i = 0; i < n; i++)
        for (int p = 0; p < R_MAX; p++) f2 += Y[i][p] * Y[i][p];
    if (f2 == 0.0f) return;
    const float tiny = 1e-14f * f2;
    for (int sweep = 0; sweep < 30; sweep++) {
        int rotated = 0;
        for (int p = 0; p < R_MAX - 1; p++) {
            for (int q = p + 1; q < R_MAX; q++) {
                float a = 0.0f, b = 0.0f, g = 0.0f;
                for (int i = 0; i < n; i++) {
                    a += Y[i][p] * Y[i][p];
                    b += Y[i][q] * Y[i][q];
                    g += Y[i][p] * Y[i][q];
                }
                if (a < tiny || b < tiny) continue;
                if (fm_fabsf(g) <= 1e-7f * fm_sqrtf(a) * fm_sqrtf(b)) continue;
                float zeta = (b - a) / (2.0f * g), t;
                if (fm_fabsf(zeta) > 1e10f)
                    t = 0.5f / zeta;
                else
                    t = (zeta >= 0.0f ? 1.0f : -1.0f) /
                        (fm_fabsf(zeta) + fm_sqrtf(1.0f + zeta * zeta));
                float c = 1.0f / fm_sqrtf(1.0f + t * t), s = c * t;
                for (int i = 0; i < n; i++) {
                    float yp = Y[i][p], yq = Y[i][q];
                    Y[i][p] = c * yp - s * yq;
                    Y[i][q] = s * yp + c * yq;
                }
                for (int i = 0; i < R_MAX; i++) {
                    float jp = J[i][p], jq = J[i][q];
                    J[i][p] = c * jp - s * jq;
                    J[i][q] = s * jp + c * jq;
                }
                rotated = 1;
            }
        }
        if (!rotated) break;
    }
}

/* Column norms of Y and their order, largest first. */
static void column_order(float Y[AR_MAX_ROTORS][R_MAX], int n, float s[R_MAX], int order[R_MAX])
{
    float norm[R_MAX];
    for (int p = 0; p < R_MAX; p++) {
        float a = 0.0f;
        for (int i = 0; i < n; i++) a += Y[i][p] * Y[i][p];
        norm[p] = fm_sqrtf(a);
        order[p] = p;
    }
    for (int a = 1; a < R_MAX; a++) { /* insertion sort, descending */
        int o = order[a], b = a;
        while (b > 0 && norm[order[b - 1]] < norm[o]) { order[b] = order[b - 1]; b--; }
        order[b] = o;
    }
    for (int p = 0; p < R_MAX; p++) s[p] = norm[order[p]];
}

/* Householder QR of A (m x k, k <= m <= 6) in place: R on and above the
 * diagonal, the reflector tails below it, their heads in v0[] and scales in
 * beta[] (H_j = I - beta_j u_j u_j^T, u_j = (v0_j, A[j+1..m-1][j])). */
typedef struct {
    int m, k;
    float v0[R_MAX], beta[R_MAX];
} hh_t;

static int hh_qr(float A[R_MAX][R_MAX], int m, int k, hh_t *h)
{
    h->m = m;
    h->k = k;
    for (int j = 0; j < k; j++) {
        float nrm2 = 0.0f;
        for (int i = j; i < m; i++) nrm2 += A[i][j] * A[i][j];
        float nrm = fm_sqrtf(nrm2);
        if (!(nrm > 0.0f)) return -1;
        float alpha = A[j][j] > 0.0f ? -nrm : nrm;  /* no cancellation in v0 */
        float v0 = A[j][j] - alpha;
        float utu = v0 * v0 + (nrm2 - A[j][j] * A[j][j]);
        float beta = utu > 0.0f ? 2.0f / utu : 0.0f;
        for (int c = j + 1; c < k; c++) {
            float d = v0 * A[j][c];
            for (int i = j + 1; i < m; i++) d += A[i][j] * A[i][c];
            d *= beta;
            A[j][c] -= d * v0;
            for (int i = j + 1; i < m; i++) A[i][c] -= d * A[i][j];
        }
        A[j][j] = alpha;
        h->v0[j] = v0;
        h->beta[j] = beta;
    }
    return 0;
}

/* y <- Q^T y */
static void hh_apply_qt(const float A[R_MAX][R_MAX], const hh_t *h, float y[R_MAX])
{
    for (int j = 0; j < h->k; j++) {
        float d = h->v0[j] * y[j];
        for (int i = j + 1; i < h->m; i++) d += A[i][j] * y[i];
        d *= h->beta[j];
        y[j] -= d * h->v0[j];
        for (int i = j + 1; i < h->m; i++) y[i] -= d * A[i][j];
    }
}

/* y <- Q y */
static void hh_apply_q(const float A[R_MAX][R_MAX], const hh_t *h, float y[R_MAX])
{
    for (int j = h->k - 1; j >= 0; j--) {
        float d = h->v0[j] * y[j];
        for (int i = j + 1; i < h->m; i++) d += A[i][j] * y[i];
        d *= h->beta[j];
        y[j] -= d * h->v0[j];
        for (int i = j + 1; i < h->m; i++) y[i] -= d * A[i][j];
    }
}

/* x = R^-1 (Q^T b)[0..k-1], given y = Q^T b */
static void hh_solve_r(const float A[R_MAX][R_MAX], int k, const float y[R_MAX], float x[R_MAX])
{
    for (int j = k - 1; j >= 0; j--) {
        float t = y[j];
        for (int c = j + 1; c < k; c++) t -= A[j][c] * x[c];
        x[j] = t / A[j][j];
    }
}

static int config_finite(const alloc_config_t *cfg)
{
    for (int k = 0; k < ALLOC_AXES; k++) {
        if (!fm_isfinitef(cfg->weight[k]) || cfg->weight[k] < 0.0f) return 0;
        for (int i = 0; i < cfg->n_rotors; i++)
            if (!fm_isfinitef(cfg->B[k][i])) return 0;
    }
    if (cfg->f_pref_n)
        for (int i = 0; i < cfg->n_rotors; i++)
            if (!fm_isfinitef(cfg->f_pref_n[i])) return 0;
    return 1;
}

/* Default weights w_k = prio_k / a_k^2, a_k pooled RMS row norms (alloc.h). */
static void default_weights(const alloc_config_t *cfg, float w[ALLOC_AXES], float prio[ALLOC_AXES])
{
    const int n = cfg->n_rotors;
    float rms[ALLOC_AXES];
    for (int k = 0; k < ALLOC_AXES; k++) {
        float a = 0.0f;
        for (int i = 0; i < n; i++) a += cfg->B[k][i] * cfg->B[k][i];
        rms[k] = fm_sqrtf(a / (float)n);
    }
    float force = rms[0];
    if (rms[1] > force) force = rms[1];
    if (rms[2] > force) force = rms[2];
    float rp = rms[3] > rms[4] ? rms[3] : rms[4];
    float yaw = rms[5];
    if (!(force > 0.0f)) force = 1.0f;
    if (!(rp > 0.0f)) rp = yaw > 0.0f ? yaw : 1.0f;
    if (!(yaw > 0.0f)) yaw = rp;
    const float scale[ALLOC_AXES] = {force, force, force, rp, rp, yaw};
    for (int k = 0; k < ALLOC_AXES; k++) {
        w[k] = cfg->weight[k] > 0.0f ? cfg->weight[k]
                                      : alloc_default_prio[k] / (scale[k] * scale[k]);
        prio[k] = w[k] * scale[k] * scale[k];
    }
}

int alloc_configure(alloc_t *al, const alloc_config_t *cfg)
{
    memset(al, 0, sizeof *al);
    if (!cfg || cfg->n_rotors < 1 || cfg->n_rotors > AR_MAX_ROTORS || !config_finite(cfg))
        return ALLOC_ERR_CONFIG;
    const int n = cfg->n_rotors;
    al->n = n;
    memcpy(al->B, cfg->B, sizeof al->B);
    for (int i = 0; i < n; i++) al->f_pref[i] = cfg->f_pref_n ? cfg->f_pref_n[i] : 0.0f;
    default_weights(cfg, al->w, al->prio);
    al->max_iter = cfg->max_iter > 0 ? cfg->max_iter : 2 * n + 4;
    al->clip = !cfg->no_demand_clip;
    al->desat_passes = cfg->desat_passes == 0 ? DESAT_PASSES : (cfg->desat_passes < 0 ? 0 : cfg->desat_passes);

    /* SVD of A = W^1/2 B via Jacobi on A^T */
    float Y[AR_MAX_ROTORS][R_MAX], J[R_MAX][R_MAX], sw[ALLOC_AXES], s[R_MAX];
    int order[R_MAX];
    for (int k = 0; k < ALLOC_AXES; k++) sw[k] = fm_sqrtf(al->w[k]);
    for (int i = 0; i < n; i++)
        for (int k = 0; k < ALLOC_AXES; k++) Y[i][k] = sw[k] * al->B[k][i];
    jacobi_columns(Y, n, J);
    column_order(Y, n, s, order);
    if (!(s[0] > 0.0f)) return ALLOC_ERR_CONFIG;
    int r = 0;
    while (r < R_MAX && s[r] > SVD_RANK_TOL * s[0]) r++;
    al->r = r;
    for (int j = 0; j < r; j++) {
        al->s[j] = s[j];
        al->s2[j] = s[j] * s[j];
        for (int i = 0; i < n; i++) al->V[i][j] = Y[i][order[j]] / s[j];
        for (int k = 0; k < ALLOC_AXES; k++) al->Pc[j][k] = J[k][order[j]] * sw[k] / s[j];
    }
    for (int i = 0; i < n; i++) {
        float a = 0.0f;
        for (int j = 0; j < r; j++) a += al->s2[j] * al->V[i][j] * al->V[i][j];
        al->svnorm[i] = fm_sqrtf(a);
    }
    /* c_pref = Pc B f_pref; M = V Pc; f0 = f_pref - M B f_pref */
    float bfp[ALLOC_AXES];
    for (int k = 0; k < ALLOC_AXES; k++) {
        float a = 0.0f;
        for (int i = 0; i < n; i++) a += al->B[k][i] * al->f_pref[i];
        bfp[k] = a;
    }
    for (int j = 0; j < r; j++) {
        float a = 0.0f;
        for (int k = 0; k < ALLOC_AXES; k++) a += al->Pc[j][k] * bfp[k];
        al->c_pref[j] = a;
    }
    for (int i = 0; i < n; i++) {
        float a0 = 0.0f;
        for (int k = 0; k < ALLOC_AXES; k++) {
            float a = 0.0f;
            for (int j = 0; j < r; j++) a += al->V[i][j] * al->Pc[j][k];
            al->M[i][k] = a;
        }
        for (int j = 0; j < r; j++) a0 += al->V[i][j] * al->c_pref[j];
        al->f0[i] = al->f_pref[i] - a0;
    }
    al->configured = 1;
    return 0;
}

void alloc_reset(alloc_t *al)
{
    al->have_prev = 0;
    al->prev_at_min = al->prev_at_max = 0;
}

/* Solve (L L^T) y = b(perm) and scatter: w[perm[a]] = y[a]. */
static void chol_solve_perm(const float L[R_MAX][R_MAX], const int perm[R_MAX], int r,
                            const float b[R_MAX], float w[R_MAX])
{
    float y[R_MAX];
    for (int a = 0; a < r; a++) {
        float t = b[perm[a]];
        for (int c = 0; c < a; c++) t -= L[a][c] * y[c];
        y[a] = t / L[a][a];
    }
    for (int a = r - 1; a >= 0; a--) {
        float t = y[a];
        for (int c = a + 1; c < r; c++) t -= L[c][a] * y[c];
        y[a] = t / L[a][a];
    }
    for (int a = 0; a < r; a++) w[perm[a]] = y[a];
}

/* Result of one face solve. */
typedef struct {
    int full_rank;          /* the face meets the (reduced) wrench: g1 == 0 */
    float g1[AR_MAX_ROTORS];/* primary gradient, rotors in W */
    float gtol[AR_MAX_ROTORS];/* |g1| below this: primary indifferent (a tie) */
    float s2[AR_MAX_ROTORS];/* secondary multiplier, rotors in W */
} face_mult_t;

/* The exact lexicographic optimum on the face "rotors in wmask held at x[i]":
 * fills xh[i] for free rotors (copies x for held ones) and the multipliers. */
static inline void face_solve_r(const alloc_t *al, const float c[R_MAX], uint16_t wmask,
                                const float *x, float *xh, face_mult_t *fm, const int r)
{
    const int n = al->n;
    float cF[R_MAX], G[R_MAX][R_MAX];
    int nw = 0;
    for (int j = 0; j < r; j++) cF[j] = c[j];
    for (int i = 0; i < n; i++) {
        if (!(wmask >> i & 1u)) continue;
        nw++;
        for (int j = 0; j < r; j++) cF[j] -= al->V[i][j] * x[i];
    }
    /* G = V_F^T V_F, summed over the smaller of W and F (V^T V = I) */
    const int use_w = nw <= n - nw;
    for (int a = 0; a < r; a++)
        for (int b = 0; b <= a; b++) G[a][b] = (use_w && a == b) ? 1.0f : 0.0f;
    for (int i = 0; i < n; i++) {
        int in_w = (wmask >> i) & 1u;
        if (in_w != use_w) continue;
        const float *vi = al->V[i];
        if (use_w) {
            for (int a = 0; a < r; a++)
                for (int b = 0; b <= a; b++) G[a][b] -= vi[a] * vi[b];
        } else {
            for (int a = 0; a < r; a++)
                for (int b = 0; b <= a; b++) G[a][b] += vi[a] * vi[b];
        }
    }
    for (int a = 0; a < r; a++)
        for (int b = a + 1; b < r; b++) G[a][b] = G[b][a];

    /* pivoted Cholesky G(perm, perm) = L L^T, stopping at rank k */
    int perm[R_MAX] = {0, 1, 2, 3, 4, 5};
    float L[R_MAX][R_MAX], diag[R_MAX];
    for (int a = 0; a < r; a++) { perm[a] = a; diag[a] = G[a][a]; }
    int k = 0;
    float dmin = 1.0f;
    for (; k < r; k++) {
        int p = k;
        for (int q = k + 1; q < r; q++)
            if (diag[q] > diag[p]) p = q;
        if (!(diag[p] > GRAM_PIVOT_TOL)) break;
        int tp = perm[k]; perm[k] = perm[p]; perm[p] = tp;
        float td = diag[k]; diag[k] = diag[p]; diag[p] = td;
        for (int t = 0; t < k; t++) { float tl = L[k][t]; L[k][t] = L[p][t]; L[p][t] = tl; }
        if (diag[k] < dmin) dmin = diag[k];
        float lkk = fm_sqrtf(diag[k]);
        L[k][k] = lkk;
        for (int q = k + 1; q < r; q++) {
            float a = G[perm[q]][perm[k]];
            for (int t = 0; t < k; t++) a -= L[q][t] * L[k][t];
            L[q][k] = a / lkk;
            diag[q] -= L[q][k] * L[q][k];
        }
    }

    float w[R_MAX] = {0}, eta[R_MAX] = {0};
    /* deficient faces: the QR of S G[:,P] and the trailing part d2[k..r-1] of
     * Q^T S cF, which is minus the weighted residual in Q's coordinates */
    float QA[R_MAX][R_MAX], d2[R_MAX];
    hh_t hq;
    if (k == r) {
        /* G w = cF exactly: the face meets the wrench */
        chol_solve_perm(L, perm, r, cF, w);
        for (int i = 0; i < n; i++) {
            if (wmask >> i & 1u) continue;
            float t = 0.0f;
            for (int j = 0; j < r; j++) t += al->V[i][j] * w[j];
            xh[i] = t;
        }
        if (dmin < REFINE_PIVOT) {
            /* A weak direction (pivot = squared distance d): w is large, and
             * x = V_F w carries a cancellation error ~eps |w| ~ eps |x| / sqrt d.
             * One refinement step on x itself, with the residual formed from V,
             * brings the wrench residual back to ~eps |x|. */
            float res[R_MAX] = {0}, dw[R_MAX];
            for (int j = 0; j < r; j++) res[j] = cF[j];
            for (int i = 0; i < n; i++) {
                if (wmask >> i & 1u) continue;
                for (int j = 0; j < r; j++) res[j] -= al->V[i][j] * xh[i];
            }
            chol_solve_perm(L, perm, r, res, dw);
            for (int i = 0; i < n; i++) {
                if (wmask >> i & 1u) continue;
                float t = 0.0f;
                for (int j = 0; j < r; j++) t += al->V[i][j] * dw[j];
                xh[i] += t;
            }
            for (int j = 0; j < r; j++) w[j] += dw[j];
        }
        for (int j = 0; j < r; j++) eta[j] = w[j];
        fm->full_rank = 1;
    } else {
        /* min || S (G[:,P] wp - cF) ||, P = perm[0..k-1], by Householder */
        float wp[R_MAX];
        for (int j = 0; j < r; j++) {
            for (int a = 0; a < k; a++) QA[j][a] = al->s[j] * G[j][perm[a]];
            d2[j] = al->s[j] * cF[j];
        }
        if (hh_qr(QA, r, k, &hq) == 0) {
            hh_apply_qt(QA, &hq, d2);
            hh_solve_r(QA, k, d2, wp);
        } else {
            for (int a = 0; a < k; a++) wp[a] = 0.0f;
            hq.k = 0;
            hq.m = r;
        }
        for (int a = 0; a < k; a++) w[perm[a]] = wp[a];
        for (int i = 0; i < n; i++) {
            if (wmask >> i & 1u) continue;
            float t = 0.0f;
            for (int j = 0; j < r; j++) t += al->V[i][j] * w[j];
            xh[i] = t;
        }
        if (hq.k == k && k > 0) {
            /* one refinement step on x, as for full faces: weighted residual
             * of the least-squares problem formed from V, corrected with the
             * same QR (the fitted part of the residual is what is reduced) */
            float res[R_MAX] = {0}, dwp[R_MAX];
            for (int j = 0; j < r; j++) res[j] = cF[j];
            for (int i = 0; i < n; i++) {
                if (wmask >> i & 1u) continue;
                for (int j = 0; j < r; j++) res[j] -= al->V[i][j] * xh[i];
            }
            for (int j = 0; j < r; j++) res[j] *= al->s[j];
            hh_apply_qt(QA, &hq, res);
            hh_solve_r(QA, k, res, dwp);
            for (int i = 0; i < n; i++) {
                if (wmask >> i & 1u) continue;
                float t = 0.0f;
                for (int a = 0; a < k; a++) t += al->V[i][perm[a]] * dwp[a];
                xh[i] += t;
            }
            for (int a = 0; a < k; a++) w[perm[a]] += dwp[a];
        }
        fm->full_rank = 0;
    }

    /* Multipliers. g1_i = (S V_i) . (S rho), with S rho formed as Q [0; -d2]:
     * its fitted components come out as exact zeros plus rounding of |d2|.
     * Forming rho as G w - c instead would carry the rounding of the heavily
     * weighted fitted components, ~eps s_max |c|, into g1 multiplied by s_max
     * again and swamp the sign. */
    int any_tie = fm->full_rank;
    if (!fm->full_rank) {
        float z[R_MAX], dn = 0.0f;
        for (int j = 0; j < r; j++) z[j] = 0.0f;
        for (int t = hq.k; t < r; t++) {
            z[t] = -d2[t];
            dn += d2[t] * d2[t];
        }
        dn = fm_sqrtf(dn);
        hh_apply_q(QA, &hq, z);
        for (int j = 0; j < r; j++) z[j] *= al->s[j];
        for (int i = 0; i < n; i++) {
            if (!(wmask >> i & 1u)) continue;
            const float *vi = al->V[i];
            float g = 0.0f;
            for (int j = 0; j < r; j++) g += vi[j] * z[j];
            fm->g1[i] = g;
            fm->gtol[i] = TIE_TOL * al->svnorm[i] * dn;
            if (fm_fabsf(g) <= fm->gtol[i]) any_tie = 1;
        }
    }
    if (any_tie && !fm->full_rank) {
        /* eta = w + N t minimising |S^-1 eta|, N = null(V_F): for each dropped
         * index d, n_d = e_d - e_P z_d with G_PP z_d = G_P,d */
        float Z[R_MAX][R_MAX], Nb[R_MAX][R_MAX], b2[R_MAX], tt[R_MAX];
        const int nd = r - k;
        for (int e = 0; e < nd; e++) {
            const int d = perm[k + e];
            float *z = Z[e];
            for (int a = 0; a < k; a++) {   /* L11 y = G[P][d] */
                float t = G[perm[a]][d];
                for (int q = 0; q < a; q++) t -= L[a][q] * z[q];
                z[a] = t / L[a][a];
            }
            for (int a = k - 1; a >= 0; a--) {   /* L11^T z = y */
                float t = z[a];
                for (int q = a + 1; q < k; q++) t -= L[q][a] * z[q];
                z[a] = t / L[a][a];
            }
            for (int j = 0; j < r; j++) Nb[j][e] = 0.0f;
            Nb[d][e] = 1.0f;
            for (int a = 0; a < k; a++) Nb[perm[a]][e] = -z[a];
        }
        for (int j = 0; j < r; j++) {
            const float si = 1.0f / al->s[j];
            for (int e = 0; e < nd; e++) Nb[j][e] *= si;
            b2[j] = -w[j] * si;
        }
        hh_t hn;
        if (hh_qr(Nb, r, nd, &hn) == 0) {
            hh_apply_qt(Nb, &hn, b2);
            hh_solve_r(Nb, nd, b2, tt);
        } else {
            for (int e = 0; e < nd; e++) tt[e] = 0.0f;
        }
        for (int j = 0; j < r; j++) eta[j] = w[j];
        for (int e = 0; e < nd; e++) {
            eta[perm[k + e]] += tt[e];
            for (int a = 0; a < k; a++) eta[perm[a]] -= Z[e][a] * tt[e];
        }
    }
    for (int i = 0; i < n; i++) {
        if (!(wmask >> i & 1u)) continue;
        const float *vi = al->V[i];
        xh[i] = x[i];
        if (fm->full_rank) {
            fm->g1[i] = 0.0f;
            fm->gtol[i] = 0.0f;
        }
        float e = 0.0f;
        if (any_tie)
            for (int j = 0; j < r; j++) e += vi[j] * eta[j];
        fm->s2[i] = x[i] - e;
    }
}

/* face_solve_r with the rank as a constant, so that the compiler unrolls the
 * short r-loops (the planar multirotors have r = 4, the omnidirectional 6). */
static void face_solve_r4(const alloc_t *al, const float c[R_MAX], uint16_t wmask,
                          const float *x, float *xh, face_mult_t *fm)
{
    face_solve_r(al, c, wmask, x, xh, fm, 4);
}
static void face_solve_r6(const alloc_t *al, const float c[R_MAX], uint16_t wmask,
                          const float *x, float *xh, face_mult_t *fm)
{
    face_solve_r(al, c, wmask, x, xh, fm, 6);
}
static void face_solve_any(const alloc_t *al, const float c[R_MAX], uint16_t wmask,
                           const float *x, float *xh, face_mult_t *fm)
{
    face_solve_r(al, c, wmask, x, xh, fm, al->r);
}
static void face_solve(const alloc_t *al, const float c[R_MAX], uint16_t wmask,
                       const float *x, float *xh, face_mult_t *fm)
{
    if (al->r == 4) face_solve_r4(al, c, wmask, x, xh, fm);
    else if (al->r == 6) face_solve_r6(al, c, wmask, x, xh, fm);
    else face_solve_any(al, c, wmask, x, xh, fm);
}

/* Reach of each axis within the bounds: sum_i min/max(B_ki f_min_i, B_ki f_max_i). */
static void update_reach(alloc_t *al, const float *f_min, const float *f_max)
{
    const int n = al->n;
    if (al->reach_valid) {
        int same = 1;
        for (int i = 0; i < n && same; i++)   /* == is fine: both are finite here */
            same = al->reach_fmin[i] == f_min[i] && al->reach_fmax[i] == f_max[i];
        if (same) return;
    }
    for (int k = 0; k < ALLOC_AXES; k++) {
        float lo = 0.0f, hi = 0.0f;
        for (int i = 0; i < n; i++) {
            float a = al->B[k][i] * f_min[i], b = al->B[k][i] * f_max[i];
            if (a <= b) { lo += a; hi += b; } else { lo += b; hi += a; }
        }
        al->reach_lo[k] = lo;
        al->reach_hi[k] = hi;
    }
    for (int i = 0; i < n; i++) {
        al->reach_fmin[i] = f_min[i];
        al->reach_fmax[i] = f_max[i];
    }
    al->reach_valid = 1;
}

static void finish(const alloc_t *al, const float v[ALLOC_AXES], alloc_result_t *out)
{
    const int n = al->n;
    const uint16_t wmask = out->at_min | out->at_max;
    float f[AR_MAX_ROTORS];
    for (int i = 0; i < n; i++) f[i] = out->f_n[i];
    uint8_t sat = 0;
    for (int k = 0; k < ALLOC_AXES; k++) {
        const float *bk = al->B[k];
        float a = 0.0f;
        for (int i = 0; i < n; i++) a += bk[i] * f[i];
        const float e = v[k] - a;
        out->wrench[k] = a;
        out->unmet[k] = e;
        if (wmask) {
            float thr = SAT_TOL * (al->reach_hi[k] - al->reach_lo[k]) + 1e-6f * fm_fabsf(v[k]) + 1e-9f;
            if (fm_fabsf(e) > thr) sat |= (uint8_t)ALLOC_AXIS_BIT(k);
        }
    }
    out->sat_axes = sat;
}

/* Safe output for bad input: the previous f clamped to the bounds (f_min when
 * there is none); with bad bounds the previous f as it was, or 0. */
static alloc_status_t fail_safe(const alloc_t *al, const float *f_min, const float *f_max,
                                int bounds_ok, alloc_status_t st, alloc_result_t *out)
{
    const int n = al->n;
    memset(out, 0, sizeof *out);
    for (int i = 0; i < n; i++) {
        float f;
        if (bounds_ok)
            f = al->have_prev ? clampf(al->prev_f[i], f_min[i], f_max[i]) : f_min[i];
        else
            f = al->have_prev ? al->prev_f[i] : 0.0f;
        out->f_n[i] = f;
    }
    for (int k = 0; k < ALLOC_AXES; k++) {
        float a = 0.0f;
        for (int i = 0; i < n; i++) a += al->B[k][i] * out->f_n[i];
        out->wrench[k] = a;
    }
    out->sat_axes = 0x3f;   /* freeze every integrator while the input is bad */
    out->status = st;
    return st;
}

/* One active-set run for the wanted wrench ve from the warm set (warm_min,
 * warm_max; both 0 = cold, from the fast path). Fills f_n, at_min, at_max,
 * iterations and status of *out. */
static alloc_status_t solve_pass(const alloc_t *al, const float ve[ALLOC_AXES], const float *f_min,
                                 const float *f_max, uint16_t warm_min, uint16_t warm_max,
                                 int max_iter, alloc_result_t *out)
{
    const int n = al->n, r = al->r;
    float l[AR_MAX_ROTORS], u[AR_MAX_ROTORS], tolf[AR_MAX_ROTORS];
    float x[AR_MAX_ROTORS] = {0}, xh[AR_MAX_ROTORS], range_max = 0.0f;
    uint16_t fixed = 0;
    for (int i = 0; i < n; i++) {
        l[i] = f_min[i] - al->f_pref[i];
        u[i] = f_max[i] - al->f_pref[i];
        float rg = f_max[i] - f_min[i];
        tolf[i] = FEAS_TOL * rg;
        if (rg > range_max) range_max = rg;
        if (!(rg > 0.0f)) fixed |= (uint16_t)(1u << i);
    }
    const float mult_tol = MULT_TOL * range_max + 1e-12f;

    uint16_t at_min, at_max;
    /* anti-cycling: a rotor released on a multiplier that the very next step
     * contradicts (it blocks at once, alpha = 0) was released on float noise;
     * it stays held for the rest of this call */
    uint16_t banned = 0;
    int last_rel = -1;
    /* and a working set seen twice at a feasible point means noise-level
     * secondary decisions are going round: from then on only primary
     * violations release (the primary optimum is kept exact) */
    uint32_t seen[ALLOC_SEEN_MAX];
    int n_seen = 0, no_stage2 = 0;
    int iter = 0, feasible = 1;
    alloc_status_t status = ALLOC_CAPPED;
    face_mult_t fm;
    float c[R_MAX];

    at_min = (uint16_t)((warm_min & ~fixed) | fixed);
    at_max = (uint16_t)(warm_max & ~fixed & ~warm_min);
    if (!(at_min | at_max)) {
        /* fast path: the unbounded optimum, one matrix-vector product */
        const float v0 = ve[0], v1 = ve[1], v2 = ve[2], v3 = ve[3], v4 = ve[4], v5 = ve[5];
        for (int i = 0; i < n; i++) {
            const float *mi = al->M[i];
            float a = al->f0[i] + mi[0] * v0 + mi[1] * v1 + mi[2] * v2 + mi[3] * v3 + mi[4] * v4 +
                      mi[5] * v5;
            const float xi = a - al->f_pref[i];
            xh[i] = xi;
            if (!(xi >= l[i] - tolf[i] && xi <= u[i] + tolf[i])) feasible = 0;
        }
        iter = 1;
        if (feasible) {
            for (int i = 0; i < n; i++) x[i] = clampf(xh[i], l[i], u[i]);
            status = ALLOC_OK;
            goto done;
        }
    }
    for (int j = 0; j < r; j++) {
        float a = -al->c_pref[j];
        for (int k = 0; k < ALLOC_AXES; k++) a += al->Pc[j][k] * ve[k];
        c[j] = a;
    }
    if (iter == 0) {   /* warm start: the previous face first */
        for (int i = 0; i < n; i++) x[i] = (at_max >> i & 1u) ? u[i] : l[i];
        face_solve(al, c, at_min | at_max, x, xh, &fm);
        iter = 1;
        feasible = 1;
        for (int i = 0; i < n; i++)
            if (!((at_min | at_max) >> i & 1u) &&
                !(xh[i] >= l[i] - tolf[i] && xh[i] <= u[i] + tolf[i]))
                feasible = 0;
    }
    /* a feasible start: the first face solution, clamped */
    for (int i = 0; i < n; i++) {
        const uint16_t bit = (uint16_t)(1u << i);
        if ((at_min | at_max) & bit) continue;
        if (xh[i] < l[i] - tolf[i]) { x[i] = l[i]; at_min |= bit; }
        else if (xh[i] > u[i] + tolf[i]) { x[i] = u[i]; at_max |= bit; }
        else x[i] = clampf(xh[i], l[i], u[i]);
    }

    for (;;) {
        if (feasible) {
            /* x is the face optimum: check the multipliers of the held rotors */
            const uint32_t key = (uint32_t)at_min | (uint32_t)at_max << 16;
            for (int q = 0; q < n_seen; q++)
                if (seen[q] == key) no_stage2 = 1;
            if (n_seen < ALLOC_SEEN_MAX) seen[n_seen++] = key;
            int rel1 = -1, rel2 = -1;
            float worst1 = 0.0f, worst2 = -mult_tol;
            const uint16_t wm = at_min | at_max;
            for (int i = 0; i < n; i++) {
                const uint16_t bit = (uint16_t)(1u << i);
                if (!(wm & bit) || ((fixed | banned) & bit)) continue;
                const float sgn = (at_min & bit) ? 1.0f : -1.0f;
                int tie = 1;
                if (!fm.full_rank) {
                    const float lam = sgn * fm.g1[i];
                    if (lam < -fm.gtol[i]) {
                        tie = 0;
                        float score = lam / (fm.gtol[i] + 1e-30f);
                        if (score < worst1) { worst1 = score; rel1 = i; }
                    } else if (lam > fm.gtol[i]) {
                        tie = 0;
                    }
                }
                if (tie && !no_stage2) {
                    const float lam2 = sgn * fm.s2[i];
                    if (lam2 < worst2) { worst2 = lam2; rel2 = i; }
                }
            }
            const int rel = rel1 >= 0 ? rel1 : rel2;
            if (rel < 0) { status = ALLOC_OK; break; }
            last_rel = rel;
            at_min &= (uint16_t)~(1u << rel);
            at_max &= (uint16_t)~(1u << rel);
        }
        if (iter >= max_iter) { status = ALLOC_CAPPED; break; }
        face_solve(al, c, at_min | at_max, x, xh, &fm);
        iter++;
        /* ratio test: step from x towards xh up to the first bound */
        float alpha = 1.0f;
        int block = -1, block_up = 0;
        for (int i = 0; i < n; i++) {
            if ((at_min | at_max) >> i & 1u) continue;
            const float d = xh[i] - x[i];
            if (xh[i] < l[i] - tolf[i]) {
                float a = (l[i] - x[i]) / d;
                if (a < alpha) { alpha = a; block = i; block_up = 0; }
            } else if (xh[i] > u[i] + tolf[i]) {
                float a = (u[i] - x[i]) / d;
                if (a < alpha) { alpha = a; block = i; block_up = 1; }
            }
        }
        if (block < 0) {
            last_rel = -1;
            for (int i = 0; i < n; i++) x[i] = clampf(xh[i], l[i], u[i]);
            feasible = 1;
            continue;
        }
        if (alpha < 0.0f) alpha = 0.0f;
        if (block == last_rel && alpha < 1e-6f) banned |= (uint16_t)(1u << block);
        last_rel = -1;
        for (int i = 0; i < n; i++) {
            if ((at_min | at_max) >> i & 1u) continue;
            x[i] = clampf(x[i] + alpha * (xh[i] - x[i]), l[i], u[i]);
        }
        if (block_up) { x[block] = u[block]; at_max |= (uint16_t)(1u << block); }
        else { x[block] = l[block]; at_min |= (uint16_t)(1u << block); }
        feasible = 0;
    }

done:
    for (int i = 0; i < n; i++) out->f_n[i] = clampf(al->f_pref[i] + x[i], f_min[i], f_max[i]);
    out->at_min = at_min;
    out->at_max = at_max;
    out->iterations = iter;
    out->status = status;
    return status;
}

alloc_status_t alloc_solve(alloc_t *al, const float v[ALLOC_AXES], const float *f_min,
                           const float *f_max, alloc_result_t *out)
{
    if (!al->configured) {
        memset(out, 0, sizeof *out);
        out->status = ALLOC_ERR_CONFIG;
        return ALLOC_ERR_CONFIG;
    }
    const int n = al->n;
    for (int i = 0; i < n; i++)
        if (!finite_f(f_min[i]) || !finite_f(f_max[i]) || !(f_min[i] >= 0.0f) ||
            !(f_min[i] <= f_max[i]))
            return fail_safe(al, f_min, f_max, 0, ALLOC_ERR_BOUNDS, out);
    for (int k = 0; k < ALLOC_AXES; k++)
        if (!finite_f(v[k])) return fail_safe(al, f_min, f_max, 1, ALLOC_ERR_INPUT, out);

    update_reach(al, f_min, f_max);
    float ve[ALLOC_AXES];
    for (int k = 0; k < ALLOC_AXES; k++)
        ve[k] = al->clip ? clampf(v[k], al->reach_lo[k], al->reach_hi[k]) : v[k];

    const uint16_t wmin = al->have_prev ? al->prev_at_min : 0;
    const uint16_t wmax = al->have_prev ? al->prev_at_max : 0;
    alloc_status_t status = solve_pass(al, ve, f_min, f_max, wmin, wmax, al->max_iter, out);
    for (int pass = 0; pass < al->desat_passes && al->clip && (out->at_min | out->at_max) &&
                       out->iterations < al->max_iter; pass++) {
        /* Desaturation pass: an axis left short keeps pulling on the others
         * in proportion to its miss; asking for just what it got (the clip
         * bounded the miss, this removes it) lets the higher-priority axes
         * take back what the weights had traded away. Warm: usually one face
         * solve. */
        int changed = 0;
        float got[ALLOC_AXES], top = 0.0f;
        uint8_t missed = 0;
        for (int k = 0; k < ALLOC_AXES; k++) {
            float a = 0.0f;
            for (int i = 0; i < n; i++) a += al->B[k][i] * out->f_n[i];
            got[k] = a;
            const float thr = DESAT_TOL * (al->reach_hi[k] - al->reach_lo[k]) + 1e-9f;
            if (fm_fabsf(ve[k] - a) > thr) {
                missed |= (uint8_t)(1u << k);
                if (al->prio[k] > top) top = al->prio[k];
            }
        }
        /* relax only the missed axes of lower priority than the top missed
         * one, and only while that one misses by more than DESAT_TRIGGER */
        int trigger = 0;
        for (int k = 0; k < ALLOC_AXES; k++)
            if ((missed >> k & 1u) && al->prio[k] == top &&
                fm_fabsf(ve[k] - got[k]) > DESAT_TRIGGER * (al->reach_hi[k] - al->reach_lo[k]))
                trigger = 1;
        if (trigger)
            for (int k = 0; k < ALLOC_AXES; k++)
                if ((missed >> k & 1u) && al->prio[k] < top) { ve[k] = got[k]; changed = 1; }
        if (changed) {
            alloc_result_t o2;
            const int used = out->iterations;
            alloc_status_t st2 = solve_pass(al, ve, f_min, f_max, out->at_min, out->at_max,
                                            al->max_iter - used, &o2);
            if (st2 != ALLOC_OK) {   /* out of budget: keep the finished pass */
                out->iterations = used + o2.iterations;
                break;
            }
            *out = o2;
            out->iterations += used;
            out->status = status;
        } else {
            break;
        }
    }
    finish(al, v, out);
    al->prev_at_min = out->at_min;
    al->prev_at_max = out->at_max;
    for (int i = 0; i < n; i++) al->prev_f[i] = out->f_n[i];
    al->have_prev = 1;
    return status;
}

int alloc_rank_report(const float B[ALLOC_AXES][AR_MAX_ROTORS], int n, float rel_tol,
                      alloc_rank_t *out)
{
    memset(out, 0, sizeof *out);
    if (n < 1 || n > AR_MAX_ROTORS || !(rel_tol >= 0.0f)) return -1;
    if (rel_tol == 0.0f) rel_tol = 1e-5f;
    float Y[AR_MAX_ROTORS][R_MAX], J[R_MAX][R_MAX], s[R_MAX];
    int order[R_MAX];
    for (int i = 0; i < n; i++)
        for (int k = 0; k < ALLOC_AXES; k++) {
            if (!fm_isfinitef(B[k][i])) return -1;
            Y[i][k] = B[k][i];
        }
    jacobi_columns(Y, n, J);
    column_order(Y, n, s, order);
    int r = 0;
    while (r < R_MAX && s[0] > 0.0f && s[r] > rel_tol * s[0]) r++;
    out->rank = r;
    for (int j = 0; j < R_MAX; j++) {
        out->sigma[j] = s[j];
        /* B = J S V^T: the left singular vectors are J's columns */
        for (int k = 0; k < ALLOC_AXES; k++) out->basis[j][k] = J[k][order[j]];
    }
    for (int k = 0; k < ALLOC_AXES; k++) {
        float a = 0.0f;
        for (int j = r; j < R_MAX; j++) a += out->basis[j][k] * out->basis[j][k];
        if (a > 0.5f) out->uncontrollable_axes |= (uint8_t)(1u << k);
    }
    return r;
}
