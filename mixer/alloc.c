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
 * coordinates u of the orthonormal basis Q one forward substitution solves
 * the face (face_forward): a level whose rows are all pivots is met, a level
 * without a pivot keeps its residual, and a level with both ("least squares")
 * solves min ||S (T u - a)|| (T: its rows of L on its own pivots) at its last
 * row: with one pivot (roll/pitch meeting one of its rows) by weights kept
 * with the face, with more by a Householder QR of S T (so the weights' spread
 * is not squared, and the residual comes from the trailing coordinates, not
 * as a difference of large fitted terms). x_F = Q^T u lies in the span of the
 * accepted rows: it is the least-norm point, the last level.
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
 * multipliers mu of their equalities, found by one back substitution
 * (back_sweep; within a least-squares level mu is the least-S^-1-norm
 * solution). The last level (least norm) gives lambda_i = x_i +
 * V_i . z; on a Gram face without least-squares levels that z is -w of the
 * solve. For a one-row deciding level (yaw, thrust) z depends on the face
 * alone up to the level's scalar residual om, so that direction is kept with
 * the face (zeta), and with it each held rotor's multiplier over its tie
 * tolerance per unit om (zrat): the check of that level is then one
 * comparison per rotor.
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
 * Cost (tests/bench/alloc_m4 counts the Cortex-M4 instructions; the figures
 * are in README.md): the fast path first (with nothing held it is tried on the
 * unclipped demand, and when that attains v the per-axis reach is not
 * needed); lists of the free and held rotors per face; row vectors of one
 * constant length (R_MAX, zero beyond p), so that the short row loops unroll;
 * rotor-outer sums with the six axes in registers; level decisions only at a
 * feasible face optimum. One special case: a planar frame (rows fx, fy of B
 * zero, al->planar) skips those rows in the reach, the clip, the targets and
 * the achieved wrench, ~180 instructions of an octo's saturated call (the
 * octo's worst fc_step in tests/bench/fc_m4 stays within its 8,000 with it). */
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

/* Row-space vectors (a rotor's level rows V_i, targets, coordinates,
 * multipliers) are R_MAX long with zeros beyond the p level rows, and a
 * face's positions p.. are inert (perm[q] = q; L, dinv, s_dependent 0), so the
 * short row loops have one constant length and unroll (UNROLL_ROWS: a
 * pragma that must stand alone before its loop). */
#define UNROLL_ROWS _Pragma("GCC unroll 6")

/* t0 + a . b, summed left to right */
static inline float dot_acc_r(float t0, const float *a, const float *b)
{
    float t = t0;
    UNROLL_ROWS
    for (int k = 0; k < R_MAX; k++) t += a[k] * b[k];
    return t;
}
static inline float dot_r(const float *a, const float *b) { return dot_acc_r(0.0f, a, b); }
/* t0 - a . b, subtracted left to right: dot_acc_r(t0, a, -b) bit for bit */
static inline float dot_sub_r(float t0, const float *a, const float *b)
{
    float t = t0;
    UNROLL_ROWS
    for (int k = 0; k < R_MAX; k++) t -= a[k] * b[k];
    return t;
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

/* Householder QR, in place, of the m x k block of A at rows/columns o..: R on
 * and above the block's diagonal, the reflector tails below it, their heads in
 * v0[o + j] and scales in beta[o + j] (H_j = I - beta u u^T, u = (v0, tail)).
 * The block must have full column rank (true for S T: lower trapezoidal with a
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

/* The Householder QR of H = S T for the least-squares level at positions
 * s0..s1-1 with pivots s0..k-1 (T: the level's rows of L on its pivots;
 * Householder, so the weights' spread is not squared), made when used. */
typedef struct {
    float H[R_MAX][R_MAX], v0[R_MAX], beta[R_MAX];
} level_qr_t;
static void level_qr(const alloc_t *al, const alloc_face_t *fc, int s0, int s1, int k, level_qr_t *q)
{
    for (int r = s0; r < s1; r++)
        for (int j = s0; j < k; j++) q->H[r][j] = al->s[fc->perm[r]] * fc->L[r][j];
    hh_qr_blk(q->H, s0, s1 - s0, k - s0, q->v0, q->beta);
}

/* A least-squares level with one pivot s0 (roll/pitch meeting one of its
 * rows: flat frames in saturation, the bounded calls' usual face) keeps its
 * solution with the face: with h_q = s_q L[q][s0] (the single column of S T),
 * u_s0 = sum_q ow_q a_q, ow = S h / h.h, and S e = h u_s0 - S a (oh = h).
 * Levels with more pivots take their QR when used instead (level_qr): their
 * operators kept with every face would cost ~0.2 kB a face, more than fc_t
 * has room for at 12 rotors (tests/test_fc.c, fits_the_target_memory). A
 * face with such a level (ls_qr) takes the QR for all its least-squares
 * levels: one method per face, as before this code was split into steps, so
 * that its results stay the same bit for bit (the omnicopter's flights
 * change with the last bit of a one-pivot level's solution, and one of them,
 * the vibration scenario at seed 1, flies at the edge of a crash). */
static void level_lsq_make(const alloc_t *al, alloc_face_t *fc, int s0, int s1)
{
    float hh = 0.0f;
    for (int q = s0; q < s1; q++) {
        fc->oh[q] = al->s[fc->perm[q]] * fc->L[q][s0];
        hh += fc->oh[q] * fc->oh[q];
    }
    for (int q = s0; q < s1; q++) fc->ow[q] = al->s[fc->perm[q]] * fc->oh[q] / hh;
}

/* Level l of a face being factorised is done: its pivots took positions
 * s0..k-1 of s0..s1 (rows fc->perm[]), the rest are dependent (out of the
 * face's reach once the earlier rows are met: dinv 0 and a zero column). A
 * level with both is a least-squares level (its positions' bits in
 * fc->ls_row; not in a joint factorisation, whose dependent rows are met up
 * to rounding). */
static void level_close(const alloc_t *al, alloc_face_t *fc, int l, int s0, int s1, int k, int p,
                        int joint)
{
    fc->nacc[l] = (uint8_t)(k - s0);
    fc->n_dep = (uint8_t)(fc->n_dep + s1 - k);
    for (int q = k; q < s1; q++) {
        fc->dinv[q] = 0.0f;
        fc->L[q][q] = 0.0f;
        for (int t = q + 1; t < p; t++) fc->L[t][q] = 0.0f;
    }
    if (!joint && k > s0 && k < s1) {
        fc->ls_row |= (uint8_t)(((1u << (s1 - s0)) - 1u) << s0);
        if (k == s0 + 1) level_lsq_make(al, fc, s0, s1);
        else fc->ls_qr = 1;
    }
}

/* Every level closed: the face's summary (dmin: its smallest pivot). */
static void face_close(const alloc_t *al, alloc_face_t *fc, float dmin, int p)
{
    fc->amp = 1.0f / dmin;
    for (int a = 0; a < p; a++) fc->s_dependent[a] = fc->dinv[a] == 0.0f ? al->s[fc->perm[a]] : 0.0f;
}

/* The factorisation V_F^T = L Q from the Gram G = V_F^T V_F of the free rows
 * (summed over the smaller of the free and held sets: G = Gfull - V_W^T V_W),
 * by a Cholesky pivoted within levels: ~4x cheaper than the
 * orthogonalisation, but it squares the conditioning, and a row's remaining
 * squared distance is only known to ~eps there. So it is used only where that
 * cannot matter: every accepted pivot (squared distance) >= GRAM_SAFE, and
 * rows beyond the face's rank (the number of free rotors) dependent by
 * structure. Returns 0 (use face_orth) otherwise. x_F = V_F w, L^T w = u. */
static int face_gram(const alloc_t *al, alloc_face_t *fc, const int p)
{
    const int m = fc->m, nh = fc->nh;
    float G[R_MAX][R_MAX], diag[R_MAX];
    const int use_w = nh < m;
    const uint8_t *lst = use_w ? fc->hl : fc->fl;
    const int nl = use_w ? nh : m;
    const float sg = use_w ? -1.0f : 1.0f;   /* (a - x*y == a + (-x)*y) */
    if (use_w) memcpy(G, al->Gfull, sizeof G);
    else memset(G, 0, sizeof G);
    for (int q = 0; q < nl; q++) {   /* the lower triangle */
        const float *vi = al->V[lst[q]];
        for (int a = 0; a < p; a++) {
            const float wa = sg * vi[a];
            for (int b = 0; b <= a; b++) G[a][b] += wa * vi[b];
        }
    }
    for (int a = 0; a < p; a++) {
        diag[a] = G[a][a];
        for (int b = 0; b < a; b++) G[b][a] = G[a][b];   /* both triangles: no branch below */
    }
    float dmin = 1.0f;
    int acc = 0;
    for (int l = 0; l < al->n_lev; l++) {
        const int s0 = al->lev_start[l], s1 = al->lev_start[l + 1];
        int k = s0;
        for (; k < s1 && acc < m; k++) {
            int best = k;
            for (int t = k + 1; t < s1; t++)
                if (diag[t] > diag[best]) best = t;
            if (!(diag[best] >= GRAM_SAFE)) return 0;
            const uint8_t tp = fc->perm[k]; fc->perm[k] = fc->perm[best]; fc->perm[best] = tp;
            float td = diag[k]; diag[k] = diag[best]; diag[best] = td;
            for (int t = 0; t < k; t++) { float tl = fc->L[k][t]; fc->L[k][t] = fc->L[best][t]; fc->L[best][t] = tl; }
            const float lkk = fm_sqrtf(diag[k]), inv = 1.0f / lkk;
            fc->L[k][k] = lkk;
            fc->dinv[k] = inv;
            if (lkk < dmin) dmin = lkk;
            for (int q = k + 1; q < p; q++) {
                float g = G[fc->perm[q]][fc->perm[k]];
                for (int t = 0; t < k; t++) g -= fc->L[q][t] * fc->L[k][t];
                g *= inv;
                fc->L[q][k] = g;
                diag[q] -= g * g;
            }
            acc++;
        }
        level_close(al, fc, l, s0, s1, k, p, 0);
    }
    face_close(al, fc, dmin, p);
    fc->gram = 1;
    return 1;
}

/* The same factorisation by modified Gram-Schmidt on the free rotors' level
 * rows V_F^T, rows taken group by group (the levels, or all rows as one group:
 * joint), largest remaining norm first within a group, with norm downdating
 * and one re-orthogonalisation where cancellation shows ("twice is enough"):
 * V_F^T = L Q on the accepted rows, dependent rows keep their projections in
 * L. Unlike the Gram this does not square the conditioning: a row barely
 * reached (distance d) costs eps / d, not eps / d^2, in what follows (the
 * omnicopter's yaw row lies at distance ~5e-3 from its roll/pitch rows). */
static void face_orth(const alloc_t *al, alloc_face_t *fc, int joint, const int p)
{
    const int m = fc->m;
    float Wr[R_MAX][AR_MAX_ROTORS], Q[R_MAX][AR_MAX_ROTORS], nr2[R_MAX], nr0[R_MAX];
    fc->gram = 0;
    for (int a = 0; a < p; a++) {
        float nr = 0.0f;
        for (int j = 0; j < m; j++) {
            const float w = al->V[fc->fl[j]][a];
            Wr[a][j] = w;
            nr += w * w;
        }
        nr2[a] = nr0[a] = nr;
    }
    float dmin = 1.0f;
    const int n_grp = joint ? 1 : al->n_lev;
    for (int l = 0; l < n_grp; l++) {
        const int s0 = joint ? 0 : al->lev_start[l], s1 = joint ? p : al->lev_start[l + 1];
        int k = s0;
        for (; k < s1; k++) {
            /* the largest remaining row of the group (norms downdated; a
             * norm downdated below 1e-3 of its start has lost its digits to
             * the cancellation, so it is summed again from the projected
             * row: a squared distance of ~1e-8 is not resolved by 0.65 -
             * 0.65, and the row would be taken as out of reach) */
            const float na = ROUND_TOL / dmin, floor2 = na * na > REACH_TOL ? na * na : REACH_TOL;
            int best = -1;
            float bn = floor2;
            for (int t = k; t < s1; t++) {
                const int a = fc->perm[t];
                if (nr2[a] <= 1e-3f * nr0[a]) {
                    float nr = 0.0f;
                    for (int j = 0; j < m; j++) nr += Wr[a][j] * Wr[a][j];
                    nr2[a] = nr;
                }
                if (nr2[a] > bn) { bn = nr2[a]; best = t; }
            }
            if (best < 0) break;
            const uint8_t tp = fc->perm[k]; fc->perm[k] = fc->perm[best]; fc->perm[best] = tp;
            for (int t = 0; t < k; t++) { float tl = fc->L[k][t]; fc->L[k][t] = fc->L[best][t]; fc->L[best][t] = tl; }
            float *wa = Wr[fc->perm[k]];
            if (bn < 0.25f * nr0[fc->perm[k]]) {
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
                float *wb = Wr[fc->perm[t]];
                float h = 0.0f;
                for (int j = 0; j < m; j++) h += Q[k][j] * wb[j];
                for (int j = 0; j < m; j++) wb[j] -= h * Q[k][j];
                fc->L[t][k] = h;
                nr2[fc->perm[t]] -= h * h;
            }
        }
        level_close(al, fc, l, s0, s1, k, p, joint);
    }
    face_close(al, fc, dmin, p);
    for (int a = 0; a < p; a++) {   /* (Q's rows exist at the pivots only) */
        if (fc->dinv[a] != 0.0f)
            for (int j = 0; j < m; j++) fc->Qt[fc->fl[j]][a] = Q[a][j];
        else
            for (int j = 0; j < m; j++) fc->Qt[fc->fl[j]][a] = 0.0f;
    }
}

/* How a face is factorised: from the Gram where that is safe, else by
 * orthogonalisation (FACT_AUTO); the Gram try alone (FACT_GRAM: returns 0 when
 * it is unsafe, fc then holds nothing); the orthogonalisation alone
 * (FACT_ORTH); all rows as one group, orthogonalised (FACT_JOINT, polish_met). */
enum { FACT_AUTO, FACT_GRAM, FACT_ORTH, FACT_JOINT };

/* A factorisation starts: no pivot yet, the positions in row order (and so
 * inert from p on). */
static void face_begin(alloc_face_t *fc)
{
    for (int a = 0; a < R_MAX; a++) fc->perm[a] = (uint8_t)a;
    fc->n_dep = 0;
    fc->ls_row = 0;
    fc->ls_qr = 0;
}

static int face_factor(const alloc_t *al, uint16_t wmask, int how, alloc_face_t *fc)
{
    const int n = al->n, p = al->p;
    int m = 0, nh = 0;
    for (int i = 0; i < n; i++) {
        if (!((wmask >> i) & 1u)) fc->fl[m++] = (uint8_t)i;
        else fc->hl[nh++] = (uint8_t)i;
    }
    fc->m = (uint8_t)m;
    fc->nh = (uint8_t)nh;
    fc->key = wmask;
    memset(fc->zlev, 0xff, sizeof fc->zlev);
    fc->zready = 0;
    if (how == FACT_AUTO || how == FACT_GRAM) {
        face_begin(fc);
        if (face_gram(al, fc, p)) return 1;
        if (how == FACT_GRAM) return 0;
    }
    face_begin(fc);
    face_orth(al, fc, how == FACT_JOINT, p);
    return 1;
}

/* fc was used now: the LRU clock (renumbered before it wraps). */
static void face_touch(alloc_t *al, alloc_face_t *fc)
{
    if (fc->age && fc->age == al->face_clock) return;   /* the newest already */
    fc->age = ++al->face_clock;
    if (al->face_clock == 255) {
        for (int t = 0; t < ALLOC_FACE_CACHE; t++)
            if (al->face[t].age) al->face[t].age = (uint8_t)(al->face[t].age / 2 + 1);
        al->face_clock = 128;
        fc->age = al->face_clock;
    }
}

/* The face with held set wmask if it is in the cache (no factorisation), else NULL. */
static alloc_face_t *face_find(alloc_t *al, uint16_t wmask)
{
    for (int q = 0; q < ALLOC_FACE_CACHE; q++)
        if (al->face[q].age && al->face[q].key == wmask) return &al->face[q];
    return NULL;
}

/* The cached factorisation of the face with held set wmask, made the way
 * `how` says (in the least recently used slot) when it is not cached; NULL
 * when FACT_GRAM finds the Gram unsafe (the slot it used is then empty). */
static alloc_face_t *face_get(alloc_t *al, uint16_t wmask, int how)
{
    alloc_face_t *fc = face_find(al, wmask);
    if (!fc) {
        fc = &al->face[0];
        for (int q = 1; q < ALLOC_FACE_CACHE; q++)
            if (al->face[q].age < fc->age) fc = &al->face[q];
        fc->age = 0;
        if (!face_factor(al, wmask, how, fc)) return NULL;
    }
    face_touch(al, fc);
    return fc;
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
    float xn2;               /* ||x||^2 at the face optimum */
    uint8_t dec;             /* bit l: level l leaves a residual above its floor */
    uint8_t leak_only;       /* every residual within the amplified rounding floor */
} face_ws_t;

/* level_lsq_forward by the level's QR: the residual from the trailing
 * coordinates, not as a difference of large fitted terms. */
__attribute__((noinline)) static void level_qr_forward(const alloc_t *al, const alloc_face_t *fc, int s0,
                                                   int s1, int k, const float *a, float *u, float *se)
{
    float y[R_MAX];   /* Q^T S a: R u on the pivots, the residual's coordinates after */
    level_qr_t qr;
    level_qr(al, fc, s0, s1, k, &qr);
    for (int r = s0; r < s1; r++) y[r] = al->s[fc->perm[r]] * a[r];
    hh_apply_blk(qr.H, s0, s1 - s0, k - s0, qr.v0, qr.beta, y, 1);
    for (int j = k - 1; j >= s0; j--) {
        float t = y[j];
        for (int c = j + 1; c < k; c++) t -= qr.H[j][c] * u[c];
        u[j] = t / qr.H[j][j];
    }
    for (int r = s0; r < k; r++) y[r] = 0.0f;   /* S e = -Q [0; the residual's coordinates] */
    hh_apply_blk(qr.H, s0, s1 - s0, k - s0, qr.v0, qr.beta, y, 0);
    for (int r = s0; r < s1; r++) se[r] = -y[r];
}
/* The least-squares level ending at position q (forward sweep), from a, its
 * targets less what the levels above contribute: min ||S (T u - a)|| on its
 * pivots, and its weighted residual S e. */
static inline void level_lsq_forward(const alloc_t *al, const alloc_face_t *fc, int q, const float *a,
                                     float *u, float *se)
{
    const int l = al->lev_of[q], s0 = al->lev_start[l], s1 = q + 1, k = s0 + fc->nacc[l];
    if (k > s0 + 1 || fc->ls_qr) {   /* several pivots on the face: the QR */
        level_qr_forward(al, fc, s0, s1, k, a, u, se);
        return;
    }
    float u0 = 0.0f;   /* one pivot: the weights kept with the face */
    for (int r = s0; r < s1; r++) u0 += fc->ow[r] * a[r];
    u[s0] = u0;
    for (int r = s0; r < s1; r++) se[r] = fc->oh[r] * u0 - al->s[fc->perm[r]] * a[r];
}

/* L u = t (targets by position) by forward substitution, position by
 * position: a dependent position (dinv 0, a zero column) keeps its residual
 * S e = -s a. A least-squares level's rows wait (u 0) for its last row, then
 * take its least-squares solution from the residuals a they have so far
 * (level_lsq_forward). */
static void face_forward(const alloc_t *al, const alloc_face_t *fc, const float *t, face_ws_t *ws)
{
    float *u = ws->u, *se = ws->se, a_ls[R_MAX];
    UNROLL_ROWS
    for (int q = 0; q < R_MAX; q++) {
        if (q >= al->p) {   /* (inert) */
            u[q] = se[q] = 0.0f;
            continue;
        }
        float a = t[q];
        UNROLL_ROWS
        for (int j = 0; j < q; j++) a -= fc->L[q][j] * u[j];
        if (!((fc->ls_row >> q) & 1u)) {
            u[q] = a * fc->dinv[q];      /* (dinv 0 at a dependent position, */
            se[q] = -fc->s_dependent[q] * a;    /*  s_dependent 0 at a pivot) */
            continue;
        }
        a_ls[q] = a;
        u[q] = 0.0f;
        if (q + 1 == al->lev_start[al->lev_of[q] + 1]) level_lsq_forward(al, fc, q, a_ls, u, se);
    }
}

/* The least-squares level starting at position j (back sweep): the least
 * S^-1-norm solution y of T^T y = b on its rows (b: its pivots' right-hand
 * sides). */
__attribute__((noinline)) static void level_lsq_back(const alloc_t *al, const alloc_face_t *fc, int j,
                                                 const float *b, float *y)
{
    const int l = al->lev_of[j], s0 = j, s1 = al->lev_start[l + 1], k = s0 + fc->nacc[l];
    if (k == s0 + 1 && !fc->ls_qr) {   /* one pivot: y = ow b */
        for (int r = s0; r < s1; r++) y[r] = fc->ow[r] * b[s0];
        return;
    }
    float zz[R_MAX];   /* y = S Q [R^-T b; 0] */
    level_qr_t qr;
    level_qr(al, fc, s0, s1, k, &qr);
    for (int r = s0; r < k; r++) {
        float t = b[r];
        for (int c = s0; c < r; c++) t -= qr.H[c][r] * zz[c];
        zz[r] = t / qr.H[r][r];
    }
    for (int r = k; r < s1; r++) zz[r] = 0.0f;
    hh_apply_blk(qr.H, s0, s1 - s0, k - s0, qr.v0, qr.beta, zz, 0);
    for (int r = s0; r < s1; r++) y[r] = al->s[fc->perm[r]] * zz[r];
}

/* L^T y = sg b (sg = +-1) on the positions 0..st-1 by back substitution (y
 * is 0 from st on). With lsq, a least-squares level's rows wait (y 0) for its
 * first row and then take the least S^-1-norm solution of its equations from
 * its pivots' b (level_lsq_back: the multipliers of the levels' equalities). */
static inline __attribute__((always_inline)) void back_sweep(const alloc_t *al, const alloc_face_t *fc,
                                                             int st, float sg, const float *b, float *y,
                                                             int lsq)
{
    float b_ls[R_MAX];
    UNROLL_ROWS
    for (int j = R_MAX - 1; j >= 0; j--) {
        if (j >= st) {
            y[j] = 0.0f;
            continue;
        }
        float a = sg * b[j];
        UNROLL_ROWS
        for (int q = j + 1; q < R_MAX; q++) {
            if (q >= st) break;   /* (y is 0 from st on) */
            a -= fc->L[q][j] * y[q];
        }
        if (!lsq || !((fc->ls_row >> j) & 1u)) {
            y[j] = a * fc->dinv[j];   /* (0 at a dependent position) */
            continue;
        }
        b_ls[j] = a;
        y[j] = 0.0f;
        if (j == al->lev_start[al->lev_of[j]]) level_lsq_back(al, fc, j, b_ls, y);
    }
}

/* The face optimum: xh[i] for the free rotors, and *ws. x: the held rotors'
 * values (their bounds); the free entries are not read. */
static void face_solve(const alloc_t *al, alloc_face_t *fc, const float c[R_MAX], const float *x,
                       float *xh, face_ws_t *ws)
{
    float cF[R_MAX], t[R_MAX], xn2 = 0.0f;
    UNROLL_ROWS
    for (int a = 0; a < R_MAX; a++) cF[a] = c[a];
    for (int h = 0; h < fc->nh; h++) {   /* cF = c - V_W^T x_W, rotor by rotor */
        const int i = fc->hl[h];
        const float xi = x[i];
        xn2 += xi * xi;
        UNROLL_ROWS
        for (int a = 0; a < R_MAX; a++) cF[a] -= al->V[i][a] * xi;
    }
    UNROLL_ROWS
    for (int q = 0; q < R_MAX; q++) t[q] = cF[fc->perm[q]];
    face_forward(al, fc, t, ws);
    const float *ui = ws->u;
    if (fc->gram) {   /* L^T w = u (0 at a dependent position), w scattered to row order */
        float w[R_MAX];
        back_sweep(al, fc, al->p, 1.0f, ws->u, w, 0);
        UNROLL_ROWS
        for (int q = 0; q < R_MAX; q++) ws->wv[fc->perm[q]] = w[q];
        ui = ws->wv;
    }
    for (int j = 0; j < fc->m; j++) {
        const int i = fc->fl[j];
        const float a = dot_r(fc->gram ? al->V[i] : fc->Qt[i], ui);
        xh[i] = a;
        xn2 += a * a;
    }
    ws->xn2 = xn2;
    ws->fc = fc;
}

/* Which levels of a solved face can decide (for the multipliers, so only at a
 * feasible face optimum): a residual ||S e||^2 above the rounding of their
 * targets (|V_a . x| <= ||x||, the rows being unit vectors over the rotors);
 * and whether every residual might be that rounding amplified by 1 / (the
 * smallest distance at which a row is met), see polish_met. */
static void face_decide(const alloc_t *al, const float c[R_MAX], face_ws_t *ws)
{
    const alloc_face_t *fc = ws->fc;
    const float xn = fm_sqrtf(ws->xn2);
    const float f2 = RES_FLOOR * RES_FLOOR, fa2 = f2 * fc->amp * fc->amp;
    uint8_t dec = 0, leak_only = 1;
    float sc = 0.0f, d2 = 0.0f;   /* the level's rounding scale of its targets, squared; ||S e||^2 */
    for (int a = 0, l = 0; a < al->p; a++) {   /* rows (and positions) level by level */
        const float m = al->s[a] * (absf(c[a]) + xn);
        sc += m * m;
        d2 += ws->se[a] * ws->se[a];
        if (a + 1 == al->lev_start[l + 1]) {   /* level l's last row */
            if (d2 > f2 * sc) dec |= (uint8_t)(1u << l);
            if (d2 > fa2 * sc) leak_only = 0;
            sc = d2 = 0.0f;
            l++;
        }
    }
    ws->dec = dec;
    ws->leak_only = leak_only;
}

/* Multipliers of the equalities of levels l_top-1 .. 0 (into z by row, the
 * rows of those levels only) from the gradient g (by position) that the
 * levels below put on their pivots. */
static void back_mu(const alloc_t *al, const alloc_face_t *fc, int l_top, const float *g, float *z)
{
    const int st = al->lev_start[l_top];
    float mu[R_MAX];
    if (!st) return;   /* no level above */
    back_sweep(al, fc, st, -1.0f, g, mu, 1);
    for (int q = 0; q < st; q++) z[fc->perm[q]] = mu[q];
}

/* The slot of zeta for the one-row level l of a face (z per unit om
 * of that level: its row 1, the upper levels' mu by back substitution), made
 * into a free slot on first use; -1 when every slot holds another level. */
static int face_zeta(const alloc_t *al, alloc_face_t *fc, int l)
{
    int slot = -1;
    for (int q = 0; q < ALLOC_ZETA; q++) {
        if (fc->zlev[q] == l) return q;
        if (fc->zlev[q] == 0xff && slot < 0) slot = q;
    }
    if (slot < 0) return -1;
    const int s0 = al->lev_start[l];
    float z[R_MAX], g[R_MAX];
    for (int j = 0; j < R_MAX; j++) g[j] = j < s0 ? fc->L[s0][j] : 0.0f;
    z[fc->perm[s0]] = 1.0f;
    back_mu(al, fc, l, g, z);
    float zn2 = 0.0f;
    for (int a = 0; a <= s0; a++) { const float e = z[a] * al->sinv[a]; zn2 += e * e; }
    for (int a = 0; a < R_MAX; a++) fc->zeta[slot][a] = a <= s0 ? z[a] : 0.0f;   /* lower levels: 0 */
    const float zk = fm_sqrtf(zn2);
    fc->zeta_scaled_norm[slot] = zk;
    fc->zlev[slot] = (uint8_t)l;
    /* each held rotor's multiplier over its noise tolerance, per unit om:
     * lambda_i / tol_i = sign(om) zrat_i (both scale with |om|) */
    for (int h = 0; h < fc->nh; h++) {
        const int i = fc->hl[h];
        const float t = al->svcum[i][l] * (TIE_TOL * zk);
        fc->zrat[slot][i] = t > 0.0f ? dot_r(al->V[i], fc->zeta[slot]) / t : 0.0f;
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
            face_zeta(al, fc, l);
}

/* The multipliers at level l (unsigned: d objective / d x_i) of a solved
 * face are lambda_i = V_i . z (+ x_i at the least-norm level l = n_lev),
 * with noise tolerances. Returns how level_judge forms them from z:
 * LAM_WRENCH   lambda_i = V_i . z, tol_i = svcum[i][l] zn (z = the level's
 *              weighted residual and the upper levels' mu);
 * LAM_NORM_W   lambda_i = x_i - V_i . wv (Gram face without least-squares
 *              levels: the least-norm mu solves L^T mu = -u, the same sweep as
 *              L^T w = u in face_solve, so z = -wv bit for bit), tol mult_tol;
 * LAM_NORM     lambda_i = x_i + V_i . z, tol mult_tol. */
enum { LAM_WRENCH, LAM_NORM_W, LAM_NORM };
static int level_z(const alloc_t *al, const face_ws_t *ws, int l, float *z, float *zn)
{
    alloc_face_t *fc = ws->fc;
    float g[R_MAX];
    UNROLL_ROWS
    for (int a = 0; a < R_MAX; a++) z[a] = 0.0f;   /* (the levels below take no part) */
    if (l < al->n_lev) {
        const int s0 = al->lev_start[l], s1 = al->lev_start[l + 1];
        for (int q = s0; q < s1; q++) {
            const int a = fc->perm[q];
            z[a] = al->s[a] * ws->se[q];
        }
        if (s0) {   /* the levels above: their mu from the gradient on their pivots */
            g[0] = g[1] = g[2] = g[3] = g[4] = g[5] = 0.0f;   /* (stores: a loop becomes a memset call) */
            for (int q = s0; q < s1; q++)
                for (int j = 0; j < s0; j++) g[j] += fc->L[q][j] * z[fc->perm[q]];
            back_mu(al, fc, l, g, z);
        }
        float zn2 = 0.0f;
        for (int a = 0; a < s1; a++) { const float e = z[a] * al->sinv[a]; zn2 += e * e; }
        *zn = TIE_TOL * fm_sqrtf(zn2);
        return LAM_WRENCH;
    }
    if (fc->gram && !fc->ls_row) return LAM_NORM_W;
    back_mu(al, fc, al->n_lev, ws->u, z);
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
                       uint8_t *viol, int *nviol, uint8_t *tie, int *ntie)
{
    alloc_face_t *fc = ws->fc;
    int best = -1, nv = 0, nt = 0;
    float bscore = 0.0f;
    const int s0 = l < al->n_lev ? al->lev_start[l] : 0;
    const int slot = l < al->n_lev && al->lev_start[l + 1] == s0 + 1 ? face_zeta(al, fc, l) : -1;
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
        const int how = level_z(al, ws, l, z, &zn);
        const int lw = l < al->n_lev ? l : 0;
        for (int c = 0; c < nc; c++) {
            const int i = cand[c];
            float lam, tol;
            if (how == LAM_WRENCH) { lam = dot_r(al->V[i], z); tol = al->svcum[i][lw] * zn; }
            else if (how == LAM_NORM_W) { lam = dot_sub_r(x[i], al->V[i], ws->wv); tol = mult_tol; }
            else { lam = dot_acc_r(x[i], al->V[i], z); tol = mult_tol; }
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
static int face_release(const alloc_t *al, const face_ws_t *ws, const float *x, uint16_t at_min,
                        const uint8_t *ci, int nc, int least_norm, float mult_tol)
{
    uint8_t open[AR_MAX_ROTORS], viol[AR_MAX_ROTORS], v2[AR_MAX_ROTORS];
    const uint8_t *cand = ci;
    int no = nc;
    for (int l = 0; l <= al->n_lev && no; l++) {
        if (l < al->n_lev ? !((ws->dec >> l) & 1u) : !least_norm) continue;
        int nviol, keep;
        const int best = level_judge(al, ws, x, l, at_min, cand, no, mult_tol, viol, &nviol, open,
                                     &keep);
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
                                           NULL, NULL);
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
        for (int a = 0; a < R_MAX; a++) c[a] = k < ALLOC_AXES ? al->Pc[a][k] : -al->c_pref[a];
        face_solve(al, fc, c, x0, xh, &ws);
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

/* base_i + M_i . e: rotor i's unbounded optimum for the demand e (base f0);
 * inline in the -Os image too (a call per rotor in the fast path otherwise) */
static inline __attribute__((always_inline)) float unbounded_f(const alloc_t *al, const float *base, const float e[ALLOC_AXES], int i)
{
    const float *mi = al->M[i];
    return base[i] + mi[0] * e[0] + mi[1] * e[1] + mi[2] * e[2] + mi[3] * e[3] + mi[4] * e[4] + mi[5] * e[5];
}

/* f = base + M e for every rotor: into f_raw (if not NULL) as it is, into
 * f_out clamped to the bounds; 1 when each is within its bounds (FEAS_TOL)
 * and no range is closed (f_min < f_max). With base = f0 and e = v: the
 * unbounded optimum. *fmax_max: the largest f_max. */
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
static void polish_met(const alloc_t *al, const float c[R_MAX], uint16_t wmask, float *x)
{
    const int n = al->n, p = al->p;
    const float *l = al->x_lo, *u_b = al->x_hi, *tolf = al->tol_x;
    alloc_face_t fj;
    face_ws_t ws;
    memset(&fj, 0, sizeof fj);   /* (inert from p on) */
    face_factor(al, wmask, FACT_JOINT, &fj);
    float cF[R_MAX], xj[AR_MAX_ROTORS], J0[R_MAX], J1[R_MAX];
    for (int i = 0; i < n; i++) xj[i] = x[i];
    face_solve(al, &fj, c, x, xj, &ws);
    for (int j = 0; j < fj.m; j++) {
        const int i = fj.fl[j];
        if (!(xj[i] >= l[i] - tolf[i] && xj[i] <= u_b[i] + tolf[i])) return;
    }
    for (int a = 0; a < p; a++) cF[a] = c[a];
    for (int h = 0; h < fj.nh; h++)
        for (int a = 0; a < p; a++) cF[a] -= al->V[fj.hl[h]][a] * x[fj.hl[h]];
    level_costs(al, cF, wmask, x, J0);
    level_costs(al, cF, wmask, xj, J1);
    float xn2 = 0.0f;
    for (int i = 0; i < n; i++) xn2 += x[i] * x[i];
    const float xn = fm_sqrtf(xn2);
    for (int q = 0; q < al->n_lev; q++) {
        float sc = 0.0f;   /* the rounding floor of face_decide */
        for (int a = al->lev_start[q]; a < al->lev_start[q + 1]; a++) {
            const float m = al->s[a] * (fm_fabsf(c[a]) + xn);
            sc += m * m;
        }
        if (J1[q] > J0[q] + RES_FLOOR * RES_FLOOR * sc) return;
    }
    for (int i = 0; i < n; i++) x[i] = fm_clampf(xj[i], l[i], u_b[i]);
}

/* A call that spent its work on a factorisation: the previous output, the
 * held rotors at their (new) bounds and the others clamped to theirs (also
 * the next call's warm start). */
static void hold_previous(alloc_t *al, uint16_t at_min, uint16_t at_max, const float *f_min,
                          const float *f_max, alloc_result_t *out)
{
    const uint16_t held = at_min | at_max;
    for (int i = 0; i < al->n; i++)
        al->prev_f[i] = out->f_n[i] = ((held >> i) & 1u) ? (((at_max >> i) & 1u) ? f_max[i] : f_min[i])
                                                         : fm_clampf(al->prev_f[i], f_min[i], f_max[i]);
}

/* Under count_factor: spend up to lim units on the factorisation of the face
 * held = at_min | at_max (iter counts them). If the face is not ready after
 * that, or the units are all spent, the call ends here: the previous output
 * is held (hold_previous) and 1 returned. */
static int factor_or_hold(alloc_t *al, uint16_t at_min, uint16_t at_max, const float *f_min,
                          const float *f_max, int *iter, int lim, alloc_result_t *out)
{
    factor_units(al, at_min | at_max, iter, lim);
    if (*iter < lim && face_cached(al, at_min | at_max)) return 0;
    hold_previous(al, at_min, at_max, f_min, f_max, out);
    return 1;
}

/* How an active-set run (or a step of it) ended. */
typedef enum {
    RUN_ON,        /* a face is solved: the step towards its optimum is next */
    RUN_OPTIMAL,   /* x is the optimum */
    RUN_CAPPED,    /* the work bound is spent: x is the feasible best so far */
    RUN_FAST,      /* the unbounded optimum fits: out->f_n is the answer, nothing held */
    RUN_HELD       /* the work went to a factorisation: out->f_n is the previous output */
} run_end_t;

/* One active-set run (solve_pass): the working set, the iterate and the face
 * it is on, and the float32 guards against going round (file comment). */
typedef struct {
    uint16_t at_min, at_max;        /* held at f_min / f_max */
    uint16_t fixed;                 /* f_min == f_max: held at that value, never released */
    int iter;                       /* face solves (and, count_factor, factorisation units) */
    float c[R_MAX];                 /* level targets of the (clipped) demand */
    float x[AR_MAX_ROTORS];         /* the iterate, x = f - f_pref: feasible */
    float xh[AR_MAX_ROTORS];        /* the face optimum, on the face's free rotors */
    int lazy;                       /* x on the free rotors is xh clamped, not yet written */
    alloc_face_t *fc;               /* the face of the held set; NULL: the all-free face */
    face_ws_t ws;                   /* its solve */
    /* anti-cycling: a rotor released on a multiplier that the very next step
     * contradicts (it blocks at once, alpha = 0) was released on noise and is
     * banned for the rest of the call (under count_factor, while the run goes
     * on over capped calls on the face where it was banned) */
    int last_rel;                   /* the rotor just released, -1 */
    uint16_t banned, ban_face;      /* banned rotors, the held set when they were banned */
    int ban_rechecked;              /* the banned rotors were checked on another face */
    /* a working set met twice at a face optimum: noise-level least-norm
     * decisions are going round, so from then on only the wrench levels
     * release (their optimum is kept exact) */
    int n_seen, no_stage2;
    uint32_t seen[ALLOC_SEEN_MAX];
} run_t;

/* x on the free rotors of the current face made from its optimum (lazy). */
static void run_settle(const alloc_t *al, run_t *r)
{
    if (!r->lazy) return;
    r->lazy = 0;
    const int m = r->fc ? r->fc->m : al->n;
    for (int j = 0; j < m; j++) {
        const int i = r->fc ? r->fc->fl[j] : j;
        r->x[i] = fm_clampf(r->xh[i], al->x_lo[i], al->x_hi[i]);
    }
}

/* The face of the held set solved from x (which must be feasible): its
 * factorisation from the cache, or made if the work bound allows both it
 * and the solve. Returns 0 when the bound is spent (the run is capped). */
static int run_solve_face(alloc_t *al, run_t *r)
{
    const uint16_t held = r->at_min | r->at_max;
    if (r->iter >= al->max_iter) return 0;
    run_settle(al, r);   /* (before fc's slot can be reused) */
    /* under count_factor, factorisation and solve must both fit (else the
     * next call factorises first) */
    if (al->count_factor && !face_cached(al, held) &&
        (r->iter + 2 > al->max_iter || !factor_units(al, held, &r->iter, al->max_iter - 1)))
        return 0;
    r->fc = face_get(al, held, FACT_AUTO);   /* (the held rotors' x are at their bounds) */
    face_solve(al, r->fc, r->c, r->x, r->xh, &r->ws);
    r->iter++;
    return 1;
}

/* A cold start (no previous call): the unbounded optimum fu (the fast path's
 * f0 + M ve, or fu_misfit: known not to fit). If it fits, that is the answer;
 * else the run starts from it clamped to the bounds, the clamped rotors held. */
static run_end_t run_start_cold(alloc_t *al, run_t *r, const float ve[ALLOC_AXES],
                                const float *f_min, const float *f_max, const float *fu_misfit,
                                alloc_result_t *out)
{
    const float *l = al->x_lo, *u = al->x_hi, *tolf = al->tol_x;
    float fu_buf[AR_MAX_ROTORS], fmx;
    const float *fu = fu_misfit;
    r->iter = 1;
    if (!fu) {   /* (fits only when no range is closed) */
        if (fast_fit(al, al->f0, ve, f_min, f_max, out->f_n, fu_buf, &fmx)) return RUN_FAST;
        fu = fu_buf;
    }
    int feasible = 1;
    for (int i = 0; i < al->n; i++) {
        const float xi = fu[i] - al->f_pref[i];
        r->xh[i] = xi;
        if (!(xi >= l[i] - tolf[i] && xi <= u[i] + tolf[i])) feasible = 0;
    }
    if (feasible) {
        for (int i = 0; i < al->n; i++) r->x[i] = fm_clampf(r->xh[i], l[i], u[i]);
        return RUN_OPTIMAL;
    }
    for (int i = 0; i < al->n; i++) {   /* a feasible start: clamped */
        const uint16_t bit = (uint16_t)(1u << i);
        const float xi = r->xh[i];
        if (r->fixed & bit) r->x[i] = l[i];   /* held at its one value */
        else if (xi < l[i] - tolf[i]) { r->x[i] = l[i]; r->at_min |= bit; }
        else if (xi > u[i] + tolf[i]) { r->x[i] = u[i]; r->at_max |= bit; }
        else r->x[i] = fm_clampf(xi, l[i], u[i]);
    }
    return run_solve_face(al, r) ? RUN_ON : RUN_CAPPED;
}

/* A warm start: from the previous call's output, clamped to the new bounds
 * (feasible), towards the optimum of the previous call's face, so that the
 * step is an ordinary active-set step. (Clamping the new face optimum instead
 * would add every violator at once, but that is not a descent step: a capped
 * call could undo what the last one did, and a run of max_iter = 1 calls went
 * round for ~200 calls on the octo.) */
static run_end_t run_start_warm(alloc_t *al, run_t *r, const float ve[ALLOC_AXES],
                                const float *f_min, const float *f_max, const float *fu_misfit,
                                alloc_result_t *out)
{
    const uint16_t held = r->at_min | r->at_max;
    for (int i = 0; i < al->n; i++) {
        const float lo = al->x_lo[i], hi = al->x_hi[i];
        r->x[i] = ((r->at_max >> i) & 1u)   ? hi
                  : ((r->at_min >> i) & 1u) ? lo
                                            : fm_clampf(al->prev_f[i] - al->f_pref[i], lo, hi);
    }
    if (held) {
        alloc_face_t *fc = face_find(al, held);
        if (al->count_factor && !(fc && fc->zready)) {
            if (factor_or_hold(al, r->at_min, r->at_max, f_min, f_max, &r->iter, al->max_iter, out))
                return RUN_HELD;
            fc = NULL;
        }
        if (fc) face_touch(al, fc);
        else fc = face_get(al, held, FACT_AUTO);
        r->fc = fc;
        face_solve(al, fc, r->c, r->x, r->xh, &r->ws);
    } else {
        /* the all-free face: its optimum is the unbounded one, f0 + M ve, and
         * with nothing held there is no multiplier to check, so it needs no
         * factorisation (fc stays NULL: the free list is every rotor) */
        for (int i = 0; i < al->n; i++) {
            const float f = fu_misfit ? fu_misfit[i] : unbounded_f(al, al->f0, ve, i);
            r->xh[i] = f - al->f_pref[i];
        }
    }
    r->iter++;
    return RUN_ON;
}

/* The ratio test: step from x towards the face optimum xh up to the first
 * bound in the way, which joins the held set (returns 1). Returns 0 when none
 * is in the way: x is then the face optimum (made lazily: the multipliers
 * read only the held rotors' x, and the output clamps it anyway). */
static int run_step(const alloc_t *al, run_t *r)
{
    const float *l = al->x_lo, *u = al->x_hi, *tolf = al->tol_x;
    const uint8_t *flist = r->fc ? r->fc->fl : alloc_all_rotors;
    const int m_free = r->fc ? r->fc->m : al->n;
    float *x = r->x;
    const float *xh = r->xh;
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
        r->last_rel = -1;
        r->lazy = 1;
        return 0;
    }
    if (alpha < 0.0f) alpha = 0.0f;
    const uint16_t bit = (uint16_t)(1u << block);
    if (block == r->last_rel && alpha < 1e-6f) r->banned |= bit;   /* contradicted at once */
    r->last_rel = -1;
    for (int j = 0; j < m_free; j++) {
        const int i = flist[j];
        x[i] = fm_clampf(x[i] + alpha * (xh[i] - x[i]), l[i], u[i]);
    }
    if (block_up) { x[block] = u[block]; r->at_max |= bit; }
    else { x[block] = l[block]; r->at_min |= bit; }
    if (r->banned & bit) r->ban_face = r->at_min | r->at_max;
    return 1;
}

/* At the optimum of a face with held rotors: the rotor to release (its
 * lexicographic multiplier has the wrong sign), or -1 when x is the optimum.
 * The candidates are the held rotors neither fixed nor banned; the banned ones
 * are checked too, once a call, on a face other than the one where they were
 * banned (the bans guard against a release on noise going round on one face,
 * not against the multipliers of another face: a banned rotor left unchecked
 * would end the run on a point that is not the optimum). */
static int run_release(const alloc_t *al, run_t *r)
{
    const alloc_face_t *fc = r->fc;
    const uint16_t held = r->at_min | r->at_max;
    const uint32_t key = (uint32_t)r->at_min | (uint32_t)r->at_max << 16;
    for (int q = 0; q < r->n_seen; q++)
        if (r->seen[q] == key) r->no_stage2 = 1;
    if (r->n_seen < ALLOC_SEEN_MAX) r->seen[r->n_seen++] = key;
    const uint16_t skip = r->fixed | r->banned;
    const uint16_t held_banned = (uint16_t)(r->banned & held & ~r->fixed);
    const int recheck = held_banned && held != r->ban_face && !r->ban_rechecked;
    uint8_t cand[AR_MAX_ROTORS], banned[AR_MAX_ROTORS];
    int nc = 0, nb = 0;
    for (int h = 0; h < fc->nh; h++) {
        const int i = fc->hl[h];
        if (!((skip >> i) & 1u)) cand[nc++] = (uint8_t)i;
        else if ((held_banned >> i) & 1u) banned[nb++] = (uint8_t)i;
    }
    if (nc || (fc->nh && fc->n_dep) || recheck) face_decide(al, r->c, &r->ws);
    int rel = nc ? face_release(al, &r->ws, r->x, r->at_min, cand, nc, !r->no_stage2,
                                al->mult_tol) : -1;
    if (rel < 0 && recheck) {
        rel = face_release(al, &r->ws, r->x, r->at_min, banned, nb, !r->no_stage2, al->mult_tol);
        if (rel >= 0) r->banned = 0;
        r->ban_rechecked = 1;   /* (once a call: a release blocked again is a cycle) */
    }
    return rel;
}

/* The run's output f = f_pref + x (also the next call's warm start, prev_f):
 * held rotors exactly at their bounds, the others clamped to theirs. */
static void run_output(alloc_t *al, const run_t *r, const float *f_min, const float *f_max,
                       alloc_result_t *out)
{
    /* (lazy: the face's free rotors take its optimum, as run_settle would make it) */
    const uint16_t all = 0xffffu, from_xh = !r->lazy ? 0 : r->fc ? (uint16_t)~r->fc->key : all;
    for (int i = 0; i < al->n; i++) {
        float f;
        if ((r->at_max >> i) & 1u) {
            f = f_max[i];
        } else if ((r->at_min >> i) & 1u) {
            f = f_min[i];
        } else {
            const float xi = ((from_xh >> i) & 1u) ? fm_clampf(r->xh[i], al->x_lo[i], al->x_hi[i]) : r->x[i];
            f = fm_clampf(al->f_pref[i] + xi, f_min[i], f_max[i]);
        }
        al->prev_f[i] = out->f_n[i] = f;
    }
}

/* A run starts: the working set from the previous call's (the fixed rotors
 * held at f_min), the guards (carried over from a capped call under
 * count_factor) and the level targets c = Pc ve - c_pref. */
static void run_init(const alloc_t *al, run_t *r, const float ve[ALLOC_AXES], uint16_t fixed)
{
    r->fixed = fixed;
    r->iter = 0;
    r->lazy = 0;
    r->fc = NULL;
    r->n_seen = r->no_stage2 = 0;
    r->ban_rechecked = 0;
    r->last_rel = -1;
    r->banned = r->ban_face = 0;
    const uint16_t warm_min = al->have_prev ? al->prev_at_min : 0;
    const uint16_t warm_max = al->have_prev ? al->prev_at_max : 0;
    r->at_min = (uint16_t)((warm_min & ~fixed) | fixed);
    r->at_max = (uint16_t)(warm_max & ~fixed & ~warm_min);
    if (al->have_prev && al->count_factor) {
        /* under a work bound the release, its contradiction and the check
         * that skips the banned rotor fall in different calls: the last
         * capped call's guards go on (else that cycle never ends OK), a ban
         * only on its face */
        r->last_rel = al->carry.last_rel;
        if ((al->prev_at_min | al->prev_at_max) == al->carry.ban_face) {
            r->banned = al->carry.banned;
            r->ban_face = al->carry.ban_face;
        }
    }
    UNROLL_ROWS
    for (int a = 0; a < R_MAX; a++) {   /* (planar: Pc's fx, fy columns are 0) */
        float t = 0.0f;
        if (a < al->p) {
            t = -al->c_pref[a];
            if (!al->planar) t = (t + al->Pc[a][0] * ve[0]) + al->Pc[a][1] * ve[1];
            t = (((t + al->Pc[a][2] * ve[2]) + al->Pc[a][3] * ve[3]) + al->Pc[a][4] * ve[4]) + al->Pc[a][5] * ve[5];
        }
        r->c[a] = t;
    }
}

/* A run ends: its output (and prev_f) and the record of it in *out; the
 * guards go on to the next call when it was capped. */
static alloc_status_t run_finish(alloc_t *al, run_t *r, run_end_t end, const float *f_min,
                                 const float *f_max, alloc_result_t *out)
{
    if (end == RUN_OPTIMAL || end == RUN_CAPPED) run_output(al, r, f_min, f_max, out);
    else if (end == RUN_FAST) for (int i = 0; i < al->n; i++) al->prev_f[i] = out->f_n[i];
    /* (RUN_HELD: hold_previous wrote prev_f) */
    const alloc_status_t status = end == RUN_OPTIMAL || end == RUN_FAST ? ALLOC_OK : ALLOC_CAPPED;
    out->at_min = r->at_min;
    out->at_max = r->at_max;
    out->iterations = r->iter;
    out->status = status;
    const int carry = status == ALLOC_CAPPED;   /* (an optimum starts the next call afresh) */
    al->carry.last_rel = (int8_t)(carry ? r->last_rel : -1);
    al->carry.banned = carry ? r->banned : 0;
    al->carry.ban_face = carry ? r->ban_face : 0;
    return status;
}

/* One active-set run for the wanted wrench ve from the previous call's face
 * (cold: from the unbounded optimum): each face optimum is either blocked by
 * the first bound on the way (which joins the held set) or checked for a
 * rotor to release. fixed: the rotors whose range is closed; fu_misfit: the
 * unbounded optimum for ve when it is known already not to fit (else NULL).
 * Fills f_n, at_min, at_max, iterations and status of *out, and prev_f. */
static alloc_status_t solve_pass(alloc_t *al, const float ve[ALLOC_AXES], const float *f_min,
                                 const float *f_max, uint16_t fixed, const float *fu_misfit,
                                 alloc_result_t *out)
{
    run_t r;
    run_init(al, &r, ve, fixed);
    run_end_t end = al->have_prev ? run_start_warm(al, &r, ve, f_min, f_max, fu_misfit, out)
                                  : run_start_cold(al, &r, ve, f_min, f_max, fu_misfit, out);
    while (end == RUN_ON) {
        if (!run_step(al, &r)) {   /* at the face optimum */
            const int rel = r.fc ? run_release(al, &r) : -1;   /* (all free: nothing held) */
            if (rel < 0) {
                if (r.fc && r.fc->nh && r.fc->n_dep && r.ws.leak_only) {
                    run_settle(al, &r);
                    polish_met(al, r.c, r.at_min | r.at_max, r.x);
                }
                end = RUN_OPTIMAL;
                break;
            }
            r.last_rel = rel;
            r.at_min &= (uint16_t)~(1u << rel);
            r.at_max &= (uint16_t)~(1u << rel);
        }
        if (!run_solve_face(al, &r)) end = RUN_CAPPED;
    }
    return run_finish(al, &r, end, f_min, f_max, out);
}

/* The demand each axis alone could reach within the bounds: v clipped to the
 * reach (strict priority), or v as it is (no_demand_clip). Returns whether
 * the clip moved it. */
static int clip_demand(const alloc_t *al, const float v[ALLOC_AXES], float ve[ALLOC_AXES])
{
    int clipped = 0;
    if (!al->clip) {
        memcpy(ve, v, sizeof(float) * ALLOC_AXES);
        return 0;
    }
    int k = ALLOC_FX;
    if (al->planar) {   /* (the reach of fx, fy is 0) */
        ve[ALLOC_FX] = ve[ALLOC_FY] = 0.0f;
        clipped = v[ALLOC_FX] != 0.0f || v[ALLOC_FY] != 0.0f;
        k = ALLOC_FZ;
    }
    for (; k < ALLOC_AXES; k++) {
        ve[k] = fm_clampf(v[k], al->reach_lo[k], al->reach_hi[k]);
        clipped |= ve[k] != v[k];
    }
    return clipped;
}

/* The real-time bound (max_iter 1 with count_factor) and a previous face whose
 * factorisation (or zetas) is not ready: the call's one unit of work goes to
 * it and the call returns the previous output (solve_pass would do the same
 * after the reach, the clip and the targets, which it then does not use). The
 * fixed set is the last reach's; a rotor that has just closed its range is
 * held from the next call on. The saturation flags use the last reach too.
 * Returns 0 when the face is ready (the call is an ordinary one). */
static int rt_factor_call(alloc_t *al, const float v[ALLOC_AXES], const float *f_min,
                          const float *f_max, alloc_result_t *out)
{
    const uint16_t fx = al->fixed;
    const uint16_t at_min = (uint16_t)((al->prev_at_min & ~fx) | fx);
    const uint16_t at_max = (uint16_t)(al->prev_at_max & ~fx & ~al->prev_at_min);
    if (face_cached(al, at_min | at_max)) return 0;
    int iter = 0;
    factor_or_hold(al, at_min, at_max, f_min, f_max, &iter, 1, out);   /* (always holds) */
    out->at_min = at_min;
    out->at_max = at_max;
    out->iterations = iter;
    out->status = ALLOC_CAPPED;
    finish(al, v, out);
    return 1;
}

/* A call the fast path did not answer: the reach, the clip and an active-set
 * run. fu: the unbounded optimum for v when it is known not to fit (else
 * NULL). */
static void solve_saturated(alloc_t *al, const float v[ALLOC_AXES], const float *f_min,
                            const float *f_max, const float *fu, alloc_result_t *out)
{
    /* (in flight the bounds follow the battery voltage on every call, so the
     * reach is not cached: recomputing it costs what comparing the bounds
     * with the cached ones and the copy would) */
    update_reach(al, f_min, f_max);
    float ve[ALLOC_AXES];
    const int clipped = clip_demand(al, v, ve);
    solve_pass(al, ve, f_min, f_max, al->fixed, clipped ? NULL : fu, out);
    al->prev_clipped = (uint8_t)clipped;
    finish(al, v, out);
}

alloc_status_t alloc_solve(alloc_t *al, const float v[ALLOC_AXES], const float *f_min,
                           const float *f_max, alloc_result_t *out)
{
    if (!al->configured) {
        memset(out, 0, sizeof *out);
        out->status = ALLOC_ERR_CONFIG;
        return ALLOC_ERR_CONFIG;
    }
    for (int i = 0; i < al->n; i++) {
        /* finite, 0 <= lo <= hi (NaN fails every comparison) */
        const float lo = f_min[i], hi = f_max[i];
        if (!(lo >= 0.0f && lo <= hi && hi <= FLT_MAX))
            return fail_safe(al, f_min, f_max, 0, ALLOC_ERR_BOUNDS, out);
    }
    /* every v_k finite: an infinity or NaN makes the sum of v_k * 0 a NaN */
    float nan_v = 0.0f;
    for (int k = 0; k < ALLOC_AXES; k++) nan_v += v[k] * 0.0f;
    if (nan_v != 0.0f) return fail_safe(al, f_min, f_max, 1, ALLOC_ERR_INPUT, out);

    const uint16_t prev_held = al->have_prev ? (uint16_t)(al->prev_at_min | al->prev_at_max) : 0;
    float fu[AR_MAX_ROTORS];
    int fast = 0;   /* 1: the fast path's answer; -1: fu, the unbounded optimum for v, does not fit */
    if (al->count_factor && al->max_iter == 1 && prev_held && rt_factor_call(al, v, f_min, f_max, out)) {
        /* (the call's unit went to a factorisation) */
    } else if (!prev_held && !(al->have_prev && al->prev_clipped) &&
               (fast = fast_attained(al, v, f_min, f_max, out, fu)) > 0) {
        /* the reach (and the clip) can wait for a call that needs them */
        al->prev_clipped = 0;
        al->carry.last_rel = -1;
        al->carry.banned = al->carry.ban_face = 0;
        for (int i = 0; i < al->n; i++) al->prev_f[i] = out->f_n[i];
    } else {
        solve_saturated(al, v, f_min, f_max, fast < 0 ? fu : NULL, out);
    }
    al->prev_at_min = out->at_min;   /* (each left prev_f = out->f_n) */
    al->prev_at_max = out->at_max;
    al->have_prev = 1;
    return out->status;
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

