/* mixer/alloc.c - bounded wrench allocation by an exact lexicographic active-set
 * method (problem, weights, levels and clipping: see alloc.h).
 *
 * Levels and coordinates. The axes are grouped into priority levels (one level
 * for the raw problem). For each level l the SVD of its weighted rows,
 * W_l^1/2 B_l = U_l S_l V_l^T, gives r_l rows a with J_l = sum_a s_a^2 (V_a . x -
 * c_a)^2 + const, x = f - f_pref; the rows of one level are orthonormal over
 * the rotors. The problem is: minimise J_0, then J_1 among its minimisers, ...,
 * then ||x||^2, over l <= x <= u. With one level this is the primary/secondary
 * pair of alloc.h. The p <= 6 level rows are stacked level by level (p = 4 for
 * planar multirotors: roll/pitch 2, yaw 1, thrust 1).
 *
 * Face solve. With a working set W held at its bounds and F the free rest,
 * the free rows V_F^T (p x |F|) are factorised as L Q, rows taken level by
 * level and, within a level, largest remaining first: a row is accepted (its
 * target is met) unless it lies within REACH_TOL (squared distance) of the
 * earlier rows, or within the rounding accumulated so far - then it is
 * dependent (out of the face's reach once the earlier rows are met). In the
 * coordinates u of the orthonormal basis Q, a level without dependent rows is
 * met by forward substitution; a level with dependent rows solves its small
 * weighted least-squares problem min ||S (T u - t)|| (T: its rows of L on its
 * own pivots; Householder QR, so the weights' spread is not squared; a level
 * with no pivot of its own just keeps its residual). x_F = Q^T u lies in the
 * span of the accepted rows: it is the least-norm point, the last level.
 * "Simple" faces (every level met, or without a pivot of its own: the usual
 * case) need only one triangular sweep.
 *
 * Factorisation. From the Gram V_F^T V_F, summed over the smaller of F and W
 * (Gfull - V_W^T V_W), by a Cholesky pivoted within levels, when that is safe:
 * every pivot >= GRAM_SAFE and the rows beyond the face's rank (|F|) dependent
 * by structure; x_F = V_F w with L^T w = u. Otherwise by modified
 * Gram-Schmidt on the rows with norm downdating and one re-orthogonalisation
 * where cancellation shows ("twice is enough"), which does not square the
 * conditioning (the omnicopter's yaw row lies at distance ~5e-3 from its
 * roll/pitch rows). The factorisation depends on the held set only and is
 * kept in an LRU cache of ALLOC_FACE_CACHE faces: a face met again (the next
 * iteration, or the next call of a slowly moving demand) costs only the solve.
 *
 * Multipliers (lexicographic: the limit of J_0 + eps J_1 + eps^2 J_2 + ... as
 * eps -> 0). For a rotor i at a bound the first level whose multiplier is
 * clearly nonzero decides. A level can only decide if it leaves a residual
 * (dependent rows, residual above the rounding floor of its targets); its
 * multiplier is lambda_i = V_i . z with z = the level's weighted residual
 * S^2 e on its own rows and, on the rows of the levels above, the
 * multipliers mu of their equalities, found by back substitution through the
 * levels (mu: the least-S^-1-norm solution within a level that has dependent
 * rows). The weighted residual is formed from the QR's trailing coordinates
 * (or directly, for a level without pivots), never as a difference of large
 * fitted terms. The last level (least norm) gives lambda_i = x_i + V_i . z.
 * For a one-row deciding level (yaw, thrust) z depends on the face alone up
 * to the level's scalar residual om, so that direction is kept with the face
 * (zeta), and with it each held rotor's multiplier over its tie tolerance per
 * unit om (zrat): the check of that level is then one comparison per rotor.
 * On a simple Gram face without one-pivot levels the least-norm z is -w of
 * the solve. A level with one pivot and dependent rows (roll/pitch meeting
 * one of its rows) keeps its least-squares weights with the face, so the
 * face stays "simple" (one triangular sweep).
 * A rotor whose multiplier has the wrong sign is released, the highest level
 * first, the clearest violation; when every candidate violates at a level
 * (its residual has just changed sign) the lower levels choose among them.
 * Blocked steps add the first bound hit. The objective never increases along
 * the iterates (lexicographically), so the current iterate is the best so far.
 *
 * Warm start and the per-call cap. A call starts from the previous call's
 * working set and output (clamped to the new bounds: feasible) and takes an
 * ordinary ratio-test step towards that face's new optimum, so a call capped
 * by max_iter returns a feasible point and the next call goes on by descent
 * steps (for a fixed demand J never grows from call to call). count_factor
 * makes a factorisation (a face not in the cache) count as a face solve, so
 * max_iter = 1 bounds a call to one factorisation or one face solve and its
 * multiplier check; count_factor 2 also splits an unsafe Gram try from the
 * orthogonalisation that follows (ALLOC_RT_* in alloc.h).
 *
 * Float32 guards: a rotor released on a multiplier that the next step
 * contradicts at once is held for the rest of the call; a working set met
 * twice stops least-norm (tie) releases; when the final face meets every level
 * up to rounding but has dependent rows, its solution is recomputed jointly
 * (all rows as one level, largest first): backward stable, where the level
 * order would carry an upper level's rounding, amplified by a row met at a
 * small distance, into a lower dependent row (polish_met).
 *
 * Cost is kept low for the Cortex-M4: the fast path first (with new bounds
 * and nothing held it is tried on the unclipped demand, and when that
 * attains v the per-axis reach is not needed), what depends on the bounds
 * alone cached until a bound changes, lists of the free and held rotors per
 * face, the p = 4 kernels written out (same operations in the same order as
 * the loops, so the bits agree), rotor-outer sums with the six axes in
 * registers, level decisions only at a feasible face optimum;
 * tests/bench/alloc_m4 counts the instructions (profiled there with QEMU's
 * translation-block trace: the cost is spread thin, no kernel above ~15 %). */
#include "mixer/alloc.h"

#include <float.h>
#include <string.h>
#include "model/fmath.h"

#define R_MAX ALLOC_AXES

/* Tolerances (float32, relative). */
#define SVD_RANK_TOL 1e-5f     /* singular value <= this * the level's s_max counts as zero */
#define REACH_TOL 1e-10f      /* squared distance of a row from the earlier rows on the
                                  face (V scale 1): below, out of the face's reach */
#define ROUND_TOL 8e-6f        /* ... and below (this * amplification so far)^2 it is
                                  rounding (64 float eps) */
#define GRAM_SAFE 0.1f        /* smallest pivot (squared distance) of the Gram factorisation */
#define TIE_TOL 1e-5f          /* |lambda_i| <= this * |S V_i| |S^-1 z|: level indifferent */
#define RES_FLOOR 1e-5f        /* level residual below this * its targets' size: met */
#define MULT_TOL 1e-6f         /* least-norm multiplier noise, times the largest bound range */
#define FEAS_TOL 1e-6f         /* bound slack accepted (and clamped), times the range */
#define ALLOC_SEEN_MAX 32      /* working sets remembered for cycle detection */
#define SAT_TOL 1e-4f          /* unmet part above this * axis reach: saturated */
#define REFINE_TOL 1e-3f       /* ... and below this * the same scale: worth one refinement */
#define ATTAIN_TOL 1e-6f       /* v attained: |v - B f|_k below this * (|v_k| + sum_i |B_ki| max f_max) */

/* Every rotor, in order: the free list of the all-free face. */
_Static_assert(AR_MAX_ROTORS <= 16, "held sets are 16-bit masks");
static const uint8_t alloc_all_rotors[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};

/* Normalised default priorities fx fy fz tx ty tz (see alloc.h). */
static const float alloc_default_prio[ALLOC_AXES] = {1.0f, 1.0f, 1.0f, 1e4f, 1e4f, 1e2f};

/* |x| as one instruction (vabs; exact, so host and target agree) */
static inline float absf(float x) { return __builtin_fabsf(x); }

/* Short row-space kernels with the planar multirotors' p = 4 written out (the
 * loop is kept for other p; the same operations in the same order, so the
 * bits agree either way). */
static inline float dot_p(const float *a, const float *b, int p)
{
    if (p == 4) return ((a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]) + a[3] * b[3];
    float t = 0.0f;
    for (int k = 0; k < p; k++) t += a[k] * b[k];
    return t;
}
/* t0 + a . b, summed left to right */
static inline float dot_acc_p(float t0, const float *a, const float *b, int p)
{
    if (p == 4) return (((t0 + a[0] * b[0]) + a[1] * b[1]) + a[2] * b[2]) + a[3] * b[3];
    float t = t0;
    for (int k = 0; k < p; k++) t += a[k] * b[k];
    return t;
}
/* t0 - a . b, subtracted left to right: dot_acc_p(t0, a, -b) bit for bit */
static inline float dot_sub_p(float t0, const float *a, const float *b, int p)
{
    if (p == 4) return (((t0 - a[0] * b[0]) - a[1] * b[1]) - a[2] * b[2]) - a[3] * b[3];
    float t = t0;
    for (int k = 0; k < p; k++) t -= a[k] * b[k];
    return t;
}
/* y = x (p = 4 as four moves: a loop of a runtime length becomes a memcpy call) */
static inline void copy_p(float *y, const float *x, int p)
{
    if (p == 4) {
        y[0] = x[0];
        y[1] = x[1];
        y[2] = x[2];
        y[3] = x[3];
        return;
    }
    for (int k = 0; k < p; k++) y[k] = x[k];
}
/* y -= x s */
static inline void sub_scaled_p(float *y, const float *x, float s, int p)
{
    if (p == 4) {
        y[0] -= x[0] * s;
        y[1] -= x[1] * s;
        y[2] -= x[2] * s;
        y[3] -= x[3] * s;
        return;
    }
    for (int k = 0; k < p; k++) y[k] -= x[k] * s;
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

/* Householder QR, in place, of the m x k block of A at rows/columns o..: R on
 * and above the block's diagonal, the reflector tails below it, their heads in
 * v0[o + j] and scales in beta[o + j] (H_j = I - beta u u^T, u = (v0, tail)).
 * The blocks of different levels do not overlap, so one matrix holds them all.
 * The block must have full column rank (true for T: lower trapezoidal with a
 * nonzero diagonal). */
static void hh_qr_blk(float A[R_MAX][R_MAX], int o, int m, int k, float *v0, float *beta)
{
    for (int j = o; j < o + k; j++) {
        float nrm2 = 0.0f;
        for (int i = j; i < o + m; i++) nrm2 += A[i][j] * A[i][j];
        const float nrm = fm_sqrtf(nrm2);
        const float alpha = A[j][j] > 0.0f ? -nrm : nrm;   /* no cancellation in v */
        const float vh = A[j][j] - alpha;
        const float utu = vh * vh + (nrm2 - A[j][j] * A[j][j]);
        const float b = utu > 0.0f ? 2.0f / utu : 0.0f;
        for (int c = j + 1; c < o + k; c++) {
            float d = vh * A[j][c];
            for (int i = j + 1; i < o + m; i++) d += A[i][j] * A[i][c];
            d *= b;
            A[j][c] -= d * vh;
            for (int i = j + 1; i < o + m; i++) A[i][c] -= d * A[i][j];
        }
        A[j][j] = alpha;
        v0[j] = vh;
        beta[j] = b;
    }
}

/* y <- Q^T y (qt = 1) or y <- Q y (qt = 0) on the block's rows o..o+m-1 */
static void hh_apply_blk(const float A[R_MAX][R_MAX], int o, int m, int k, const float *v0,
                         const float *beta, float *y, int qt)
{
    for (int t = 0; t < k; t++) {
        const int j = qt ? o + t : o + k - 1 - t;
        float d = v0[j] * y[j];
        for (int i = j + 1; i < o + m; i++) d += A[i][j] * y[i];
        d *= beta[j];
        y[j] -= d * v0[j];
        for (int i = j + 1; i < o + m; i++) y[i] -= d * A[i][j];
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

/* ---- faces: factorisation (cached), solve, multipliers ---- */

/* Orthonormal basis Q of the free rotors' level rows V_F^T, rows taken level by
 * level (largest remaining norm first within a level), by modified
 * Gram-Schmidt with one re-orthogonalisation of each accepted row: V_F^T = L Q
 * on the accepted rows, dependent rows keep their projections in L. Unlike a
 * Cholesky of the Gram V_F^T V_F this does not square the conditioning: a row
 * barely reached (distance d) costs eps / d, not eps / d^2, in what follows.
 * Then the QR of the levels with dependent rows (see the file comment). */
/* Level l of a face factorised: its pivots took positions s0..k-1 of s0..s1
 * (rows perm[]); the rest are dependent positions (no pivot, a zero column).
 * Counts them into *n_dep. A level with one pivot and dependent rows (the
 * roll/pitch level meeting one of its two rows) keeps its least-squares
 * solution as weights: with h_q = s_q L[q][s0] (the single column of S T),
 * u_s0 = sum_q ow_q a_q, ow = S h / h.h, residual S a - h u_s0 (oh = h); the
 * face stays simple (one sweep). A level with more pivots and dependent rows
 * makes it not simple (its Householder QR at each use). */
static inline void level_close(const alloc_t *al, alloc_face_t *fc, int l, int s0, int s1, int k,
                               int p, const int *perm, int *n_dep, int *simple)
{
    fc->nacc[l] = (uint8_t)(k - s0);
    *n_dep += s1 - k;
    if (k > s0 + 1 && k < s1) *simple = 0;
    for (int q = k; q < s1; q++) {
        fc->dinv[q] = 0.0f;
        fc->L[q][q] = 0.0f;
        for (int t = q + 1; t < p; t++) fc->L[t][q] = 0.0f;
    }
    if (k == s0 + 1 && k < s1) {
        float hh = 0.0f;
        for (int q = s0; q < s1; q++) {
            fc->oh[q] = al->s[perm[q]] * fc->L[q][s0];
            hh += fc->oh[q] * fc->oh[q];
        }
        for (int q = s0; q < s1; q++) {
            fc->ow[q] = al->s[perm[q]] * fc->oh[q] / hh;
            fc->opl |= (uint8_t)(1u << q);
            fc->olev[q] = (uint8_t)s0;
        }
        fc->oend |= (uint8_t)(1u << (s1 - 1));
    }
}

/* Every level closed: the face's summary (dmin: its smallest pivot). */
static inline void face_close(const alloc_t *al, alloc_face_t *fc, float dmin, int n_dep, int simple,
                              const int *perm, int p)
{
    fc->amp = 1.0f / dmin;
    fc->n_dep = (uint8_t)n_dep;
    fc->simple = (uint8_t)simple;
    for (int a = 0; a < p; a++) {
        fc->perm[a] = (uint8_t)perm[a];
        fc->sdep[a] = fc->dinv[a] == 0.0f ? al->s[perm[a]] : 0.0f;
    }
}

/* The same factorisation from the Gram G = V_F^T V_F of the free rows (summed
 * over the smaller of the free and held sets: G = Gfull - V_W^T V_W), by a
 * Cholesky pivoted within levels: ~4x cheaper than the orthogonalisation,
 * but it squares the conditioning, and a row's remaining squared distance is
 * only known to ~eps there. So it is used only where that cannot matter:
 * every accepted pivot (squared distance) >= GRAM_SAFE, and rows beyond the
 * face's rank (the number of free rotors) dependent by structure. Returns 0
 * (use face_factor_p's orthogonalisation) otherwise. x_F = V_F w, L^T w = u. */
static inline int gram_factor_p(const alloc_t *al, alloc_face_t *fc,
                                                         const int p)
{
    const int m = fc->m, nh = fc->nh;
    float G[R_MAX][R_MAX], diag[R_MAX];
    int perm[R_MAX];
    const int use_w = nh < m;
    const uint8_t *lst = use_w ? fc->hl : fc->fl;
    const int nl = use_w ? nh : m;
    if (use_w) memcpy(G, al->Gfull, sizeof G);
    else memset(G, 0, sizeof G);
    for (int q = 0; q < nl; q++) {
        const float *vi = al->V[lst[q]];
        if (p == 4) {   /* the lower triangle written out; a - x*y == a + (-x)*y */
            const float sg = use_w ? -1.0f : 1.0f;
            const float v0 = vi[0], v1 = vi[1], v2 = vi[2], v3 = vi[3];
            const float w0 = sg * v0, w1 = sg * v1, w2 = sg * v2, w3 = sg * v3;
            G[0][0] += w0 * v0;
            G[1][0] += w1 * v0; G[1][1] += w1 * v1;
            G[2][0] += w2 * v0; G[2][1] += w2 * v1; G[2][2] += w2 * v2;
            G[3][0] += w3 * v0; G[3][1] += w3 * v1; G[3][2] += w3 * v2; G[3][3] += w3 * v3;
        } else if (use_w) {
            for (int a = 0; a < p; a++)
                for (int b = 0; b <= a; b++) G[a][b] -= vi[a] * vi[b];
        } else {
            for (int a = 0; a < p; a++)
                for (int b = 0; b <= a; b++) G[a][b] += vi[a] * vi[b];
        }
    }
    for (int a = 0; a < p; a++) {
        perm[a] = a;
        diag[a] = G[a][a];
        for (int b = 0; b < a; b++) G[b][a] = G[a][b];   /* both triangles: no branch below */
    }
    float dmin = 1.0f;
    int acc = 0, simple = 1, n_dep = 0;
    for (int l = 0; l < al->n_lev; l++) {
        const int s0 = al->lev_start[l], s1 = al->lev_start[l + 1];
        int k = s0;
        for (; k < s1 && acc < m; k++) {
            int best = k;
            for (int t = k + 1; t < s1; t++)
                if (diag[t] > diag[best]) best = t;
            if (!(diag[best] >= GRAM_SAFE)) return 0;
            int tp = perm[k]; perm[k] = perm[best]; perm[best] = tp;
            float td = diag[k]; diag[k] = diag[best]; diag[best] = td;
            for (int t = 0; t < k; t++) { float tl = fc->L[k][t]; fc->L[k][t] = fc->L[best][t]; fc->L[best][t] = tl; }
            const float lkk = fm_sqrtf(diag[k]), inv = 1.0f / lkk;
            fc->L[k][k] = lkk;
            fc->dinv[k] = inv;
            if (lkk < dmin) dmin = lkk;
            for (int q = k + 1; q < p; q++) {
                float g = G[perm[q]][perm[k]];
                for (int t = 0; t < k; t++) g -= fc->L[q][t] * fc->L[k][t];
                g *= inv;
                fc->L[q][k] = g;
                diag[q] -= g * g;
            }
            acc++;
        }
        level_close(al, fc, l, s0, s1, k, p, perm, &n_dep, &simple);
    }
    face_close(al, fc, dmin, n_dep, simple, perm, p);
    fc->gram = 1;
    return 1;
}

/* How a face is factorised: from the Gram where that is safe, else by
 * orthogonalisation (FACT_AUTO); the Gram try alone (FACT_GRAM: returns 0 when
 * it is unsafe, fc then holds nothing); the orthogonalisation alone. */
enum { FACT_AUTO, FACT_GRAM, FACT_ORTH };

static int face_factor_p(const alloc_t *al, uint16_t wmask,
                                                          int joint, int how, alloc_face_t *fc, const int p)
{
    const int n = al->n;
    float Wr[R_MAX][AR_MAX_ROTORS], Q[R_MAX][AR_MAX_ROTORS], nr2[R_MAX], nr0[R_MAX];
    int m = 0, nh = 0, perm[R_MAX];
    for (int i = 0; i < n; i++) {
        if (!((wmask >> i) & 1u)) fc->fl[m++] = (uint8_t)i;
        else fc->hl[nh++] = (uint8_t)i;
    }
    fc->m = (uint8_t)m;
    fc->nh = (uint8_t)nh;
    fc->key = wmask;
    memset(fc->zlev, 0xff, sizeof fc->zlev);
    fc->zready = 0;
    fc->opl = fc->oend = 0;
    if (!joint && how != FACT_ORTH && gram_factor_p(al, fc, p)) return 1;
    if (how == FACT_GRAM) return 0;
    fc->gram = 0;
    for (int a = 0; a < p; a++) {
        perm[a] = a;
        float nr = 0.0f;
        for (int j = 0; j < m; j++) {
            const float w = al->V[fc->fl[j]][a];
            Wr[a][j] = w;
            nr += w * w;
        }
        nr2[a] = nr0[a] = nr;
    }
    float dmin = 1.0f;
    int simple = 1;
    const int n_grp = joint ? 1 : al->n_lev;
    int n_dep = 0;
    for (int l = 0; l < n_grp; l++) {
        const int s0 = joint ? 0 : al->lev_start[l], s1 = joint ? p : al->lev_start[l + 1];
        int k = s0;
        for (; k < s1; k++) {
            /* the largest remaining row of the level (norms downdated; a
             * norm downdated below 1e-3 of its start has lost its digits to
             * the cancellation, so it is summed again from the projected
             * row: a squared distance of ~1e-8 is not resolved by 0.65 -
             * 0.65, and the row would be taken as out of reach) */
            const float na = ROUND_TOL / dmin, floor2 = na * na > REACH_TOL ? na * na : REACH_TOL;
            int best = -1;
            float bn = floor2;
            for (int t = k; t < s1; t++) {
                const int a = perm[t];
                if (nr2[a] <= 1e-3f * nr0[a]) {
                    float nr = 0.0f;
                    for (int j = 0; j < m; j++) nr += Wr[a][j] * Wr[a][j];
                    nr2[a] = nr;
                }
                if (nr2[a] > bn) { bn = nr2[a]; best = t; }
            }
            if (best < 0) break;
            int tp = perm[k]; perm[k] = perm[best]; perm[best] = tp;
            for (int t = 0; t < k; t++) { float tl = fc->L[k][t]; fc->L[k][t] = fc->L[best][t]; fc->L[best][t] = tl; }
            float *wa = Wr[perm[k]];
            if (bn < 0.25f * nr0[perm[k]]) {
                /* cancellation: one re-orthogonalisation ("twice is enough") */
                for (int t = 0; t < k; t++) {
                    if (fc->dinv[t] == 0.0f) continue;
                    float h = 0.0f;
                    for (int j = 0; j < m; j++) h += Q[t][j] * wa[j];
                    for (int j = 0; j < m; j++) wa[j] -= h * Q[t][j];
                    fc->L[k][t] += h;
                }
            }
            float nr = 0.0f;
            for (int j = 0; j < m; j++) nr += wa[j] * wa[j];
            if (!(nr > floor2)) break;   /* only rounding had lifted it */
            const float nrm = fm_sqrtf(nr), inv = 1.0f / nrm;
            fc->L[k][k] = nrm;
            fc->dinv[k] = inv;
            if (nrm < dmin) dmin = nrm;
            for (int j = 0; j < m; j++) Q[k][j] = wa[j] * inv;
            for (int t = k + 1; t < p; t++) {   /* project the later rows */
                float *wb = Wr[perm[t]];
                float h = 0.0f;
                for (int j = 0; j < m; j++) h += Q[k][j] * wb[j];
                for (int j = 0; j < m; j++) wb[j] -= h * Q[k][j];
                fc->L[t][k] = h;
                nr2[perm[t]] -= h * h;
            }
        }
        level_close(al, fc, l, s0, s1, k, p, perm, &n_dep, &simple);
    }
    face_close(al, fc, dmin, n_dep, simple, perm, p);
    for (int a = 0; a < p; a++) {   /* (Q's rows exist at the pivots only) */
        if (fc->dinv[a] != 0.0f)
            for (int j = 0; j < m; j++) fc->Qt[fc->fl[j]][a] = Q[a][j];
        else
            for (int j = 0; j < m; j++) fc->Qt[fc->fl[j]][a] = 0.0f;
    }
    return 1;
}

static int face_factor(const alloc_t *al, uint16_t wmask, int joint, int how, alloc_face_t *fc)
{
    return face_factor_p(al, wmask, joint, how, fc, al->p);
}

/* The cached factorisation of the face with held set wmask (LRU), made the
 * way `how` says when it is not cached; NULL when FACT_GRAM finds the Gram
 * unsafe (the slot it used is then empty). */
static alloc_face_t *face_get(alloc_t *al, uint16_t wmask, int how)
{
    alloc_face_t *old = &al->face[0];
    for (int q = 0; q < ALLOC_FACE_CACHE; q++) {
        alloc_face_t *fc = &al->face[q];
        if (fc->age && fc->key == wmask) {
            if (fc->age != al->face_clock) fc->age = ++al->face_clock;
            if (al->face_clock == 255) {   /* renumber before the clock wraps */
                for (int t = 0; t < ALLOC_FACE_CACHE; t++)
                    if (al->face[t].age) al->face[t].age = (uint8_t)(al->face[t].age / 2 + 1);
                al->face_clock = 128;
                fc->age = al->face_clock;
            }
            return fc;
        }
        if (fc->age < old->age) old = fc;
    }
    if (!face_factor(al, wmask, 0, how, old)) {
        old->age = 0;
        return NULL;
    }
    old->age = ++al->face_clock;
    if (al->face_clock == 255) {
        for (int t = 0; t < ALLOC_FACE_CACHE; t++)
            if (al->face[t].age) al->face[t].age = (uint8_t)(al->face[t].age / 2 + 1);
        al->face_clock = 128;
        old->age = al->face_clock;
    }
    return old;
}

/* The face with held set wmask if it is in the cache (no factorisation), else NULL. */
static alloc_face_t *face_find(alloc_t *al, uint16_t wmask)
{
    for (int q = 0; q < ALLOC_FACE_CACHE; q++)
        if (al->face[q].age && al->face[q].key == wmask) return &al->face[q];
    return NULL;
}

/* Whether that face is cached with its zetas made (count_factor: ready for
 * a multiplier check within one unit of work). */
static int face_cached(alloc_t *al, uint16_t wmask)
{
    const alloc_face_t *fc = face_find(al, wmask);
    return fc && fc->zready;
}

/* count_factor: spend factorisation units on the face of wmask while *iter <
 * lim, one unit a factorisation with its zetas (count_factor 1) or, with
 * count_factor 2, a Gram try, where that was unsafe the orthogonalisation,
 * and then the zetas, one unit each (remembered for the next call: the
 * orthogonalisation is due, or the face is cached without its zetas).
 * Returns 1 when the face is ready. */
static void face_zetas(const alloc_t *al, alloc_face_t *fc);
static int factor_units(alloc_t *al, uint16_t wmask, int *iter, int lim)
{
    while (!face_cached(al, wmask)) {
        if (*iter >= lim) return 0;
        (*iter)++;
        alloc_face_t *fc = face_find(al, wmask);
        if (fc) {   /* orthogonalised in the last unit */
            face_zetas(al, fc);
        } else if (al->orth_due && al->orth_key == wmask) {
            face_get(al, wmask, FACT_ORTH);
            al->orth_due = 0;
        } else if ((fc = face_get(al, wmask, al->count_factor == 2 ? FACT_GRAM : FACT_AUTO))) {
            if (al->count_factor != 2) face_zetas(al, fc);
        } else {
            al->orth_key = wmask;
            al->orth_due = 1;
        }
    }
    return 1;
}

/* What a face solve leaves for the multipliers. */
typedef struct {
    alloc_face_t *fc;        /* non-const: level_judge keeps zeta in it */
    float u[R_MAX];          /* coordinates in the accepted basis, by position */
    float se[R_MAX];         /* S e (weighted residual / s) by position, levels with a residual */
    float wv[R_MAX];         /* Gram faces: x_F = V_F wv (by row) */
    float dn2[R_MAX];        /* ||S e||^2 per level */
    float xn2;               /* ||x||^2 at the face optimum */
    uint8_t dec;             /* bit l: level l leaves a residual above its floor */
    uint8_t leak_only;       /* every residual within the amplified rounding floor */
} face_ws_t;

/* Targets t (by position) -> u, and S e and ||S e||^2 per level. */
/* The Householder QR of S T for level l of a face (T: the level's rows of L
 * on its own pivots), for a level with both pivots and dependent rows: rare,
 * so made when needed rather than kept in the face cache. */
typedef struct {
    float H[R_MAX][R_MAX], v0[R_MAX], beta[R_MAX];
} level_qr_t;
static void level_qr(const alloc_t *al, const alloc_face_t *fc, int s0, int s1, int k, level_qr_t *q)
{
    for (int r = s0; r < s1; r++)
        for (int j = s0; j < k; j++) q->H[r][j] = al->s[fc->perm[r]] * fc->L[r][j];
    hh_qr_blk(q->H, s0, s1 - s0, k - s0, q->v0, q->beta);
}

/* The levels of a planar frame (roll/pitch 2 rows, yaw, thrust: p = 4) on a
 * face whose roll/pitch level, if it has one pivot, is the only such level:
 * the shape the written-out sweeps of face_forward and back_mu handle. */
static inline int planar_face(const alloc_t *al, const alloc_face_t *fc)
{
    return al->n_lev == 3 && al->lev_start[1] == 2 && al->lev_start[2] == 3 &&
           (fc->opl == 0 || fc->opl == 0x3);
}

static inline void face_forward(const alloc_t *al, const alloc_face_t *fc, const float *t_in,
                                                         float *u, float *se, float *dn2, const int p)
{
    float t[R_MAX], y[R_MAX];
    if (fc->simple) {
        /* every level met, without a pivot of its own, or with one pivot: one
         * triangular sweep (a dependent position has a zero column, so the
         * same sums give its residual; a one-pivot level's pivot waits, at 0,
         * for the level's last row, then takes its least-squares value) */
        const float (*L)[R_MAX] = fc->L;
        if (p == 4 && planar_face(al, fc)) {
            /* a planar frame's levels (roll/pitch, yaw, thrust) written out:
             * the loop below, position by position, in the same order */
            const float *di = fc->dinv, *sd = fc->sdep;
            float u0, u1, a0 = t_in[0], a1;
            if (fc->opl) {   /* roll/pitch meets one row: its least-squares pivot */
                a1 = t_in[1];
                u0 = fc->ow[0] * a0 + fc->ow[1] * a1;
                u1 = 0.0f;
                se[0] = fc->oh[0] * u0 - al->s[fc->perm[0]] * a0;
                se[1] = fc->oh[1] * u0 - al->s[fc->perm[1]] * a1;
            } else {
                u0 = a0 * di[0];
                se[0] = -sd[0] * a0;
                a1 = t_in[1] - L[1][0] * u0;
                u1 = a1 * di[1];
                se[1] = -sd[1] * a1;
            }
            const float a2 = (t_in[2] - L[2][0] * u0) - L[2][1] * u1, u2 = a2 * di[2];
            const float a3 = ((t_in[3] - L[3][0] * u0) - L[3][1] * u1) - L[3][2] * u2;
            u[0] = u0;
            u[1] = u1;
            u[2] = u2;
            u[3] = a3 * di[3];
            se[2] = -sd[2] * a2;
            se[3] = -sd[3] * a3;
            dn2[0] = se[0] * se[0] + se[1] * se[1];
            dn2[1] = se[2] * se[2];
            dn2[2] = se[3] * se[3];
            return;
        }
        float ap[R_MAX];   /* (zeroed: gcc cannot see that a one-pivot level fills it first) */
        ap[0] = ap[1] = ap[2] = ap[3] = ap[4] = ap[5] = 0.0f;
        for (int q = 0; q < p; q++) {
            float a = t_in[q];
            if (p == 4) {   /* written out: the same subtractions in the same order */
                if (q == 1) a -= L[1][0] * u[0];
                else if (q == 2) a = (a - L[2][0] * u[0]) - L[2][1] * u[1];
                else if (q == 3) a = ((a - L[3][0] * u[0]) - L[3][1] * u[1]) - L[3][2] * u[2];
            } else {
                for (int j = 0; j < q; j++) a -= L[q][j] * u[j];
            }
            /* (dinv is 0 at a dependent position, sdep 0 at a pivot) */
            u[q] = a * fc->dinv[q];
            se[q] = -fc->sdep[q] * a;
            if ((fc->opl >> q) & 1u) {
                ap[q] = a;
                u[q] = 0.0f;
                if ((fc->oend >> q) & 1u) {
                    const int s0 = fc->olev[q];
                    float u0 = 0.0f;
                    for (int r = s0; r <= q; r++) u0 += fc->ow[r] * ap[r];
                    u[s0] = u0;
                    for (int r = s0; r <= q; r++) se[r] = fc->oh[r] * u0 - al->s[fc->perm[r]] * ap[r];
                }
            }
        }
        dn2[0] = dn2[1] = dn2[2] = dn2[3] = dn2[4] = dn2[5] = 0.0f;   /* (R_MAX levels at most) */
        for (int q = 0; q < p; q++) dn2[al->lev_of[q]] += se[q] * se[q];
        return;
    }
    for (int l = 0; l < al->n_lev; l++) {
        const int s0 = al->lev_start[l], s1 = al->lev_start[l + 1], k = s0 + fc->nacc[l];
        for (int q = s0; q < s1; q++) {
            float a = t_in[q];
            for (int j = 0; j < s0; j++) a -= fc->L[q][j] * u[j];
            t[q] = a;
        }
        if (k == s1) {   /* met: forward substitution */
            for (int j = s0; j < s1; j++) {
                float a = t[j];
                for (int c = s0; c < j; c++) a -= fc->L[j][c] * u[c];
                u[j] = a * fc->dinv[j];
                se[j] = 0.0f;
            }
            dn2[l] = 0.0f;
            continue;
        }
        for (int q = s0; q < s1; q++) y[q] = al->s[fc->perm[q]] * t[q];
        level_qr_t qr;
        if (k > s0) {
            level_qr(al, fc, s0, s1, k, &qr);
            hh_apply_blk(qr.H, s0, s1 - s0, k - s0, qr.v0, qr.beta, y, 1);
            for (int j = k - 1; j >= s0; j--) {
                float a = y[j];
                for (int c = j + 1; c < k; c++) a -= qr.H[j][c] * u[c];
                u[j] = a / qr.H[j][j];
            }
        }
        float d2 = 0.0f;
        for (int q = s0; q < k; q++) y[q] = 0.0f;
        for (int q = k; q < s1; q++) { u[q] = 0.0f; d2 += y[q] * y[q]; }
        if (k > s0) hh_apply_blk(qr.H, s0, s1 - s0, k - s0, qr.v0, qr.beta, y, 0);
        for (int q = s0; q < s1; q++) se[q] = -y[q];
        dn2[l] = d2;
    }
}

/* The face optimum: xh[i] for the free rotors, and *ws. x: the held rotors'
 * values (their bounds); the free entries are not read. */
static void face_solve(const alloc_t *al, alloc_face_t *fc, const float c[R_MAX],
                                                       const float *x, float *xh, face_ws_t *ws,
                                                       const int p)
{
    float cF[R_MAX], t[R_MAX], xn2 = 0.0f;   /* (t: p entries) */
    float *dn2 = ws->dn2;
    copy_p(cF, c, p);
    for (int h = 0; h < fc->nh; h++) {
        const int i = fc->hl[h];
        const float *vi = al->V[i];
        const float xi = x[i];
        xn2 += xi * xi;
        sub_scaled_p(cF, vi, xi, p);
    }
    if (p == 4) {
        t[0] = cF[fc->perm[0]];
        t[1] = cF[fc->perm[1]];
        t[2] = cF[fc->perm[2]];
        t[3] = cF[fc->perm[3]];
    } else {
        for (int q = 0; q < p; q++) t[q] = cF[fc->perm[q]];
    }
    face_forward(al, fc, t, ws->u, ws->se, dn2, p);
    float *wv = ws->wv;
    if (fc->gram) {   /* L^T w = u (0 at a dependent position), w scattered to row order */
        float w[R_MAX];
        const float (*L)[R_MAX] = fc->L;
        const float *u = ws->u, *di = fc->dinv;
        if (p == 4) {
            w[3] = u[3] * di[3];
            w[2] = (u[2] - L[3][2] * w[3]) * di[2];
            w[1] = ((u[1] - L[2][1] * w[2]) - L[3][1] * w[3]) * di[1];
            w[0] = (((u[0] - L[1][0] * w[1]) - L[2][0] * w[2]) - L[3][0] * w[3]) * di[0];
        } else {
            for (int j = p - 1; j >= 0; j--) {
                float a = u[j];
                for (int q = j + 1; q < p; q++) a -= L[q][j] * w[q];
                w[j] = a * di[j];
            }
        }
        for (int q = 0; q < p; q++) wv[fc->perm[q]] = w[q];
    }
    const float *ui = fc->gram ? wv : ws->u;
    for (int j = 0; j < fc->m; j++) {
        const int i = fc->fl[j];
        const float a = dot_p(fc->gram ? al->V[i] : fc->Qt[i], ui, p);
        xh[i] = a;
        xn2 += a * a;
    }
    ws->xn2 = xn2;
    ws->fc = fc;
}

/* Which levels of a solved face can decide (for the multipliers, so only at a
 * feasible face optimum): a residual above the rounding of their targets
 * (|V_a . x| <= ||x||, the rows being unit vectors over the rotors); and
 * whether every residual might be that rounding amplified by 1 / (the
 * smallest distance at which a row is met), see polish_met. */
static void face_decide(const alloc_t *al, const float c[R_MAX], face_ws_t *ws, const int p)
{
    const alloc_face_t *fc = ws->fc;
    const float *dn2 = ws->dn2;
    const float xn = fm_sqrtf(ws->xn2);
    const float f2 = RES_FLOOR * RES_FLOOR, fa2 = f2 * fc->amp * fc->amp;
    uint8_t dec = 0, leak_only = 1;
    float sc = 0.0f;   /* the level's rounding scale of its targets, squared */
    for (int a = 0, l = 0; a < p; a++) {   /* rows level by level */
        const float m = al->s[a] * (absf(c[a]) + xn);
        sc += m * m;
        if (a + 1 == al->lev_start[l + 1]) {   /* level l's last row */
            if (dn2[l] > f2 * sc) dec |= (uint8_t)(1u << l);
            if (dn2[l] > fa2 * sc) leak_only = 0;
            sc = 0.0f;
            l++;
        }
    }
    ws->dec = dec;
    ws->leak_only = leak_only;
}

/* Multipliers of the equalities of levels l_top-1 .. 0 (z, by row) from the
 * gradient g (by position) that the level below puts on their pivots. */
static inline void back_mu(const alloc_t *al, const alloc_face_t *fc, int l_top, float *g,
                                                    float *z, const int p)
{
    float mu[R_MAX], zz[R_MAX];
    if (l_top == 0) return;   /* no level above: z is the caller's */
    if (fc->simple) {
        /* one upper-triangular sweep over the positions of the levels above
         * (mu = 0 at and below l_top, and at a dependent position: dinv 0) */
        const int st = al->lev_start[l_top];
        const float (*L)[R_MAX] = fc->L;
        if (p == 4 && l_top == 3 && planar_face(al, fc)) {
            /* a planar frame's least-norm level: the sweep below written out
             * (the same operations in the same order) */
            const float *di = fc->dinv;
            const float m3 = -g[3] * di[3];
            const float m2 = (-g[2] - L[3][2] * m3) * di[2];
            float m0, m1;
            if (fc->opl) {   /* roll/pitch with one pivot: mu = ow (-g) on both rows */
                const float a0 = (-g[0] - L[2][0] * m2) - L[3][0] * m3;   /* (mu_1 = 0 in the sweep) */
                m0 = fc->ow[0] * a0;
                m1 = fc->ow[1] * a0;
            } else {
                m1 = ((-g[1] - L[2][1] * m2) - L[3][1] * m3) * di[1];
                m0 = (((-g[0] - L[1][0] * m1) - L[2][0] * m2) - L[3][0] * m3) * di[0];
            }
            z[fc->perm[0]] = m0;
            z[fc->perm[1]] = m1;
            z[fc->perm[2]] = m2;
            z[fc->perm[3]] = m3;
            return;
        }
        mu[0] = mu[1] = mu[2] = mu[3] = mu[4] = mu[5] = 0.0f;
        for (int j = st - 1; j >= 0; j--) {
            float a = -g[j];
            if (p == 4) {   /* written out: the same subtractions in the same order */
                if (j == 2) a -= L[3][2] * mu[3];
                else if (j == 1) a = (a - L[2][1] * mu[2]) - L[3][1] * mu[3];
                else if (j == 0) a = ((a - L[1][0] * mu[1]) - L[2][0] * mu[2]) - L[3][0] * mu[3];
            } else {
                for (int q = j + 1; q < p; q++) a -= L[q][j] * mu[q];
            }
            mu[j] = a * fc->dinv[j];
            if (((fc->opl >> j) & 1u) && fc->olev[j] == j) {   /* one-pivot level: mu = ow (-g) */
                for (int r = j;; r++) {
                    mu[r] = fc->ow[r] * a;
                    if ((fc->oend >> r) & 1u) break;
                }
            }
        }
        for (int q = 0; q < st; q++) z[fc->perm[q]] = mu[q];
        return;
    }
    for (int m = l_top - 1; m >= 0; m--) {
        const int s0 = al->lev_start[m], s1 = al->lev_start[m + 1], k = s0 + fc->nacc[m];
        if (k == s1) {   /* T^T mu = -g, T lower triangular */
            for (int j = s1 - 1; j >= s0; j--) {
                float a = -g[j];
                for (int q = j + 1; q < s1; q++) a -= fc->L[q][j] * mu[q];
                mu[j] = a * fc->dinv[j];
            }
        } else if (k > s0) {   /* least-S^-1-norm: mu = S Q [R^-T (-g); 0] */
            level_qr_t qr;
            level_qr(al, fc, s0, s1, k, &qr);
            for (int j = s0; j < k; j++) {
                float a = -g[j];
                for (int c = s0; c < j; c++) a -= qr.H[c][j] * zz[c];
                zz[j] = a / qr.H[j][j];
            }
            for (int q = k; q < s1; q++) zz[q] = 0.0f;
            hh_apply_blk(qr.H, s0, s1 - s0, k - s0, qr.v0, qr.beta, zz, 0);
            for (int q = s0; q < s1; q++) mu[q] = al->s[fc->perm[q]] * zz[q];
        } else {
            for (int q = s0; q < s1; q++) mu[q] = 0.0f;
        }
        for (int q = s0; q < s1; q++) {
            z[fc->perm[q]] = mu[q];
            if (mu[q] != 0.0f)
                for (int j = 0; j < s0; j++) g[j] += fc->L[q][j] * mu[q];
        }
    }
}

/* The slot of zeta for the one-row level l of a face (z per unit om
 * of that level: its row 1, the upper levels' mu by back substitution), made
 * into a free slot on first use; -1 when every slot holds another level. */
static int face_zeta(const alloc_t *al, alloc_face_t *fc, int l, const int p)
{
    int slot = -1;
    for (int q = 0; q < ALLOC_ZETA; q++) {
        if (fc->zlev[q] == l) return q;
        if (fc->zlev[q] == 0xff && slot < 0) slot = q;
    }
    if (slot < 0) return -1;
    const int s0 = al->lev_start[l];
    float z[R_MAX], g[R_MAX];
    for (int j = 0; j < s0; j++) g[j] = fc->L[s0][j];
    z[fc->perm[s0]] = 1.0f;
    back_mu(al, fc, l, g, z, p);
    float zn2 = 0.0f;
    for (int a = 0; a <= s0; a++) { const float e = z[a] * al->sinv[a]; zn2 += e * e; }
    for (int a = 0; a < p; a++) fc->zeta[slot][a] = a <= s0 ? z[a] : 0.0f;   /* lower levels: 0 */
    const float zk = fm_sqrtf(zn2);
    fc->zkap[slot] = zk;
    fc->zlev[slot] = (uint8_t)l;
    /* each held rotor's multiplier over its noise tolerance, per unit om:
     * lambda_i / tol_i = sign(om) zrat_i (both scale with |om|) */
    for (int h = 0; h < fc->nh; h++) {
        const int i = fc->hl[h];
        const float t = al->svcum[i][l] * (TIE_TOL * zk);
        fc->zrat[slot][i] = t > 0.0f ? dot_p(al->V[i], fc->zeta[slot], p) / t : 0.0f;
    }
    return slot;
}

/* A face just factorised for a bounded call (count_factor): its one-row
 * levels without a pivot of their own (those that can decide) get their
 * zeta now, so that the multiplier check of a later call, the unit of work
 * that also solves the face, does not make it. */
static void face_zetas(const alloc_t *al, alloc_face_t *fc)
{
    fc->zready = 1;
    for (int l = 0; l < al->n_lev; l++)
        if (al->lev_start[l + 1] == al->lev_start[l] + 1 && fc->nacc[l] == 0)
            face_zeta(al, fc, l, al->p);
}

/* The multipliers at level l (unsigned: d objective / d x_i) of a solved
 * face are lambda_i = V_i . z (+ x_i at the least-norm level l = n_lev),
 * with noise tolerances. Returns how level_judge forms them from z:
 * LAM_WRENCH   lambda_i = V_i . z, tol_i = svcum[i][l] zn (z = the level's
 *              weighted residual and the upper levels' mu);
 * LAM_NORM_W   lambda_i = x_i - V_i . wv (simple Gram face without one-pivot
 *              levels: the least-norm mu solves L^T mu = -u, the same sweep as
 *              L^T w = u in face_solve, so z = -wv bit for bit), tol mult_tol;
 * LAM_NORM     lambda_i = x_i + V_i . z, tol mult_tol. */
enum { LAM_WRENCH, LAM_NORM_W, LAM_NORM };
static int level_z(const alloc_t *al, const face_ws_t *ws, int l, float *z, float *zn, const int p)
{
    alloc_face_t *fc = ws->fc;
    float g[R_MAX];
    if (l < al->n_lev) {
        const int s0 = al->lev_start[l], s1 = al->lev_start[l + 1];
        /* (a one-row level: level_judge reads zrat instead; the zeros as
         * stores: a loop of a runtime length becomes a memset call) */
        g[0] = g[1] = g[2] = g[3] = g[4] = g[5] = 0.0f;
        z[0] = z[1] = z[2] = z[3] = z[4] = z[5] = 0.0f;   /* the levels below take no part */
        for (int q = s0; q < s1; q++) {
            const int a = fc->perm[q];
            const float om = al->s[a] * ws->se[q];
            z[a] = om;
            for (int j = 0; j < s0; j++) g[j] += fc->L[q][j] * om;
        }
        back_mu(al, fc, l, g, z, p);
        float zn2 = 0.0f;
        for (int a = 0; a < s1; a++) { const float e = z[a] * al->sinv[a]; zn2 += e * e; }
        *zn = TIE_TOL * fm_sqrtf(zn2);
        return LAM_WRENCH;
    }
    if (fc->gram && fc->simple && !fc->opl) return LAM_NORM_W;
    copy_p(g, ws->u, p);
    back_mu(al, fc, al->n_lev, g, z, p);
    return LAM_NORM;
}

/* The held rotors cand[0..nc-1] judged at level l (ws, x: the solved face):
 * the violators into viol (*nviol), the undecided ones (a tie: the next
 * level decides) into tie (*ntie, may be NULL); returns the clearest
 * violator (wrench levels: the largest violation over its tolerance; least
 * norm: the largest violation), or -1. A one-row level of a face reads
 * its ratios from the face (zrat: lambda / tol = sign(om) zrat, no dot
 * products); the others form them from level_z. */
static int level_judge(const alloc_t *al, const face_ws_t *ws, const float *x, int l,
                       uint16_t at_min, const uint8_t *cand, int nc, float mult_tol,
                       uint8_t *viol, int *nviol, uint8_t *tie, int *ntie, const int p)
{
    alloc_face_t *fc = ws->fc;
    int best = -1, nv = 0, nt = 0;
    float bscore = 0.0f;
    const int s0 = l < al->n_lev ? al->lev_start[l] : 0;
    const int slot = l < al->n_lev && al->lev_start[l + 1] == s0 + 1 ? face_zeta(al, fc, l, p) : -1;
    if (slot >= 0) {
        const float *zr = fc->zrat[slot];
        /* bit i: lambda_i / tol_i = +zrat_i (at f_min with om > 0, or at f_max with om < 0) */
        const uint16_t plus = al->s[s0] * ws->se[s0] < 0.0f ? (uint16_t)~at_min : at_min;
        for (int c = 0; c < nc; c++) {
            const int i = cand[c];
            const float q = ((plus >> i) & 1u) ? zr[i] : -zr[i];
            if (q < -1.0f) {
                if (q < bscore) { bscore = q; best = i; }
                viol[nv++] = (uint8_t)i;
            } else if (!(q > 1.0f) && tie) {
                tie[nt++] = (uint8_t)i;
            }
        }
    } else {
        float z[R_MAX], zn = 0.0f;
        const int how = level_z(al, ws, l, z, &zn, p);
        const int lw = l < al->n_lev ? l : 0, s1w = al->lev_start[lw + 1];
        for (int c = 0; c < nc; c++) {
            const int i = cand[c];
            float lam, tol;
            if (how == LAM_WRENCH) {
                /* (the top level's z lives on its own rows: a 2-row dot for roll/pitch) */
                lam = l == 0 && s1w == 2 ? al->V[i][0] * z[0] + al->V[i][1] * z[1] : dot_p(al->V[i], z, p);
                tol = al->svcum[i][lw] * zn;
            }
            else if (how == LAM_NORM_W) { lam = dot_sub_p(x[i], al->V[i], ws->wv, p); tol = mult_tol; }
            else { lam = dot_acc_p(x[i], al->V[i], z, p); tol = mult_tol; }
            const float sg = ((at_min >> i) & 1u) ? lam : -lam;
            if (sg < -tol) {
                const float score = l < al->n_lev ? sg / (tol + 1e-30f) : sg;
                if (score < bscore) { bscore = score; best = i; }
                viol[nv++] = (uint8_t)i;
            } else if (!(sg > tol) && tie) {
                tie[nt++] = (uint8_t)i;
            }
        }
    }
    *nviol = nv;
    if (ntie) *ntie = nt;
    return best;
}

/* The rotor to release at the face optimum x (ws from its face solve), or -1
 * when every candidate's lexicographic multiplier has the right sign. ci:
 * the held rotors that may be released (nc); least_norm: the last level may
 * decide. */
static int face_release(const alloc_t *al, const face_ws_t *ws, const float *x,
                                                        uint16_t at_min, const uint8_t *ci, int nc,
                                                        int least_norm, float mult_tol, const int p)
{
    uint8_t open[AR_MAX_ROTORS], viol[AR_MAX_ROTORS], v2[AR_MAX_ROTORS];
    const uint8_t *cand = ci;
    int no = nc;
    for (int l = 0; l <= al->n_lev && no; l++) {
        if (l < al->n_lev ? !((ws->dec >> l) & 1u) : !least_norm) continue;
        int nviol, keep;
        const int best = level_judge(al, ws, x, l, at_min, cand, no, mult_tol, viol, &nviol, open,
                                     &keep, p);
        if (best >= 0 && nviol == no && nviol > 1 && l < al->n_lev) {
            /* Every candidate violates at this level: its residual has just
             * changed sign (it passed through zero, where the level is met and
             * the lower levels decide). Choose among them as the lower levels
             * would: the most violated there, if any is. Under a work bound
             * (count_factor) only the lower wrench levels choose, not the
             * least-norm level (its mu is a second sweep, ~0.3k on an octo):
             * releasing the clearest violator of level l is a descent step
             * too, if not always the one that leads to the optimum soonest. */
            const int l_end = al->count_factor ? al->n_lev - 1 : al->n_lev;
            for (int l2 = l + 1; l2 <= l_end; l2++) {
                if (l2 < al->n_lev && !((ws->dec >> l2) & 1u)) continue;
                int n2;
                const int b2 = level_judge(al, ws, x, l2, at_min, viol, nviol, mult_tol, v2, &n2,
                                           NULL, NULL, p);
                if (b2 >= 0) return b2;
            }
        }
        if (best >= 0) return best;
        cand = open;
        no = keep;
    }
    return -1;
}

/* Priority levels: axes of equal normalised priority, highest first (one level
 * for the raw problem or single_level). */
static void make_levels(alloc_t *al, int one)
{
    if (one) {
        al->n_lev = 1;
        al->lev_axes[0] = 0x3f;
        return;
    }
    uint8_t done = 0;
    al->n_lev = 0;
    while (done != 0x3f) {
        float top = -1.0f;
        for (int k = 0; k < ALLOC_AXES; k++)
            if (!((done >> k) & 1u) && al->prio[k] > top) top = al->prio[k];
        uint8_t m = 0;
        for (int k = 0; k < ALLOC_AXES; k++)
            if (!((done >> k) & 1u) && al->prio[k] == top) m |= (uint8_t)(1u << k);
        al->lev_axes[al->n_lev++] = m;
        done |= m;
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
    al->planar = 1;
    for (int i = 0; i < n; i++)
        if (al->B[0][i] != 0.0f || al->B[1][i] != 0.0f) al->planar = 0;
    for (int i = 0; i < n; i++) al->f_pref[i] = cfg->f_pref_n ? cfg->f_pref_n[i] : 0.0f;
    default_weights(cfg, al->w, al->prio);
    al->max_iter = cfg->max_iter > 0 ? cfg->max_iter : 2 * n + 4;
    al->count_factor = cfg->count_factor < 0 ? 0 : (cfg->count_factor > 2 ? 2 : cfg->count_factor);
    al->clip = !cfg->no_demand_clip;
    make_levels(al, !al->clip || cfg->single_level);

    /* per level: SVD of its weighted rows via Jacobi on their transpose */
    float sw[ALLOC_AXES];
    for (int k = 0; k < ALLOC_AXES; k++) sw[k] = fm_sqrtf(al->w[k]);
    int p = 0;
    for (int l = 0; l < al->n_lev; l++) {
        float Y[AR_MAX_ROTORS][R_MAX], J[R_MAX][R_MAX], s[R_MAX];
        int order[R_MAX];
        const uint8_t ax = al->lev_axes[l];
        for (int i = 0; i < n; i++)
            for (int k = 0; k < ALLOC_AXES; k++) Y[i][k] = ((ax >> k) & 1u) ? sw[k] * al->B[k][i] : 0.0f;
        jacobi_columns(Y, n, J);
        column_order(Y, n, s, order);
        al->lev_start[l] = (uint8_t)p;
        for (int j = 0; j < R_MAX && s[0] > 0.0f && s[j] > SVD_RANK_TOL * s[0]; j++, p++) {
            al->s[p] = s[j];
            al->sinv[p] = 1.0f / s[j];
            for (int i = 0; i < n; i++) al->V[i][p] = Y[i][order[j]] / s[j];
            for (int k = 0; k < ALLOC_AXES; k++)
                al->Pc[p][k] = ((ax >> k) & 1u) ? J[k][order[j]] * sw[k] / s[j] : 0.0f;
        }
    }
    al->lev_start[al->n_lev] = (uint8_t)p;
    al->p = p;
    for (int l = 0; l < al->n_lev; l++)
        for (int a = al->lev_start[l]; a < al->lev_start[l + 1]; a++) al->lev_of[a] = (uint8_t)l;
    if (p == 0) return ALLOC_ERR_CONFIG;
    for (int a = 0; a < p; a++)
        for (int b = 0; b <= a; b++) {
            float g = 0.0f;
            for (int i = 0; i < n; i++) g += al->V[i][a] * al->V[i][b];
            al->Gfull[a][b] = g;
        }
    for (int i = 0; i < n; i++) {
        float a = 0.0f;
        for (int l = 0; l < al->n_lev; l++) {
            for (int b = al->lev_start[l]; b < al->lev_start[l + 1]; b++)
                a += al->s[b] * al->s[b] * al->V[i][b] * al->V[i][b];
            al->svcum[i][l] = fm_sqrtf(a);
        }
    }
    for (int k = 0; k < ALLOC_AXES; k++) {
        float a = 0.0f;
        for (int i = 0; i < n; i++) a += fm_fabsf(al->B[k][i]);
        al->bnorm[k] = a;
    }
    float bfp[ALLOC_AXES];
    for (int k = 0; k < ALLOC_AXES; k++) {
        float a = 0.0f;
        for (int i = 0; i < n; i++) a += al->B[k][i] * al->f_pref[i];
        bfp[k] = a;
    }
    for (int a = 0; a < p; a++) {
        float t = 0.0f;
        for (int k = 0; k < ALLOC_AXES; k++) t += al->Pc[a][k] * bfp[k];
        al->c_pref[a] = t;
    }
    /* fast path: the all-free face solved for each axis and for f_pref */
    alloc_face_t *fc = face_get(al, 0, FACT_AUTO);
    float x0[AR_MAX_ROTORS] = {0}, xh[AR_MAX_ROTORS], c[R_MAX];
    face_ws_t ws;
    for (int k = 0; k <= ALLOC_AXES; k++) {
        for (int a = 0; a < p; a++) c[a] = k < ALLOC_AXES ? al->Pc[a][k] : -al->c_pref[a];
        face_solve(al, fc, c, x0, xh, &ws, p);
        for (int i = 0; i < n; i++) {
            if (k < ALLOC_AXES) al->M[i][k] = xh[i];
            else al->f0[i] = al->f_pref[i] + xh[i];
        }
    }
    al->r = 0;
    for (int l = 0; l < al->n_lev; l++) al->r += fc->nacc[l];
    al->configured = 1;
    return 0;
}

void alloc_reset(alloc_t *al)
{
    al->have_prev = 0;
    al->prev_at_min = al->prev_at_max = 0;
}

/* Reach of each axis within the bounds: sum_i min/max(B_ki f_min_i, B_ki f_max_i). */
__attribute__((noinline)) static void update_reach(alloc_t *al, const float *f_min, const float *f_max)
{
    /* sum_i B_ki mid_i -+ |B_ki| half_i, rotor by rotor with twelve sums in
     * registers (mid, half: centre and half-width of rotor i's range; the
     * sums are of lo + hi and of the range, halved at the end: exact) */
    const int n = al->n;
    float c0 = 0.0f, c1 = 0.0f, c2 = 0.0f, c3 = 0.0f, c4 = 0.0f, c5 = 0.0f;
    float r0 = 0.0f, r1 = 0.0f, r2 = 0.0f, r3 = 0.0f, r4 = 0.0f, r5 = 0.0f;
    float range_max = 0.0f;
    uint16_t fixed = 0;
    const int planar = al->planar;
    for (int i = 0; i < n; i++) {
        const float lo = f_min[i], hi = f_max[i], rg = hi - lo;
        al->x_lo[i] = lo - al->f_pref[i];
        al->x_hi[i] = hi - al->f_pref[i];
        al->tol_x[i] = FEAS_TOL * rg;
        if (rg > range_max) range_max = rg;
        if (!(hi > lo)) fixed |= (uint16_t)(1u << i);
        const float mid = lo + hi, half = rg;   /* (twice each) */
        const float b2 = al->B[2][i], b3 = al->B[3][i], b4 = al->B[4][i], b5 = al->B[5][i];
        if (!planar) {   /* (planar: rows fx, fy are zero, their sums stay 0) */
            const float b0 = al->B[0][i], b1 = al->B[1][i];
            c0 += b0 * mid; r0 += absf(b0) * half;
            c1 += b1 * mid; r1 += absf(b1) * half;
        }
        c2 += b2 * mid; r2 += absf(b2) * half;
        c3 += b3 * mid; r3 += absf(b3) * half;
        c4 += b4 * mid; r4 += absf(b4) * half;
        c5 += b5 * mid; r5 += absf(b5) * half;
    }
    al->mult_tol = MULT_TOL * range_max + 1e-12f;
    al->fixed = fixed;
    const float c[ALLOC_AXES] = {c0, c1, c2, c3, c4, c5}, r[ALLOC_AXES] = {r0, r1, r2, r3, r4, r5};
    for (int k = 0; k < ALLOC_AXES; k++) {
        const float ck = 0.5f * c[k], rk = 0.5f * r[k];
        al->reach_lo[k] = ck - rk;
        al->reach_hi[k] = ck + rk;
        al->sat_thr[k] = SAT_TOL * 2.0f * rk + 1e-9f;
    }
}

/* The achieved wrench B f, the unmet part and the saturation flags. */
static void finish(const alloc_t *al, const float v[ALLOC_AXES], alloc_result_t *out)
{
    const int n = al->n;
    float w0 = 0.0f, w1 = 0.0f, w2 = 0.0f, w3 = 0.0f, w4 = 0.0f, w5 = 0.0f;
    const int planar = al->planar;
    for (int i = 0; i < n; i++) {   /* rotor by rotor: f_i loaded once, six sums in registers */
        const float fi = out->f_n[i];
        if (!planar) {
            w0 += al->B[0][i] * fi;
            w1 += al->B[1][i] * fi;
        }
        w2 += al->B[2][i] * fi;
        w3 += al->B[3][i] * fi;
        w4 += al->B[4][i] * fi;
        w5 += al->B[5][i] * fi;
    }
    const float w[ALLOC_AXES] = {w0, w1, w2, w3, w4, w5};
    uint8_t sat = 0;
    const int held = (out->at_min | out->at_max) != 0;
    #pragma GCC unroll 6
    for (int k = 0; k < ALLOC_AXES; k++) {
        const float e = v[k] - w[k];
        out->wrench[k] = w[k];
        out->unmet[k] = e;
        if (held && absf(e) > al->sat_thr[k] + 1e-6f * absf(v[k]))
            sat |= (uint8_t)ALLOC_AXIS_BIT(k);
    }
    out->sat_axes = sat;
}

/* f = base + M e for every rotor: into f_raw (if not NULL) as it is, into
 * f_out clamped to the bounds; 1 when each is within its bounds (FEAS_TOL)
 * and no range is closed (f_min < f_max). With base = f0 and e = v: the
 * unbounded optimum. *fmax_max: the largest f_max. */
/* base_i + M_i . e: rotor i's unbounded optimum for the demand e (base f0);
 * inline in the -Os image too (a call per rotor in the fast path otherwise) */
static inline __attribute__((always_inline)) float unbounded_f(const alloc_t *al, const float *base, const float e[ALLOC_AXES], int i)
{
    const float *mi = al->M[i];
    return base[i] + mi[0] * e[0] + mi[1] * e[1] + mi[2] * e[2] + mi[3] * e[3] + mi[4] * e[4] + mi[5] * e[5];
}

static inline int fast_fit(const alloc_t *al, const float *base, const float e[ALLOC_AXES],
                           const float *f_min, const float *f_max, float *f_out, float *f_raw,
                           float *fmax_max)
{
    const float ev[ALLOC_AXES] = {e[0], e[1], e[2], e[3], e[4], e[5]};   /* (kept in registers) */
    int fits = 1;
    float fm = 0.0f;
    for (int i = 0; i < al->n; i++) {
        const float f = unbounded_f(al, base, ev, i);
        const float lo = f_min[i], hi = f_max[i], tol = FEAS_TOL * (hi - lo);
        if (!(f >= lo - tol && f <= hi + tol && hi > lo)) fits = 0;
        if (hi > fm) fm = hi;
        if (f_raw) f_raw[i] = f;
        f_out[i] = fm_clampf(f, lo, hi);
    }
    *fmax_max = fm;
    return fits;
}

/* New bounds, nothing held: the unbounded optimum for the unclipped v. If it
 * fits the bounds and attains v (to ATTAIN_TOL), v lies within each axis's
 * reach, so the demand clip would not have moved it and this is the answer;
 * the reach (~0.5k instructions on an octo, and in flight the bounds follow
 * the battery voltage on every call) is then not needed. Returns 1 with *out
 * filled; -1 when that optimum (f_raw) does not fit the bounds, so that the
 * caller need not try it again when the clip leaves v as it is; 0 when it
 * fits but does not attain v. */
static int fast_attained(const alloc_t *al, const float v[ALLOC_AXES], const float *f_min,
                         const float *f_max, alloc_result_t *out, float *f_raw)
{
    float fmax_max, ref[ALLOC_AXES];
    const float *base = al->f0, *e = v;
    out->at_min = out->at_max = 0;
    out->iterations = 1;
    for (int pass = 0;; pass++) {
        /* (a fixed rotor, f_min == f_max, takes the usual path: held there) */
        if (!fast_fit(al, base, e, f_min, f_max, out->f_n, pass ? NULL : f_raw, &fmax_max))
            return pass ? 0 : -1;
        finish(al, v, out);   /* nothing held: no saturation flags */
        int met = 1;
        for (int k = 0; k < ALLOC_AXES; k++)
            if (!(absf(out->unmet[k]) <= ATTAIN_TOL * (absf(v[k]) + al->bnorm[k] * fmax_max))) met = 0;
        if (met) break;
        if (pass) return 0;
        for (int k = 0; k < ALLOC_AXES; k++)
            if (!(absf(out->unmet[k]) <= REFINE_TOL * (absf(v[k]) + al->bnorm[k] * fmax_max))) return 0;
        /* attained but for rounding that an ill-conditioned B amplified in M:
         * one step of iterative refinement, f += M (v - B f) (M B M = M, so
         * what no f can attain is not moved) */
        memcpy(ref, out->unmet, sizeof ref);
        base = out->f_n;
        e = ref;
    }
    out->status = ALLOC_OK;
    return 1;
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
            f = al->have_prev ? fm_clampf(al->prev_f[i], f_min[i], f_max[i]) : f_min[i];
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

/* Level residuals J_l of the free part x (held rotors at x too) of a face. */
static void level_costs(const alloc_t *al, const float cF[R_MAX], uint16_t wmask, const float *x,
                        float *J)
{
    const int n = al->n, p = al->p;
    float e[R_MAX];
    for (int a = 0; a < p; a++) e[a] = -cF[a];
    for (int i = 0; i < n; i++) {
        if ((wmask >> i) & 1u) continue;
        for (int a = 0; a < p; a++) e[a] += al->V[i][a] * x[i];
    }
    for (int l = 0; l < al->n_lev; l++) {
        float j = 0.0f;
        for (int a = al->lev_start[l]; a < al->lev_start[l + 1]; a++) j += al->s[a] * al->s[a] * e[a] * e[a];
        J[l] = j;
    }
}

/* A face whose levels are all met up to rounding: the hierarchy does not
 * matter there, and the least-norm solution of all rows together,
 * factorised with the largest remaining row first whatever its level, is
 * backward stable. The level order instead carries an upper level's
 * rounding, amplified by a row met at a small distance d, into a dependent
 * lower row as ~eps / d (the omnicopter's yaw row lies at d ~ 5e-3 from the
 * span of its roll/pitch rows). The joint solution replaces x when it is
 * feasible and no level is worse; otherwise x stays. */
static void polish_met(const alloc_t *al, const float c[R_MAX], uint16_t wmask, const float *l,
                       const float *u_b, const float *tolf, float *x)
{
    const int n = al->n, p = al->p;
    alloc_face_t fj;
    face_factor(al, wmask, 1, FACT_ORTH, &fj);
    float cF[R_MAX], u[R_MAX], xj[AR_MAX_ROTORS], J0[R_MAX], J1[R_MAX];
    for (int a = 0; a < p; a++) cF[a] = c[a];
    for (int i = 0; i < n; i++) {
        xj[i] = x[i];
        if (!((wmask >> i) & 1u)) continue;
        for (int a = 0; a < p; a++) cF[a] -= al->V[i][a] * x[i];
    }
    for (int j = 0; j < p; j++) {
        if (fj.dinv[j] == 0.0f) { u[j] = 0.0f; continue; }
        float a = cF[fj.perm[j]];
        for (int t = 0; t < j; t++) a -= fj.L[j][t] * u[t];
        u[j] = a * fj.dinv[j];
    }
    for (int i = 0; i < n; i++) {
        if ((wmask >> i) & 1u) continue;
        float a = 0.0f;
        for (int b = 0; b < p; b++) a += fj.Qt[i][b] * u[b];
        if (!(a >= l[i] - tolf[i] && a <= u_b[i] + tolf[i])) return;
        xj[i] = a;
    }
    level_costs(al, cF, wmask, x, J0);
    level_costs(al, cF, wmask, xj, J1);
    float xn2 = 0.0f;
    for (int i = 0; i < n; i++) xn2 += x[i] * x[i];
    const float xn = fm_sqrtf(xn2);
    for (int q = 0; q < al->n_lev; q++) {
        float sc = 0.0f;   /* the rounding floor of face_solve */
        for (int a = al->lev_start[q]; a < al->lev_start[q + 1]; a++) {
            const float m = al->s[a] * (fm_fabsf(c[a]) + xn);
            sc += m * m;
        }
        if (J1[q] > J0[q] + RES_FLOOR * RES_FLOOR * sc) return;
    }
    for (int i = 0; i < n; i++) x[i] = fm_clampf(xj[i], l[i], u_b[i]);
}

/* A lazy face optimum made: x = xh, clamped, on fc's free rotors (fc NULL:
 * the all-free face, every rotor). */
static inline void lazy_x(const alloc_face_t *fc, int n, const float *xh, const float *l,
                          const float *u, float *x, int *lazy)
{
    if (!*lazy) return;
    *lazy = 0;
    const int m = fc ? fc->m : n;
    for (int j = 0; j < m; j++) {
        const int i = fc ? fc->fl[j] : j;
        x[i] = fm_clampf(xh[i], l[i], u[i]);
    }
}

/* A call that spent its work on a factorisation: the previous output, the
 * held rotors at their (new) bounds and the others clamped to theirs. */
static void hold_previous(alloc_t *al, uint16_t at_min, uint16_t at_max, const float *f_min,
                          const float *f_max, alloc_result_t *out)
{
    const uint16_t held = at_min | at_max;
    for (int i = 0; i < al->n; i++)   /* (and the next call's warm start) */
        al->prev_f[i] = out->f_n[i] = ((held >> i) & 1u) ? (((at_max >> i) & 1u) ? f_max[i] : f_min[i])
                                                         : fm_clampf(al->prev_f[i], f_min[i], f_max[i]);
}

/* One active-set run for the wanted wrench ve from the previous call's face
 * (cold: from the fast path): each face optimum is either blocked by the
 * first bound on the way (which joins the held set) or checked for a rotor to
 * release. Fills f_n, at_min, at_max, iterations and status of *out. */
static alloc_status_t solve_pass_p(alloc_t *al, const float ve[ALLOC_AXES],
                                                                  const float *f_min, const float *f_max,
                                                                  uint16_t fixed, const float *fu_misfit,
                                                                  alloc_result_t *out, const int p)
{
    const int n = al->n, max_iter = al->max_iter;
    const uint16_t warm_min = al->have_prev ? al->prev_at_min : 0;
    const uint16_t warm_max = al->have_prev ? al->prev_at_max : 0;
    /* the unbounded optimum (when nothing is held); fu_misfit: known already
     * not to fit */
    float fu_buf[AR_MAX_ROTORS];
    const float *fu = fu_misfit ? fu_misfit : fu_buf;
    if (!fu_misfit && !al->have_prev && !fixed) {
        /* (warm with nothing held: the previous face is the all-free one,
         * whose solve below is this optimum, so it is not tried twice) */
        /* fast path: the unbounded optimum f0 + M v, one matrix-vector product */
        float fmx;
        if (fast_fit(al, al->f0, ve, f_min, f_max, out->f_n, fu_buf, &fmx)) {
            for (int i = 0; i < n; i++) al->prev_f[i] = out->f_n[i];
            out->at_min = out->at_max = 0;
            out->iterations = 1;
            out->status = ALLOC_OK;
            al->rt_last_rel = -1;
            al->rt_banned = al->rt_ban_face = 0;
            return ALLOC_OK;
        }
    }
    /* the bounds in x = f - f_pref and their slack, cached with the reach */
    const float *l = al->x_lo, *u = al->x_hi, *tolf = al->tol_x;
    const float mult_tol = al->mult_tol;
    float x[AR_MAX_ROTORS], xh[AR_MAX_ROTORS];

    uint16_t at_min, at_max;
    /* anti-cycling: a rotor released on a multiplier that the very next step
     * contradicts (it blocks at once, alpha = 0) was released on float noise;
     * it stays held for the rest of this call */
    uint16_t banned = 0, ban_face = 0;   /* ... and the held set when they were banned */
    int ban_rechecked = 0;
    int last_rel = -1;
    if (al->have_prev && al->count_factor) {
        /* under a work bound the release, its contradiction and the check
         * that skips the banned rotor fall in different calls: the last
         * capped call's state goes on (else that cycle never ends OK) */
        last_rel = al->rt_last_rel;
        if ((al->prev_at_min | al->prev_at_max) == al->rt_ban_face) {   /* (a ban only on its face) */
            banned = al->rt_banned;
            ban_face = al->rt_ban_face;
        }
    }
    /* and a working set seen twice at a feasible point means noise-level
     * least-norm decisions are going round: from then on only the wrench
     * levels release (their optimum is kept exact) */
    uint32_t seen[ALLOC_SEEN_MAX];
    int n_seen = 0, no_stage2 = 0;
    int iter = 0, feasible = 1, lazy = 0;
    int solved = 0;   /* the face fc is solved already (the warm start): ratio test next */
    alloc_status_t status = ALLOC_CAPPED;
    face_ws_t ws;
    float c[R_MAX];
    for (int a = 0; a < p; a++) {
        float t = -al->c_pref[a];
        if (!al->planar) t = (t + al->Pc[a][0] * ve[0]) + al->Pc[a][1] * ve[1];
        /* (planar: Pc's fx, fy columns are 0) */
        t = (((t + al->Pc[a][2] * ve[2]) + al->Pc[a][3] * ve[3]) + al->Pc[a][4] * ve[4]) + al->Pc[a][5] * ve[5];
        c[a] = t;
    }
    alloc_face_t *fc = NULL;
    {
        at_min = (uint16_t)((warm_min & ~fixed) | fixed);
        at_max = (uint16_t)(warm_max & ~fixed & ~warm_min);
        if (!al->have_prev) {
            /* cold: the unbounded optimum, clamped (warm, even with nothing
             * held, goes on from the previous output below instead: the clamp
             * is no descent step, and a capped call would return it) */
            if (fixed && !fu_misfit) {   /* (else the fast path above made fu) */
                float fmx;
                fast_fit(al, al->f0, ve, f_min, f_max, out->f_n, fu_buf, &fmx);
            }
            for (int i = 0; i < n; i++) {
                const float xi = fu[i] - al->f_pref[i];
                xh[i] = xi;
                if (!(xi >= l[i] - tolf[i] && xi <= u[i] + tolf[i])) feasible = 0;
            }
            iter = 1;
            if (feasible) {
                for (int i = 0; i < n; i++) x[i] = fm_clampf(xh[i], l[i], u[i]);
                status = ALLOC_OK;
                goto done;
            }
            for (int i = 0; i < n; i++) {   /* a feasible start: clamped */
                const uint16_t bit = (uint16_t)(1u << i);
                if (fixed & bit) x[i] = l[i];   /* held at its one value */
                else if (xh[i] < l[i] - tolf[i]) { x[i] = l[i]; at_min |= bit; }
                else if (xh[i] > u[i] + tolf[i]) { x[i] = u[i]; at_max |= bit; }
                else x[i] = fm_clampf(xh[i], l[i], u[i]);
            }
        } else if (!(at_min | at_max)) {
            /* the all-free face: its optimum is the unbounded one, f0 + M ve
             * (known already when it did not fit v as it is), and with
             * nothing held there is no multiplier to check, so it needs no
             * factorisation (fc stays NULL: the free list is every rotor) */
            for (int i = 0; i < n; i++) {
                const float f = fu_misfit ? fu_misfit[i] : unbounded_f(al, al->f0, ve, i);
                xh[i] = f - al->f_pref[i];
                x[i] = fm_clampf(al->prev_f[i] - al->f_pref[i], l[i], u[i]);
            }
            iter++;
            solved = 1;
            feasible = 0;
        } else {   /* the previous face first */
            if (al->count_factor && !face_cached(al, at_min | at_max)) {
                /* its factorisation counts as face solves: with max_iter 1
                 * this call ends with the previous output (clamped) */
                factor_units(al, at_min | at_max, &iter, max_iter);
                if (iter >= max_iter || !face_cached(al, at_min | at_max)) {
                    hold_previous(al, at_min, at_max, f_min, f_max, out);
                    status = ALLOC_CAPPED;
                    goto out_set;
                }
            }
            fc = face_get(al, at_min | at_max, FACT_AUTO);
            for (int h = 0; h < fc->nh; h++) {
                const int i = fc->hl[h];
                x[i] = ((at_max >> i) & 1u) ? u[i] : l[i];
            }
            face_solve(al, fc, c, x, xh, &ws, p);
            iter++;
            /* the step starts from the previous output, clamped to the new
             * bounds: feasible, so the ratio test below is an ordinary
             * active-set step. (Clamping the new face optimum instead would
             * add every violator at once, but that is not a descent step: a
             * capped call could undo what the last one did, and a run of
             * max_iter = 1 calls went round for ~200 calls on the octo.) */
            for (int j = 0; j < fc->m; j++) {
                const int i = fc->fl[j];
                x[i] = fm_clampf(al->prev_f[i] - al->f_pref[i], l[i], u[i]);
            }
            solved = 1;
            feasible = 0;
        }
    }

    for (;;) {
        if (feasible && !fc) {   /* the all-free face's optimum: nothing held */
            status = ALLOC_OK;
            break;
        }
        if (feasible) {
            /* x is the face optimum (of fc): check the multipliers of the held rotors */
            const uint32_t key = (uint32_t)at_min | (uint32_t)at_max << 16;
            for (int q = 0; q < n_seen; q++)
                if (seen[q] == key) no_stage2 = 1;
            if (n_seen < ALLOC_SEEN_MAX) seen[n_seen++] = key;
            uint8_t cbuf[AR_MAX_ROTORS];
            const uint8_t *ci = fc->hl;   /* the candidates: held, not fixed, not banned */
            int nc = fc->nh;
            if ((fixed | banned) & (at_min | at_max)) {
                ci = cbuf;
                nc = 0;
                for (int h = 0; h < fc->nh; h++)
                    if (!(((fixed | banned) >> fc->hl[h]) & 1u)) cbuf[nc++] = fc->hl[h];
            }
            if (nc || (fc->nh && fc->n_dep)) face_decide(al, c, &ws, p);
            int rel = nc ? face_release(al, &ws, x, at_min, ci, nc, !no_stage2, mult_tol, p) : -1;
            const uint16_t held_banned = (uint16_t)(banned & (at_min | at_max) & ~fixed);
            if (rel < 0 && held_banned && (at_min | at_max) != ban_face && !ban_rechecked) {
                /* a face other than the one where they were banned: the bans
                 * guarded against a release on noise going round on one face,
                 * not against the multipliers of another face (a banned rotor
                 * left unchecked would end the run on a point that is not
                 * the optimum) */
                uint8_t bbuf[AR_MAX_ROTORS];
                int nb = 0;
                for (int h = 0; h < fc->nh; h++)
                    if ((held_banned >> fc->hl[h]) & 1u) bbuf[nb++] = fc->hl[h];
                if (!nc && !(fc->nh && fc->n_dep)) face_decide(al, c, &ws, p);
                rel = face_release(al, &ws, x, at_min, bbuf, nb, !no_stage2, mult_tol, p);
                if (rel >= 0) banned = 0;
                ban_rechecked = 1;   /* (once a call: a release blocked again is a cycle) */
            }
            if (rel < 0) {
                status = ALLOC_OK;
                if (fc->nh && fc->n_dep && ws.leak_only) {
                    lazy_x(fc, n, xh, l, u, x, &lazy);
                    polish_met(al, c, at_min | at_max, l, u, tolf, x);
                }
                break;
            }
            last_rel = rel;
            at_min &= (uint16_t)~(1u << rel);
            at_max &= (uint16_t)~(1u << rel);
        }
        if (!solved) {
            if (iter >= max_iter) { status = ALLOC_CAPPED; break; }
            lazy_x(fc, n, xh, l, u, x, &lazy);   /* (before fc's slot can be reused) */
            if (al->count_factor && !face_cached(al, at_min | at_max)) {
                /* factorisation and solve must fit (else the next call
                 * factorises first) */
                if (iter + 2 > max_iter || !factor_units(al, at_min | at_max, &iter, max_iter - 1)) {
                    status = ALLOC_CAPPED;
                    break;
                }
            }
            fc = face_get(al, at_min | at_max, FACT_AUTO);
            face_solve(al, fc, c, x, xh, &ws, p);
            iter++;
        }
        solved = 0;
        /* ratio test: step from x towards xh up to the first bound */
        const uint8_t *flist = fc ? fc->fl : alloc_all_rotors;
        const int m_free = fc ? fc->m : n;
        float alpha = 1.0f;
        int block = -1, block_up = 0;
        for (int j = 0; j < m_free; j++) {
            const int i = flist[j];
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
            /* x = xh on the free rotors (clamped to their slack): made when
             * used (lazy: the multipliers read only the held rotors' x, and
             * the output clamps it anyway) */
            last_rel = -1;
            lazy = 1;
            feasible = 1;
            continue;
        }
        if (alpha < 0.0f) alpha = 0.0f;
        if (block == last_rel && alpha < 1e-6f) banned |= (uint16_t)(1u << block);
        last_rel = -1;
        for (int j = 0; j < m_free; j++) {
            const int i = flist[j];
            x[i] = fm_clampf(x[i] + alpha * (xh[i] - x[i]), l[i], u[i]);
        }
        if (block_up) { x[block] = u[block]; at_max |= (uint16_t)(1u << block); }
        else { x[block] = l[block]; at_min |= (uint16_t)(1u << block); }
        if ((banned >> block) & 1u) ban_face = at_min | at_max;
        feasible = 0;
    }

done:   /* (the output is also the next call's warm start, prev_f) */
    if (fc) {   /* by the face's lists; held rotors exactly at their bounds */
        const uint16_t held = at_min | at_max;
        for (int h = 0; h < fc->nh; h++) {
            const int i = fc->hl[h];
            al->prev_f[i] = out->f_n[i] = ((at_max >> i) & 1u) ? f_max[i]
                        : ((at_min >> i) & 1u) ? f_min[i]   /* (else released in this call) */
                                               : fm_clampf(al->f_pref[i] + x[i], f_min[i], f_max[i]);
        }
        for (int j = 0; j < fc->m; j++) {
            const int i = fc->fl[j];
            const float xi = lazy ? fm_clampf(xh[i], l[i], u[i]) : x[i];
            al->prev_f[i] = out->f_n[i] = fm_clampf(al->f_pref[i] + xi, f_min[i], f_max[i]);
        }
        for (uint16_t add = (uint16_t)(held & ~fc->key); add; add &= (uint16_t)(add - 1)) {
            const int i = __builtin_ctz(add);   /* held from the step's block on */
            al->prev_f[i] = out->f_n[i] = ((at_max >> i) & 1u) ? f_max[i] : f_min[i];
        }
    } else {
        lazy_x(NULL, n, xh, l, u, x, &lazy);   /* (the all-free face: every rotor) */
        for (int i = 0; i < n; i++)
            al->prev_f[i] = out->f_n[i] = ((at_max >> i) & 1u) ? f_max[i]
                        : ((at_min >> i) & 1u) ? f_min[i]
                                               : fm_clampf(al->f_pref[i] + x[i], f_min[i], f_max[i]);
    }
out_set:
    out->at_min = at_min;
    out->at_max = at_max;
    out->iterations = iter;
    out->status = status;
    const int carry = status == ALLOC_CAPPED;   /* (an optimum starts the next call afresh) */
    al->rt_last_rel = (int8_t)(carry ? last_rel : -1);
    al->rt_banned = carry ? banned : 0;
    al->rt_ban_face = carry ? ban_face : 0;

    return status;
}

/* solve_pass_p with the row count as a constant where it pays: planar
 * multirotors have p = 4 (the short row loops unroll); others take the
 * generic instance. */
static alloc_status_t solve_pass(alloc_t *al, const float ve[ALLOC_AXES], const float *f_min,
                                 const float *f_max, uint16_t fixed, const float *fu_misfit,
                                 alloc_result_t *out)
{
    return solve_pass_p(al, ve, f_min, f_max, fixed, fu_misfit, out, al->p);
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
    for (int i = 0; i < n; i++) {
        /* finite, 0 <= lo <= hi (NaN fails every comparison) */
        const float lo = f_min[i], hi = f_max[i];
        if (!(lo >= 0.0f && lo <= hi && hi <= FLT_MAX))
            return fail_safe(al, f_min, f_max, 0, ALLOC_ERR_BOUNDS, out);
    }
    /* every v_k finite: an infinity or NaN makes the sum of v_k * 0 a NaN */
    float nan_v = 0.0f;
    for (int k = 0; k < ALLOC_AXES; k++) nan_v += v[k] * 0.0f;
    if (nan_v != 0.0f) return fail_safe(al, f_min, f_max, 1, ALLOC_ERR_INPUT, out);

    alloc_status_t status;
    if (al->count_factor && al->max_iter == 1 && al->have_prev && (al->prev_at_min | al->prev_at_max)) {
        /* The real-time bound and a previous face whose factorisation (or
         * zetas) is not ready: this call's one unit of work goes to it and
         * the call returns the previous output (solve_pass would do the same
         * after the reach, the clip and the targets, which it then does not
         * use). The fixed set is the last reach's; a rotor that has just
         * closed its range is held from the next call on. The saturation
         * flags use the last reach too. */
        const uint16_t fx = al->fixed;
        const uint16_t at_min = (uint16_t)((al->prev_at_min & ~fx) | fx);
        const uint16_t at_max = (uint16_t)(al->prev_at_max & ~fx & ~al->prev_at_min);
        if (!face_cached(al, at_min | at_max)) {
            int iter = 0;
            factor_units(al, at_min | at_max, &iter, 1);
            hold_previous(al, at_min, at_max, f_min, f_max, out);
            out->at_min = at_min;
            out->at_max = at_max;
            out->iterations = iter;
            out->status = status = ALLOC_CAPPED;
            finish(al, v, out);
            al->prev_at_min = at_min;   /* (hold_previous left prev_f = out->f_n) */
            al->prev_at_max = at_max;
            return status;
        }
    }
    float fu[AR_MAX_ROTORS];
    int fast = 0;   /* -1: the unbounded optimum fu for v does not fit */
    if (!(al->have_prev && (al->prev_at_min | al->prev_at_max | al->prev_clipped))) {
        fast = fast_attained(al, v, f_min, f_max, out, fu);
        if (fast > 0) {
            status = ALLOC_OK;   /* the reach (and the clip) can wait for a call that needs them */
            al->prev_clipped = 0;
            al->rt_last_rel = -1;
            al->rt_banned = al->rt_ban_face = 0;
            goto keep;
        }
    }
    /* (in flight the bounds follow the battery voltage on every call, so
     * the reach is not cached: recomputing it costs what comparing the
     * bounds with the cached ones and the copy would) */
    update_reach(al, f_min, f_max);
    const uint16_t fixed = al->fixed;
    float ve[ALLOC_AXES];
    int clipped = 0;
    if (al->clip && al->planar) {   /* fx, fy reach only 0 */
        ve[ALLOC_FX] = ve[ALLOC_FY] = 0.0f;
        clipped = v[ALLOC_FX] != 0.0f || v[ALLOC_FY] != 0.0f;
        #pragma GCC unroll 4
        for (int k = ALLOC_FZ; k < ALLOC_AXES; k++) {
            ve[k] = fm_clampf(v[k], al->reach_lo[k], al->reach_hi[k]);
            clipped |= ve[k] != v[k];
        }
    } else if (al->clip) {
        #pragma GCC unroll 6
        for (int k = 0; k < ALLOC_AXES; k++) {
            ve[k] = fm_clampf(v[k], al->reach_lo[k], al->reach_hi[k]);
            clipped |= ve[k] != v[k];
        }
    } else {
        memcpy(ve, v, sizeof ve);
    }
    status = solve_pass(al, ve, f_min, f_max, fixed, fast < 0 && !clipped ? fu : NULL, out);
    al->prev_clipped = (uint8_t)clipped;
    finish(al, v, out);   /* (solve_pass left prev_f = out->f_n) */
    al->prev_at_min = out->at_min;
    al->prev_at_max = out->at_max;
    al->have_prev = 1;
    return status;
keep:
    al->prev_at_min = out->at_min;
    al->prev_at_max = out->at_max;
    for (int i = 0; i < n; i++) al->prev_f[i] = out->f_n[i];
    al->have_prev = 1;
    return status;
}

alloc_status_t alloc_solve_bounded(alloc_t *al, const float v[ALLOC_AXES], const float *f_min,
                                   const float *f_max, int max_iter, int count_factor,
                                   alloc_result_t *out)
{
    const int keep_iter = al->max_iter, keep_cf = al->count_factor;
    if (max_iter > 0) al->max_iter = max_iter;
    if (count_factor > 0) al->count_factor = count_factor > 2 ? 2 : count_factor;
    const alloc_status_t st = alloc_solve(al, v, f_min, f_max, out);
    al->max_iter = keep_iter;
    al->count_factor = keep_cf;
    return st;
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

