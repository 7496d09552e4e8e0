/* mixer/alloc.h - bounded wrench allocation: wanted body wrench -> rotor thrusts.
 *
 * Problem (B = the 6 x N effectiveness matrix, column i = the wrench per newton
 * of rotor i, seed Eq. 9 per unit thrust; W = diag(w) > 0):
 *
 *   primary    minimise  J1(f) = sum_k w_k (B f - v)_k^2   over  f_min <= f <= f_max
 *   secondary  among the minimisers of J1, minimise  J2(f) = ||f - f_pref||^2
 *
 * solved exactly (lexicographically, no regularisation weight) by a primal
 * active-set method in the coordinates of the SVD of W^1/2 B computed on
 * configure. Float32 throughout, no heap, all state in alloc_t.
 *
 * Where the primary optimum is not unique (N > rank B, or bounds that leave a
 * free rotor subset able to move without changing the wrench) the secondary
 * picks the one nearest f_pref. f_pref defaults to 0: the least squared thrust
 * (an electrical power proxy, the classic pseudo-inverse mixer). On symmetric
 * airframes equal thrusts give pure fz, so any uniform f_pref gives the same
 * answer as 0 while no bound is active. A mixer should pass the mid-range
 * thrust: it keeps margin where the primary leaves freedom, and on an
 * omnicopter (whose all-ones null vector makes f_pref matter everywhere) the
 * least-norm answer would otherwise need negative thrusts at hover.
 *
 * Strict priority (the default; no_demand_clip = 1 solves the raw problem
 * above). Weighted least squares trades axes in proportion to the weights *and
 * to the size of the misses*, so a huge yaw demand would in the end outweigh
 * any weight ratio. So the axes are grouped into priority levels - axes of
 * equal normalised priority prio_k (below), highest first: by default
 * roll/pitch, then yaw, then the forces - and the problem is solved
 * lexicographically over the levels: J over the highest level's axes is
 * minimised, then J over the next level's among its minimisers, ..., then
 * ||f - f_pref||^2; within a level the weights trade as above. This is the
 * limit of the weighted problem as the weight ratios between levels go to
 * infinity, solved exactly in one active-set run (no re-solves; a miss of a
 * higher level is never traded for a lower one). Each axis of v is first
 * clipped to the interval that axis alone could reach within the bounds, so
 * that a miss within a level is at most the axis's own authority.
 * single_level = 1 keeps the clip but one level (the weights alone trade
 * between the groups).
 *
 * Default weights (alloc_config_t.weight[k] == 0): w_k = prio_k / a_k^2 with
 * prio = (fx, fy, fz: 1; tx, ty: 1e4; tz: 1e2) and a_k the RMS over rotors of
 * row k of B, pooled per group (forces; roll+pitch; yaw) so that an axis with
 * (almost) no authority is not inflated. Dividing by a_k^2 makes the
 * priorities unit-free: N and N m differ, and per newton of rotor thrust a
 * rotor moves fz by ~1 N, roll by ~its arm (0.1-0.3 m) and yaw by ~kappa
 * (0.01-0.02 m), so raw SI weights of (1, 1e4, 1e2) would in fact put yaw 40x
 * *below* thrust on a 0.12 m quad. With normalisation a miss of a fraction x of
 * an axis's authority costs prio_k x^2 whatever the size of the vehicle; the
 * distinct values of prio_k define the levels. Explicit weights are SI (1/N^2,
 * 1/(N m)^2), e.g. airframe alloc_weight[]; their prio_k group them likewise.
 *
 * Work per call. Where the unbounded optimum fits the bounds and attains v
 * (the fast path) a call is one N x 6 matrix-vector product and its checks.
 * Otherwise a call runs the active set from the previous call's working set
 * and output (warm start): face solves, each a cached or new factorisation of
 * the face (the held set) and a solve with its multiplier check; max_iter
 * face solves bound a call, and a call so capped returns a feasible best so
 * far (ALLOC_CAPPED) that the next call improves. The M4 instruction counts
 * and how they were measured: README.md (allocation cost) and
 * tests/bench/alloc_m4. */
#ifndef MIXER_ALLOC_H
#define MIXER_ALLOC_H

#include <stdint.h>
#include "model/config.h"

#define ALLOC_AXES 6                   /* fx fy fz (N), tx ty tz (N m), body frame */
enum { ALLOC_FX, ALLOC_FY, ALLOC_FZ, ALLOC_TX, ALLOC_TY, ALLOC_TZ };
#define ALLOC_AXIS_BIT(k) (1u << (k))  /* bits of alloc_result_t.sat_axes */

typedef enum {
    ALLOC_OK = 0,            /* KKT optimum of the (clipped) problem */
    ALLOC_CAPPED = 1,        /* iteration cap reached: feasible best-so-far, usable */
    ALLOC_ERR_INPUT = -1,    /* wanted wrench not finite: safe output (see alloc_solve) */
    ALLOC_ERR_BOUNDS = -2,   /* a bound not finite, < 0, or f_min > f_max: safe output */
    ALLOC_ERR_CONFIG = -3    /* not configured, or bad configuration */
} alloc_status_t;

/* What alloc_configure needs; zero-initialise, then fill B and n_rotors. */
typedef struct {
    int n_rotors;                          /* 1..AR_MAX_ROTORS */
    float B[ALLOC_AXES][AR_MAX_ROTORS];    /* wrench per newton: N/N and N m/N */
    float weight[ALLOC_AXES];              /* w_k; 0 = default for that axis */
    const float *f_pref_n;                 /* secondary target (N values), NULL = all 0 */
    int max_iter;                          /* face solves per call; 0 = 2N + 4 */
    int count_factor;                      /* 0: a factorisation is free; 1: a face
                                              factorisation (a face not in the cache)
                                              counts as a face solve toward max_iter,
                                              so max_iter bounds a call's work
                                              (ALLOC_RT_*); 2: the Gram try and, where
                                              it is unsafe, the orthogonalisation count
                                              one each */
    int no_demand_clip;                    /* 1: solve the raw problem: one level, no clip */
    int single_level;                      /* 1: keep the clip but one weighted level
                                              (no strict priority between the levels) */
} alloc_config_t;

/* The per-call work bound recommended for a real-time loop: max_iter and
 * count_factor of alloc_config_t. A call then does one unit of work: a face
 * solve with its multiplier check, a Gram factorisation, (where the Gram is
 * unsafe) the orthogonalisation, or the face's zetas and tie ratios (what
 * makes the multiplier check of its one-row levels a comparison per rotor),
 * so its time has a fixed bound (for the M4 figures see README.md). A call
 * whose unit is a factorisation (or the zetas) returns the previous output,
 * clamped to the new bounds, with unmet and sat_axes against its clamped
 * thrusts and the last reach; the all-free face needs no factorisation (its
 * optimum is the unbounded one). Under the bound the least-norm level does
 * not choose among a level's violators (a second sweep); the wrench levels
 * below still do. Every call's output is feasible, and a run of calls on a
 * fixed demand never gets worse (lexicographically) and goes on towards the
 * exact optimum (ALLOC_OK once a call certifies it); until then a rotor may be
 * up to its whole range away from the optimum. */
#define ALLOC_RT_MAX_ITER 1
#define ALLOC_RT_COUNT_FACTOR 2

#define ALLOC_ZETA 2                       /* one-row deciding levels kept per face (yaw, thrust) */
/* Face factorisations kept between calls (LRU): 2, so that a flicker between
 * two neighbouring faces needs no refactorisation. */
#define ALLOC_FACE_CACHE 2

/* The factorisation of one face (a function of the held set only, so it is
 * reused across iterations, desired wrenches and bounds). Rows are the level
 * rows of alloc_t in pivot order ("positions"); positions p.. are inert
 * (perm the identity there, L, dinv, s_dependent, Qt zero). */
typedef struct {
    uint16_t key;                          /* held set: bit i = rotor i at a bound */
    uint8_t age;                           /* 0 = empty; else larger = more recent */
    uint8_t n_dep;                         /* dependent rows */
    uint8_t gram;                          /* factorised from the Gram: no Qt, x_F = V_F w */
    uint8_t zready;                        /* its zetas made (count_factor: a unit of work) */
    uint8_t ls_row;                        /* bit q: position q is in a least-squares level
                                              (one with pivots and dependent rows) */
    uint8_t ls_qr;                         /* one has several pivots: they all take their
                                              QR when used (else the weights ow, oh) */
    uint8_t perm[ALLOC_AXES];              /* position -> row */
    uint8_t m, nh;                         /* free and held rotors */
    uint8_t fl[AR_MAX_ROTORS], hl[AR_MAX_ROTORS]; /* their indices */
    uint8_t nacc[ALLOC_AXES];              /* accepted pivots per level */
    float L[ALLOC_AXES][ALLOC_AXES];       /* V_F^T = L Q (rows by position, lower trapezoidal) */
    float dinv[ALLOC_AXES];                /* 1 / L[j][j], 0 at a dependent position */
    float s_dependent[ALLOC_AXES];         /* s of the row at a dependent position, 0 at a pivot */
    float amp;                             /* 1 / the smallest L[j][j]: error amplification */
    float Qt[AR_MAX_ROTORS][ALLOC_AXES];   /* Q^T (orthogonalised faces): free rotor i, position j */
    /* a least-squares level with one pivot, by position: its solution's
     * weights S h / h.h and h (h = S T, its rows of L on the pivot, scaled) */
    float ow[ALLOC_AXES], oh[ALLOC_AXES];
    /* a level l of one row and no pivot: its multipliers are lambda_i =
     * V_i . (om zeta[q]) with zlev[q] = l (om: the level's weighted
     * residual), made on first use and kept with the face */
    uint8_t zlev[ALLOC_ZETA];              /* the level of each slot, 0xff = free */
    float zeta[ALLOC_ZETA][ALLOC_AXES];    /* z per unit om, by row */
    float zeta_scaled_norm[ALLOC_ZETA];    /* ||S^-1 zeta|| */
    float zrat[ALLOC_ZETA][AR_MAX_ROTORS]; /* held rotor i: (V_i . zeta) / its tie tolerance */
} alloc_face_t;

/* An active-set run's guards against going round, carried from a capped call
 * to the next (count_factor): the rotor last released, the rotors banned
 * (released on noise) and the held set where they were banned. */
typedef struct {
    int8_t last_rel;
    uint16_t banned, ban_face;
} alloc_carry_t;

/* The allocator: configuration, precomputed factors, warm-start memory. */
typedef struct {
    int configured;
    int n;                                 /* rotors */
    int planar;                            /* rows fx, fy of B are zero (flat multirotors):
                                              their sums are skipped */
    int r;                                 /* rank of B (independent level rows, all free) */
    int p;                                 /* level rows (sum of the levels' ranks) */
    int n_lev;                             /* priority levels (1 for the raw problem) */
    uint8_t lev_start[ALLOC_AXES + 1];     /* rows of level l: lev_start[l] .. lev_start[l+1]-1 */
    uint8_t lev_axes[ALLOC_AXES];          /* bit k: axis k belongs to level l */
    uint8_t lev_of[ALLOC_AXES];            /* the level of row (position) a */
    int max_iter;
    int count_factor;
    uint16_t orth_key;                     /* count_factor 2: the face whose Gram was unsafe */
    uint8_t orth_due;                      /* ... and is to be orthogonalised next */
    int clip;
    float B[ALLOC_AXES][AR_MAX_ROTORS];
    float w[ALLOC_AXES];                   /* weights in use */
    float prio[ALLOC_AXES];                /* w_k a_k^2: normalised priority (above) */
    float f_pref[AR_MAX_ROTORS];
    /* Per level l the SVD W_l^1/2 B_l = U_l S_l V_l^T of its rows, kept as
     * p rows a: V[i][a] (rotor i), s[a], and Pc (p x 6) so that level l reads
     * J_l = sum_{a in l} s_a^2 (V_a . x - c_a)^2 + const, x = f - f_pref,
     * c = Pc v - c_pref. Rows of one level are orthonormal over the rotors.
     * Rows p.. are zero (the solver's row loops run over all ALLOC_AXES). */
    float V[AR_MAX_ROTORS][ALLOC_AXES];
    float s[ALLOC_AXES];
    float sinv[ALLOC_AXES];                /* 1 / s */
    float Pc[ALLOC_AXES][ALLOC_AXES];
    float c_pref[ALLOC_AXES];              /* Pc B f_pref */
    float Gfull[ALLOC_AXES][ALLOC_AXES];   /* sum_i V_i V_i^T, lower triangle (identity blocks) */
    float svcum[AR_MAX_ROTORS][ALLOC_AXES];/* ||S V_i|| over the rows of levels 0..l */
    /* fast path: f = f0 + M v is the unbounded lexicographic optimum */
    float M[AR_MAX_ROTORS][ALLOC_AXES];    /* the (hierarchical) weighted pseudo-inverse of B */
    float f0[AR_MAX_ROTORS];               /* f_pref - M B f_pref */
    float bnorm[ALLOC_AXES];               /* sum_i |B_ki|: the scale of B f on axis k */
    /* from the bounds of the last call that needed them (not a fast-path call):
     * the per-axis reach for the demand clip, */
    float reach_lo[ALLOC_AXES], reach_hi[ALLOC_AXES];
    float sat_thr[ALLOC_AXES];             /* SAT_TOL of the reach (+ a floor) */
    /* the bounds in the solver's coordinates x = f - f_pref with their
     * feasibility slack, */
    float x_lo[AR_MAX_ROTORS], x_hi[AR_MAX_ROTORS], tol_x[AR_MAX_ROTORS];
    float mult_tol;                        /* the least-norm multiplier noise, */
    uint16_t fixed;                        /* bit i: f_min_i == f_max_i */
    /* warm start */
    uint16_t prev_at_min, prev_at_max;     /* active set of the last good solve */
    uint8_t prev_clipped;                  /* the last call's demand was clipped: the next
                                              one goes to the reach without trying v as it is */
    float prev_f[AR_MAX_ROTORS];
    int have_prev;
    alloc_carry_t carry;                   /* count_factor: a capped call's guards */
    uint8_t face_clock;                    /* LRU clock of the face cache */
    alloc_face_t face[ALLOC_FACE_CACHE];
} alloc_t;

typedef struct {
    float f_n[AR_MAX_ROTORS];              /* rotor thrusts, within the bounds, N */
    float wrench[ALLOC_AXES];              /* B f achieved */
    float unmet[ALLOC_AXES];               /* v - B f (against the unclipped v) */
    uint8_t sat_axes;                      /* bit k: a bound is active and |unmet_k| is
                                              above 1e-4 of axis k's reach (anti-windup) */
    uint16_t at_min, at_max;               /* final active set: bit i = rotor i at a bound */
    int iterations;                        /* face solves used (fast path = 1), plus the
                                              factorisations with count_factor */
    alloc_status_t status;
} alloc_result_t;

/* Rank / controllable-directions report of a wrench map (unweighted). */
typedef struct {
    int rank;
    float sigma[ALLOC_AXES];               /* singular values of B, descending */
    /* rows 0..rank-1: orthonormal basis of the controllable wrench subspace
     * range(B); rows rank..5: orthonormal basis of its complement. */
    float basis[ALLOC_AXES][ALLOC_AXES];
    uint8_t uncontrollable_axes;           /* bit k: e_k has more than half of its
                                              length in the complement */
} alloc_rank_t;

/* Precompute the factors for B and the weights. Returns 0, or ALLOC_ERR_CONFIG
 * (bad n, non-finite entry, weight < 0, B zero); *al is then unusable. Forgets
 * the warm start. Cost: a Jacobi SVD, O(N 6^2) per sweep, a few sweeps. */
int alloc_configure(alloc_t *al, const alloc_config_t *cfg);

/* One allocation. v: wanted wrench (6); f_min, f_max: bounds (N values each),
 * 0 <= f_min <= f_max. Warm-starts from the previous active set. Always fills
 * *out with a feasible f; on an error status f is the previous output clamped
 * to the new bounds (f_min when there is none; with bad bounds the previous f
 * unclamped, or 0), unmet = 0, sat_axes = all six (so integrators freeze), the
 * warm start is kept, and the status says what was wrong. Returns out->status. */
alloc_status_t alloc_solve(alloc_t *al, const float v[ALLOC_AXES], const float *f_min,
                           const float *f_max, alloc_result_t *out);

/* alloc_solve under a per-call work bound instead of the configured one
 * (max_iter face solves, count_factor as in alloc_config_t; 0 = the
 * configured values): a real-time loop passes ALLOC_RT_MAX_ITER and
 * ALLOC_RT_COUNT_FACTOR for its per-period solve and keeps alloc_solve, exact,
 * for one-off solves on the same allocator. */
alloc_status_t alloc_solve_bounded(alloc_t *al, const float v[ALLOC_AXES], const float *f_min,
                                   const float *f_max, int max_iter, int count_factor,
                                   alloc_result_t *out);

/* Forget the warm start (the next solve starts cold from the fast path). */
void alloc_reset(alloc_t *al);

/* Rank, singular values and subspace bases of B (6 x n). rel_tol: singular
 * values <= rel_tol * sigma_max count as zero (0 = 1e-5). Returns the rank, or
 * -1 for bad input. */
int alloc_rank_report(const float B[ALLOC_AXES][AR_MAX_ROTORS], int n, float rel_tol,
                      alloc_rank_t *out);

#endif
