/* tests/test_alloc.c - the bounded allocator (mixer/alloc.[ch]) against independent truth:
 * brute-force enumeration of all 3^N active sets in double, KKT conditions
 * evaluated in double, analytic hover/null-space cases, the geometry of the
 * airframes (which wrench directions a planar multirotor cannot make), and the
 * documented error bound of the fixed-point fast path. */
#include "tests/harness.h"

#include <stdint.h>
#include <stdlib.h>
#include "mixer/alloc.h"
#include "mixer/alloc_fixed.h"
#include "mixer/effectiveness.h"
#include "model/airframe.h"
#include "model/fmath.h"
#include "model/model.h"

#define NMAX AR_MAX_ROTORS
#define T_PI 3.14159265358979323846

/* ---- geometry: B from rotor positions, axes and spins (seed Eq. 9 per newton) ---- */

typedef struct {
    int n;
    double p[NMAX][3], k[NMAX][3];
    int spin[NMAX];
    double kappa;
} geom_t;

static void geom_B(const geom_t *g, float B[6][NMAX])
{
    memset(B, 0, sizeof(float) * 6 * NMAX);
    for (int i = 0; i < g->n; i++) {
        const double *p = g->p[i], *k = g->k[i];
        double t[3] = {p[1] * k[2] - p[2] * k[1], p[2] * k[0] - p[0] * k[2],
                       p[0] * k[1] - p[1] * k[0]};
        for (int a = 0; a < 3; a++) {
            B[a][i] = (float)k[a];
            B[3 + a][i] = (float)(t[a] + g->kappa * g->spin[i] * k[a]);
        }
    }
}

/* flat ring of n rotors, axes +z, spins alternating cw/ccw from cw */
static geom_t geom_ring(int n, double arm_m, double first_deg)
{
    geom_t g;
    memset(&g, 0, sizeof g);
    g.n = n;
    g.kappa = 0.016;
    for (int i = 0; i < n; i++) {
        double a = (first_deg - 360.0 / n * i) * T_PI / 180.0;
        g.p[i][0] = arm_m * cos(a);
        g.p[i][1] = arm_m * sin(a);
        g.k[i][2] = 1.0;
        g.spin[i] = (i % 2 == 0) ? 1 : -1;
    }
    return g;
}

/* quad x of the seed's Eq. 23: (+,+) cw, (+,-) ccw, (-,-) cw, (-,+) ccw */
static geom_t geom_quad(void) { return geom_ring(4, 0.17, 45.0); }
static geom_t geom_hexa(void) { return geom_ring(6, 0.275, 30.0); }
static geom_t geom_octo(void) { return geom_ring(8, 0.30, 22.5); }

/* hexa with each rotor canted about its arm by +-30 deg alternately */
static geom_t geom_tilted_hexa(void)
{
    geom_t g = geom_hexa();
    const double c = cos(T_PI / 6), s = sin(T_PI / 6);
    for (int i = 0; i < 6; i++) {
        double r[3] = {g.p[i][0] / 0.275, g.p[i][1] / 0.275, 0.0};
        double rxz[3] = {r[1], -r[0], 0.0};  /* r x z */
        double sg = (i % 2 == 0) ? 1.0 : -1.0;
        for (int a = 0; a < 3; a++) g.k[i][a] = (a == 2 ? c : 0.0) + sg * s * rxz[a];
    }
    return g;
}

/* rotors at the cube corners c (0.15 m), axes along the diagonal with x and z
 * swapped, k = (c_z, c_y, c_x)/sqrt3, spins of firmware/airframes/omnicopter.af */
static geom_t geom_omni(void)
{
    static const int corner[8][3] = {{1, 1, 1},  {1, -1, 1},  {-1, -1, 1},  {-1, 1, 1},
                                     {1, 1, -1}, {1, -1, -1}, {-1, -1, -1}, {-1, 1, -1}};
    static const int spin[8] = {1, -1, 1, -1, -1, 1, -1, 1};
    geom_t g;
    memset(&g, 0, sizeof g);
    g.n = 8;
    g.kappa = 0.016;
    for (int i = 0; i < 8; i++) {
        for (int a = 0; a < 3; a++) g.p[i][a] = 0.15 * corner[i][a];
        g.k[i][0] = corner[i][2] / sqrt(3.0);
        g.k[i][1] = corner[i][1] / sqrt(3.0);
        g.k[i][2] = corner[i][0] / sqrt(3.0);
        g.spin[i] = spin[i];
    }
    return g;
}

/* ---- deterministic random numbers ---- */

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double urand(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}
static double urange(double a, double b) { return a + (b - a) * urand(); }

static geom_t geom_random(int n)
{
    geom_t g;
    memset(&g, 0, sizeof g);
    g.n = n;
    g.kappa = urange(0.005, 0.03);
    for (int i = 0; i < n; i++) {
        double k[3], nn;
        for (int a = 0; a < 3; a++) g.p[i][a] = urange(-0.3, 0.3);
        do {
            for (int a = 0; a < 3; a++) k[a] = urange(-1, 1);
            k[2] += 0.8;
            nn = sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2]);
        } while (nn < 0.2);
        for (int a = 0; a < 3; a++) g.k[i][a] = k[a] / nn;
        g.spin[i] = urand() < 0.5 ? 1 : -1;
    }
    return g;
}

/* ---- a problem and its double-precision truth ---- */

typedef struct {
    int n;
    float B[6][NMAX];
    float w[6];                 /* the weights the allocator uses (al.w) */
    float fmin[NMAX], fmax[NMAX], fpref[NMAX];
    float v[6];                 /* the wanted wrench as the solver sees it (after any clip) */
} prob_t;

static double J1_of(const prob_t *P, const double *f)
{
    double J = 0.0;
    for (int k = 0; k < 6; k++) {
        double e = -(double)P->v[k];
        for (int i = 0; i < P->n; i++) e += (double)P->B[k][i] * f[i];
        J += (double)P->w[k] * e * e;
    }
    return J;
}
static double J1_of_f(const prob_t *P, const float *f)
{
    double fd[NMAX];
    for (int i = 0; i < P->n; i++) fd[i] = f[i];
    return J1_of(P, fd);
}
static double J2_of(const prob_t *P, const double *f)
{
    double J = 0.0;
    for (int i = 0; i < P->n; i++) J += (f[i] - P->fpref[i]) * (f[i] - P->fpref[i]);
    return J;
}

/* Cholesky solve of the m x m SPD system H x = b (double). */
static int chol_solve(double H[NMAX][NMAX], int m, double *b, double *x)
{
    double L[NMAX][NMAX];
    for (int i = 0; i < m; i++)
        for (int j = 0; j <= i; j++) {
            double s = H[i][j];
            for (int t = 0; t < j; t++) s -= L[i][t] * L[j][t];
            if (i == j) {
                if (!(s > 0.0)) return -1;
                L[i][i] = sqrt(s);
            } else {
                L[i][j] = s / L[j][j];
            }
        }
    double y[NMAX];
    for (int i = 0; i < m; i++) {
        double s = b[i];
        for (int t = 0; t < i; t++) s -= L[i][t] * y[t];
        y[i] = s / L[i][i];
    }
    for (int i = m - 1; i >= 0; i--) {
        double s = y[i];
        for (int t = i + 1; t < m; t++) s -= L[t][i] * x[t];
        x[i] = s / L[i][i];
    }
    return 0;
}

/* Brute force: every assignment of each rotor to {lower, upper, free}; on each
 * face the regularised least squares min J1 + delta J2 with delta = 1e-11 of
 * the largest diagonal of B^T W B (double Cholesky); keep the feasible face
 * optimum of least J1 + delta J2. A strictly convex problem's optimum is the
 * optimum of its own face, and every feasible face optimum is a feasible point,
 * so the least one is the global optimum, which for delta -> 0 tends to the
 * lexicographic (J1, then J2) optimum. Returns the number of feasible faces
 * whose multipliers also satisfy KKT (a consistency check of the truth). */
static int brute_force(const prob_t *P, double *fbest, double *J1best)
{
    const int n = P->n;
    double A[6][NMAX], dmax = 0.0;
    for (int k = 0; k < 6; k++)
        for (int i = 0; i < n; i++) A[k][i] = sqrt((double)P->w[k]) * P->B[k][i];
    for (int i = 0; i < n; i++) {
        double d = 0.0;
        for (int k = 0; k < 6; k++) d += A[k][i] * A[k][i];
        if (d > dmax) dmax = d;
    }
    const double delta = 1e-11 * dmax;
    double bw[6];
    for (int k = 0; k < 6; k++) bw[k] = sqrt((double)P->w[k]) * P->v[k];
    long total = 1;
    for (int i = 0; i < n; i++) total *= 3;
    double best = INFINITY;
    int kkt_ok = 0;
    for (long code = 0; code < total; code++) {
        int state[NMAX], fidx[NMAX], m = 0;
        long c = code;
        double f[NMAX];
        for (int i = 0; i < n; i++) {
            state[i] = (int)(c % 3);
            c /= 3;
            if (state[i] == 0) f[i] = P->fmin[i];
            else if (state[i] == 1) f[i] = P->fmax[i];
            else fidx[m++] = i;
        }
        if (m > 0) {
            double H[NMAX][NMAX], g[NMAX], xs[NMAX], res[6];
            for (int k = 0; k < 6; k++) {
                res[k] = bw[k];
                for (int i = 0; i < n; i++)
                    if (state[i] != 2) res[k] -= A[k][i] * f[i];
                for (int a = 0; a < m; a++) res[k] -= A[k][fidx[a]] * P->fpref[fidx[a]];
            }
            for (int a = 0; a < m; a++) {
                for (int b = 0; b < m; b++) {
                    double s = 0.0;
                    for (int k = 0; k < 6; k++) s += A[k][fidx[a]] * A[k][fidx[b]];
                    H[a][b] = s + (a == b ? delta : 0.0);
                }
                double s = 0.0;
                for (int k = 0; k < 6; k++) s += A[k][fidx[a]] * res[k];
                g[a] = s;
            }
            if (chol_solve(H, m, g, xs) != 0) continue;
            int feas = 1;
            for (int a = 0; a < m; a++) {
                int i = fidx[a];
                f[i] = P->fpref[i] + xs[a];
                double tol = 1e-12 * (P->fmax[i] - P->fmin[i] + 1.0);
                if (f[i] < P->fmin[i] - tol || f[i] > P->fmax[i] + tol) feas = 0;
            }
            if (!feas) continue;
        }
        /* multipliers of J1 + delta J2 at the held rotors */
        int ok = 1;
        for (int i = 0; i < n; i++) {
            if (state[i] == 2) continue;
            double gr = 0.0;
            for (int k = 0; k < 6; k++) {
                double e = -bw[k];
                for (int j = 0; j < n; j++) e += A[k][j] * f[j];
                gr += A[k][i] * e;
            }
            gr += delta * (f[i] - P->fpref[i]);
            double gtol = 1e-9 * dmax * (fabs(f[i]) + 1.0);
            if (P->fmax[i] > P->fmin[i] && ((state[i] == 0 && gr < -gtol) || (state[i] == 1 && gr > gtol)))
                ok = 0;
        }
        kkt_ok += ok;
        double J = J1_of(P, f) + delta * J2_of(P, f);
        if (J < best) {
            best = J;
            memcpy(fbest, f, sizeof(double) * n);
            *J1best = J1_of(P, f);
        }
    }
    return kkt_ok;
}

/* ---- helpers ---- */

static int cfg_max_iter = 0;   /* max_iter of the next configure() (0 = default) */
static int configure(alloc_t *al, prob_t *P, const geom_t *g, const float *w, const float *fpref,
                     int no_clip)
{
    alloc_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.n_rotors = g->n;
    geom_B(g, cfg.B);
    if (w) memcpy(cfg.weight, w, sizeof cfg.weight);
    cfg.f_pref_n = fpref;
    cfg.no_demand_clip = no_clip;
    cfg.max_iter = cfg_max_iter;
    int rc = alloc_configure(al, &cfg);
    memset(P, 0, sizeof *P);
    P->n = g->n;
    memcpy(P->B, cfg.B, sizeof P->B);
    memcpy(P->w, al->w, sizeof P->w);
    for (int i = 0; i < g->n; i++) P->fpref[i] = fpref ? fpref[i] : 0.0f;
    return rc;
}

static void set_bounds(prob_t *P, float lo, float hi)
{
    for (int i = 0; i < P->n; i++) { P->fmin[i] = lo; P->fmax[i] = hi; }
}

static int feasible(const prob_t *P, const float *f)
{
    for (int i = 0; i < P->n; i++)
        if (!(f[i] >= P->fmin[i] && f[i] <= P->fmax[i])) return 0;
    return 1;
}

static double axis_reach(const prob_t *P, int k)
{
    double a = 0.0;
    for (int i = 0; i < P->n; i++) a += fabs((double)P->B[k][i]) * P->fmax[i];
    return a;
}

/* A random problem: random geometry (or g), weights, bounds, preferred
 * thrust, and a wanted wrench that is sometimes attainable, often not. */
static void random_problem(alloc_t *al, prob_t *P, int n, int no_clip)
{
    geom_t g = geom_random(n);
    float w[6] = {0}, fpref[NMAX];
    if (urand() < 0.5)
        for (int k = 0; k < 6; k++) w[k] = (float)pow(10.0, urange(-1.0, 3.0));
    int use_pref = urand() < 0.5;
    for (int i = 0; i < n; i++) fpref[i] = (float)urange(0.0, 4.0);
    configure(al, P, &g, w, use_pref ? fpref : NULL, no_clip);
    for (int i = 0; i < n; i++) {
        P->fmin[i] = (float)(urand() < 0.3 ? 0.0 : urange(0.0, 1.0));
        P->fmax[i] = P->fmin[i] + (float)urange(0.5, 5.0);
    }
    double scale = urange(0.3, 3.0);
    for (int k = 0; k < 6; k++) {
        double a = 0.0;
        for (int i = 0; i < n; i++) a += P->B[k][i] * urange(-0.5, 1.5) * P->fmax[i];
        P->v[k] = (float)(scale * a + urange(-0.2, 0.2));
    }
}

/* ---- tests ---- */

/* Hover on a symmetric quad: by symmetry each rotor carries m g / 4. */
TEST(hover_quad_analytic)
{
    alloc_t al;
    prob_t P;
    geom_t g = geom_quad();
    CHECK(configure(&al, &P, &g, NULL, NULL, 0) == 0);
    CHECK(al.r == 4, "rank %d", al.r);
    set_bounds(&P, 0.1f, 6.0f);
    const float v[6] = {0, 0, 9.80665f, 0, 0, 0};
    alloc_result_t out;
    CHECK(alloc_solve(&al, v, P.fmin, P.fmax, &out) == ALLOC_OK);
    for (int i = 0; i < 4; i++) CHECK_REL(out.f_n[i], 9.80665 / 4, 1e-6);
    CHECK(out.iterations == 1, "fast path: %d", out.iterations);
    CHECK(out.sat_axes == 0 && out.at_min == 0 && out.at_max == 0);
}

/* Omnicopter: all-ones is a null vector of B, so with v = 0 a uniform f_pref is
 * itself optimal (exact wrench 0, J2 = 0), and with f_pref = 0 and a floor
 * f_min the least-norm point of the box, f = f_min, already gives wrench 0. */
TEST(omni_null_space_analytic)
{
    alloc_t al;
    prob_t P;
    geom_t g = geom_omni();
    float fpref[8];
    for (int i = 0; i < 8; i++) fpref[i] = 3.0f;
    CHECK(configure(&al, &P, &g, NULL, fpref, 0) == 0);
    CHECK(al.r == 6, "rank %d", al.r);
    set_bounds(&P, 0.5f, 8.0f);
    const float v0[6] = {0};
    alloc_result_t out;
    CHECK(alloc_solve(&al, v0, P.fmin, P.fmax, &out) == ALLOC_OK);
    for (int i = 0; i < 8; i++) CHECK_NEAR(out.f_n[i], 3.0, 1e-5);
    CHECK(configure(&al, &P, &g, NULL, NULL, 0) == 0);
    set_bounds(&P, 0.5f, 8.0f);
    CHECK(alloc_solve(&al, v0, P.fmin, P.fmax, &out) == ALLOC_OK);
    for (int i = 0; i < 8; i++) CHECK_NEAR(out.f_n[i], 0.5, 1e-6);
    CHECK(out.at_min == 0xff, "at_min %x", out.at_min);
}

/* (a) brute force over all 3^N active sets, N <= 6 random and the octo. */
static int iter_max_seen, iter_sum, iter_calls;
static int compare_to_brute(alloc_t *al, prob_t *P, const float *v_in, double *worst_J,
                            double *worst_f)
{
    alloc_result_t out;
    alloc_status_t st = alloc_solve(al, v_in, P->fmin, P->fmax, &out);
    if (out.iterations > iter_max_seen) iter_max_seen = out.iterations;
    iter_sum += out.iterations;
    iter_calls++;
    double fb[NMAX], J1b;
    int nk = brute_force(P, fb, &J1b);
    double Jv = 0.0;
    for (int k = 0; k < 6; k++) Jv += (double)P->w[k] * P->v[k] * P->v[k];
    double J1s = J1_of_f(P, out.f_n);
    /* relative to J1* itself, floored by what float32 can express: a
     * float f moves the weighted residual by ~1e-7 |W^1/2 v|, which changes J1
     * by ~2e-7 sqrt(J1* Jv); the floor is 5x that (and 1e-12 Jv when J1* = 0). */
    double den = fmax(fmax(J1b, sqrt(J1b * Jv)), 1e-6 * Jv);
    double relJ = fabs(J1s - J1b) / den;
    double rmax = 0.0, df = 0.0;
    for (int i = 0; i < P->n; i++) {
        rmax = fmax(rmax, P->fmax[i] - P->fmin[i]);
        df = fmax(df, fabs(out.f_n[i] - fb[i]));
    }
    df /= rmax;
    if (relJ > *worst_J) *worst_J = relJ;
    if (df > *worst_f) *worst_f = df;
    int ok = st == ALLOC_OK && feasible(P, out.f_n) && nk >= 1 && relJ <= 1e-6 && df <= 2e-4;
    if (!ok)
        printf("    n=%d r=%d kappa=%.3g st=%d feas=%d kkt_faces=%d J1s=%.9g J1b=%.9g Jv=%.4g "
               "rel=%.3g df=%.3g it=%d\n", P->n, al->r, (double)(al->s[0] / al->s[al->r - 1]), st,
               feasible(P, out.f_n), nk, J1s, J1b, Jv, relJ, df, out.iterations);
    return ok;
}

TEST(brute_force_random)
{
    double wJ = 0.0, wf = 0.0;
    int bad = 0, cases = 0;
    cfg_max_iter = 200;   /* exactness here; the cap has its own test */
    iter_max_seen = iter_sum = iter_calls = 0;
    for (int trial = 0; trial < 240; trial++) {
        int n = 1 + trial % 6;
        alloc_t al;
        prob_t P;
        random_problem(&al, &P, n, 1);
        if (!al.configured) continue;
        cases++;
        if (!compare_to_brute(&al, &P, P.v, &wJ, &wf)) bad++;
    }
    cfg_max_iter = 0;
    printf("    %d cases: worst |J1 - J1*|/J1* %.3g, worst |f - f*|/range %.3g; "
           "face solves mean %.2f max %d (cold)\n", cases, wJ, wf, (double)iter_sum / iter_calls,
           iter_max_seen);
    CHECK(bad == 0, "%d of %d disagree", bad, cases);
}

/* The octo under a large yaw demand: the 4 rotors of one spin that stay free
 * span only 3 directions, so the primary optimum is a segment and the
 * secondary must pick its point nearest f_pref: compare to the 3^8 brute force. */
TEST(brute_force_octo_yaw_secondary)
{
    geom_t g = geom_octo();
    double wJ = 0.0, wf = 0.0;
    int bad = 0;
    for (int t = 0; t < 6; t++) {
        alloc_t al;
        prob_t P;
        float fpref[8];
        for (int i = 0; i < 8; i++) fpref[i] = (float)urange(0.0, 5.0);
        configure(&al, &P, &g, NULL, t % 2 ? fpref : NULL, 1);
        set_bounds(&P, 0.2f, 5.0f);
        const float v[6] = {0, 0, 16.0f + 2.0f * t, 0.3f * (t - 2), -0.2f * t, 0.5f + 0.3f * t};
        memcpy(P.v, v, sizeof v);
        if (!compare_to_brute(&al, &P, v, &wJ, &wf)) bad++;
    }
    printf("    worst |J1 - J1*|/J1* %.3g, worst |f - f*|/range %.3g\n", wJ, wf);
    CHECK(bad == 0);
}


/* (b) KKT conditions, evaluated in double, on random problems with N up to 12:
 * the primary gradient g_i = (B^T W (B f - v))_i is zero on free rotors, >= 0
 * at a lower and <= 0 at an upper bound (normalised by |W^1/2 B_i| and the
 * residual and demand sizes); and the secondary: moving the free rotors along
 * null(W^1/2 B_F) keeps J1, so x_F = f_F - f_pref_F must have no component
 * there. */
static void kkt_measure(const alloc_t *al, const prob_t *P, const alloc_result_t *out,
                        double *prim, double *sec)
{
    const int n = P->n;
    double A[6][NMAX], rho[6], bn = 0.0, rn = 0.0;
    for (int k = 0; k < 6; k++) {
        double sw = sqrt((double)P->w[k]);
        rho[k] = -sw * P->v[k];
        bn += rho[k] * rho[k];
        for (int i = 0; i < n; i++) {
            A[k][i] = sw * P->B[k][i];
            rho[k] += A[k][i] * out->f_n[i];
        }
        rn += rho[k] * rho[k];
    }
    bn = sqrt(bn);
    rn = sqrt(rn);
    *prim = 0.0;
    int fidx[NMAX], m = 0;
    for (int i = 0; i < n; i++) {
        double g = 0.0, an = 0.0;
        for (int k = 0; k < 6; k++) { g += A[k][i] * rho[k]; an += A[k][i] * A[k][i]; }
        an = sqrt(an);
        if (an == 0.0) continue;
        g /= an * (rn + bn);
        double viol;
        if (out->at_min >> i & 1u) viol = -g;
        else if (out->at_max >> i & 1u) viol = g;
        else { viol = fabs(g); fidx[m++] = i; }
        if (viol > *prim) *prim = viol;
    }
    (void)al;
    /* null-space part of x_F: z = x - Q Q^T x, Q an orthonormal basis of
     * range(A_F^T) by Gram-Schmidt (twice) on the rows of A_F, in double */
    *sec = 0.0;
    if (m == 0) return;
    double Q[6][NMAX], x[NMAX];
    int nq = 0;
    for (int a = 0; a < m; a++) x[a] = out->f_n[fidx[a]] - P->fpref[fidx[a]];
    for (int k = 0; k < 6; k++) {
        double q[NMAX], n0 = 0.0, n1 = 0.0;
        for (int a = 0; a < m; a++) { q[a] = A[k][fidx[a]]; n0 += q[a] * q[a]; }
        for (int pass = 0; pass < 2; pass++)
            for (int b = 0; b < nq; b++) {
                double d = 0.0;
                for (int a = 0; a < m; a++) d += Q[b][a] * q[a];
                for (int a = 0; a < m; a++) q[a] -= d * Q[b][a];
            }
        for (int a = 0; a < m; a++) n1 += q[a] * q[a];
        if (!(n1 > 1e-20 * n0) || n0 == 0.0) continue;
        n1 = sqrt(n1);
        for (int a = 0; a < m; a++) Q[nq][a] = q[a] / n1;
        nq++;
    }
    double z[NMAX];
    memcpy(z, x, sizeof(double) * m);
    for (int b = 0; b < nq; b++) {
        double d = 0.0;
        for (int a = 0; a < m; a++) d += Q[b][a] * x[a];
        for (int a = 0; a < m; a++) z[a] -= d * Q[b][a];
    }
    double rmax = 0.0;
    for (int i = 0; i < n; i++) rmax = fmax(rmax, P->fmax[i] - P->fmin[i]);
    for (int a = 0; a < m; a++) *sec = fmax(*sec, fabs(z[a]) / rmax);
}

TEST(kkt_random_up_to_12)
{
    double wp = 0.0, ws = 0.0;
    int bad = 0, capped = 0, cases = 0;
    for (int trial = 0; trial < 600; trial++) {
        int n = 1 + trial % 12;
        alloc_t al;
        prob_t P;
        random_problem(&al, &P, n, 1);
        if (!al.configured) continue;
        cases++;
        alloc_result_t out;
        alloc_status_t st = alloc_solve(&al, P.v, P.fmin, P.fmax, &out);
        if (st == ALLOC_CAPPED) {  /* the default cap 2N+4; finish from the warm start */
            capped++;
            st = alloc_solve(&al, P.v, P.fmin, P.fmax, &out);
        }
        double pr, se;
        kkt_measure(&al, &P, &out, &pr, &se);
        wp = fmax(wp, pr);
        ws = fmax(ws, se);
        if (st != ALLOC_OK || !feasible(&P, out.f_n) || pr > 1e-4 || se > 1e-4) {
            bad++;
            printf("    n=%d st=%d primary %.3g secondary %.3g\n", n, st, pr, se);
        }
    }
    printf("    %d cases (%d hit the default cap once): worst primary %.3g, secondary %.3g\n",
           cases, capped, wp, ws);
    CHECK(bad == 0, "%d bad", bad);
}

/* (c) an attainable wrench v = B f_true (f_true within the bounds, some rotors
 * exactly at one) is met to 1e-6 of each axis's reach sum_i |B_ki| f_max_i on
 * the five airframes. Random geometries are often nearly degenerate: a face
 * whose free rotors reach a direction only at a distance < 1e-3 (Gram pivot
 * < 1e-6) counts it as out of reach, and the fast path carries the rounding
 * of B's conditioning (refined once); there the bound asserted is 1e-4 and
 * all 150 within 1e-6 (this seed). */
TEST(attainable_reproduced)
{
    const geom_t gs[5] = {geom_quad(), geom_hexa(), geom_octo(), geom_tilted_hexa(), geom_omni()};
    double worst = 0.0, worst_rand = 0.0;
    int bad = 0, n_rand = 0, n_rand_tight = 0;
    for (int t = 0; t < 400; t++) {
        geom_t g = t < 250 ? gs[t % 5] : geom_random(1 + t % 12);
        alloc_t al;
        prob_t P;
        configure(&al, &P, &g, NULL, NULL, 0);
        set_bounds(&P, 0.2f, 6.0f);
        double ft[NMAX], v[6];
        for (int i = 0; i < g.n; i++) {
            double u = urand();
            ft[i] = u < 0.15 ? P.fmin[i] : (u < 0.3 ? P.fmax[i] : urange(P.fmin[i], P.fmax[i]));
        }
        for (int k = 0; k < 6; k++) {
            v[k] = 0.0;
            for (int i = 0; i < g.n; i++) v[k] += (double)P.B[k][i] * ft[i];
            P.v[k] = (float)v[k];
        }
        alloc_result_t out;
        alloc_status_t st = alloc_solve(&al, P.v, P.fmin, P.fmax, &out);
        if (st == ALLOC_CAPPED) st = alloc_solve(&al, P.v, P.fmin, P.fmax, &out);
        double e = 0.0;
        for (int k = 0; k < 6; k++) {
            double a = 0.0;
            for (int i = 0; i < g.n; i++) a += (double)P.B[k][i] * out.f_n[i];
            double reach = axis_reach(&P, k);
            if (reach > 0.0) e = fmax(e, fabs(a - P.v[k]) / reach);
        }
        const int named = t < 250;
        if (named) {
            worst = fmax(worst, e);
        } else {
            worst_rand = fmax(worst_rand, e);
            n_rand++;
            n_rand_tight += e <= 1e-6;
        }
        if (st != ALLOC_OK || e > (named ? 1e-6 : 1e-4) || !feasible(&P, out.f_n)) {
            bad++;
            printf("    t=%d n=%d r=%d kappa %.3g st=%d err %.3g it=%d min=%x max=%x\n", t, g.n, al.r, (double)(al.s[0] / al.s[al.r - 1]), st, e,
                   out.iterations, out.at_min, out.at_max);
        }
    }
    printf("    worst |B f - v|_k / reach_k = %.3g on the airframes; random: worst %.3g, "
           "%d of %d within 1e-6\n", worst, worst_rand, n_rand_tight, n_rand);
    CHECK(bad == 0, "%d bad", bad);
    /* the unbounded optimum is refined once where an ill-conditioned B left
     * rounding above 1e-6 (before: 149 of 150, worst 2e-6) */
    CHECK(n_rand_tight == n_rand, "%d of %d", n_rand_tight, n_rand);
}

/* (d) a huge yaw demand (100 N m, ~200x the reach) with moderate roll/pitch
 * on a quad and a hexa: yaw saturates and is flagged, roll and pitch are
 * still met to 1e-5 of their reach (the default clip + desaturation; with the
 * weights alone the leak grows with the size of the yaw miss: printed for the
 * raw problem). */
TEST(priority_yaw_saturation)
{
    const geom_t gs[2] = {geom_quad(), geom_hexa()};
    for (int gi = 0; gi < 2; gi++) {
        for (int sgn = -1; sgn <= 1; sgn += 2) {
            alloc_t al;
            prob_t P;
            configure(&al, &P, &gs[gi], NULL, NULL, 0);
            set_bounds(&P, 0.3f, 7.0f);
            const double rx = axis_reach(&P, ALLOC_TX), ry = axis_reach(&P, ALLOC_TY);
            const float v[6] = {0, 0, 14.0f, (float)(0.15 * rx), (float)(-0.1 * ry), sgn * 100.0f};
            alloc_result_t out;
            alloc_status_t st = alloc_solve(&al, v, P.fmin, P.fmax, &out);
            if (st == ALLOC_CAPPED) st = alloc_solve(&al, v, P.fmin, P.fmax, &out);
            CHECK(st == ALLOC_OK);
            CHECK(feasible(&P, out.f_n));
            double ex = fabs(out.unmet[ALLOC_TX]) / rx, ey = fabs(out.unmet[ALLOC_TY]) / ry;
            CHECK(ex <= 1e-5 && ey <= 1e-5, "geom %d: roll leak %.3g, pitch leak %.3g", gi, ex, ey);
            CHECK(out.sat_axes & ALLOC_AXIS_BIT(ALLOC_TZ), "yaw not flagged: %x", out.sat_axes);
            CHECK(!(out.sat_axes & (ALLOC_AXIS_BIT(ALLOC_TX) | ALLOC_AXIS_BIT(ALLOC_TY))));
            CHECK(sgn * out.wrench[ALLOC_TZ] > 0.0f, "yaw goes the wanted way");
            /* the raw problem (no clip): the miss of 100 N m outweighs roll */
            alloc_t raw;
            prob_t Pr;
            configure(&raw, &Pr, &gs[gi], NULL, NULL, 1);
            alloc_result_t o2;
            alloc_solve(&raw, v, P.fmin, P.fmax, &o2);
            if (o2.status == ALLOC_CAPPED) alloc_solve(&raw, v, P.fmin, P.fmax, &o2);
            double rx2 = fabs(o2.unmet[ALLOC_TX]) / rx;
            if (sgn > 0)
                printf("    geom %d: roll leak %.2g with the clip, %.2g without; yaw %.3f of %.3f N m reach\n",
                       gi, ex, rx2, (double)out.wrench[ALLOC_TZ], axis_reach(&P, ALLOC_TZ));
        }
    }
}

/* (d2) strict priority (the default levels of alloc.h: roll/pitch, then yaw,
 * then the forces, then the least ||f - f_pref||) against a brute force in
 * double: every assignment of each rotor to {lower, upper, free}; on each face
 * the lexicographic optimum by sequential null-space projection (level by
 * level the least-norm least squares of the level's weighted rows within the
 * directions the levels above leave free, from an eigen-decomposition of the
 * projected rows' Gram); the feasible face optimum that is lexicographically
 * least (level by level, ties within 1e-11 of the level's size) is the truth.
 * The demand is clipped per axis to its reach first, as documented. */
typedef struct {
    int n, nlev;
    double B[6][NMAX], w[6], fmin[NMAX], fmax[NMAX], fpref[NMAX], v[6];
    unsigned lev[6];
} hprob_t;

/* Jacobi eigen-decomposition of the symmetric d x d A (destroyed): eigenvalues
 * ev, eigenvectors the columns of E */
static void jacobi_eig(double A[NMAX][NMAX], int d, double ev[NMAX], double E[NMAX][NMAX])
{
    for (int i = 0; i < d; i++)
        for (int j = 0; j < d; j++) E[i][j] = i == j;
    for (int sweep = 0; sweep < 60; sweep++) {
        double off = 0.0, tot = 0.0;
        for (int i = 0; i < d; i++)
            for (int j = 0; j < d; j++) {
                tot += A[i][j] * A[i][j];
                if (i != j) off += A[i][j] * A[i][j];
            }
        if (off <= 1e-30 * tot || tot == 0.0) break;
        for (int p = 0; p < d; p++)
            for (int q = p + 1; q < d; q++) {
                if (fabs(A[p][q]) < 1e-300) continue;
                double th = (A[q][q] - A[p][p]) / (2.0 * A[p][q]);
                double t = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1.0));
                double c = 1.0 / sqrt(t * t + 1.0), sn = t * c;
                for (int k = 0; k < d; k++) {
                    double akp = A[k][p], akq = A[k][q];
                    A[k][p] = c * akp - sn * akq;
                    A[k][q] = sn * akp + c * akq;
                }
                for (int k = 0; k < d; k++) {
                    double apk = A[p][k], aqk = A[q][k];
                    A[p][k] = c * apk - sn * aqk;
                    A[q][k] = sn * apk + c * aqk;
                }
                for (int k = 0; k < d; k++) {
                    double ekp = E[k][p], ekq = E[k][q];
                    E[k][p] = c * ekp - sn * ekq;
                    E[k][q] = sn * ekp + c * ekq;
                }
            }
    }
    for (int i = 0; i < d; i++) ev[i] = A[i][i];
}

/* level costs J[l] and J[nlev] = ||f - f_pref||^2 */
static void h_costs(const hprob_t *P, const double *f, double *J)
{
    for (int l = 0; l <= P->nlev; l++) J[l] = 0.0;
    for (int k = 0; k < 6; k++) {
        double e = -P->v[k];
        for (int i = 0; i < P->n; i++) e += P->B[k][i] * f[i];
        for (int l = 0; l < P->nlev; l++)
            if (P->lev[l] >> k & 1u) J[l] += P->w[k] * e * e;
    }
    for (int i = 0; i < P->n; i++) J[P->nlev] += (f[i] - P->fpref[i]) * (f[i] - P->fpref[i]);
}

/* the lexicographic optimum of one face (state: 0 lower, 1 upper, 2 free) */
static void h_face(const hprob_t *P, const int *state, double *f)
{
    const int n = P->n;
    int fid[NMAX], m = 0;
    for (int i = 0; i < n; i++) {
        if (state[i] == 0) f[i] = P->fmin[i];
        else if (state[i] == 1) f[i] = P->fmax[i];
        else { fid[m++] = i; f[i] = P->fpref[i]; }
    }
    double Z[NMAX][NMAX], y[NMAX] = {0};
    int d = m;
    for (int a = 0; a < m; a++)
        for (int b = 0; b < m; b++) Z[a][b] = a == b;
    for (int l = 0; l < P->nlev && d > 0; l++) {
        int rows[6], nr = 0;
        for (int k = 0; k < 6; k++)
            if (P->lev[l] >> k & 1u) rows[nr++] = k;
        double C[6][NMAX], r[6], cn = 0.0;
        for (int q = 0; q < nr; q++) {
            const int k = rows[q];
            const double sw = sqrt(P->w[k]);
            double e = P->v[k];
            for (int i = 0; i < n; i++) e -= P->B[k][i] * f[i];
            for (int a = 0; a < m; a++) e -= P->B[k][fid[a]] * y[a];
            r[q] = sw * e;
            for (int j = 0; j < d; j++) {
                double t = 0.0;
                for (int a = 0; a < m; a++) t += P->B[k][fid[a]] * Z[a][j];
                C[q][j] = sw * t;
            }
            for (int a = 0; a < m; a++) cn += P->w[k] * P->B[k][fid[a]] * P->B[k][fid[a]];
        }
        double G[NMAX][NMAX], ev[NMAX], E[NMAX][NMAX], gr[NMAX], uz[NMAX] = {0}, Zn[NMAX][NMAX];
        for (int i = 0; i < d; i++)
            for (int j = 0; j < d; j++) {
                double t = 0.0;
                for (int q = 0; q < nr; q++) t += C[q][i] * C[q][j];
                G[i][j] = t;
            }
        jacobi_eig(G, d, ev, E);
        for (int j = 0; j < d; j++) {
            double t = 0.0;
            for (int q = 0; q < nr; q++) t += C[q][j] * r[q];
            gr[j] = t;
        }
        int dn = 0;
        for (int e = 0; e < d; e++) {
            if (ev[e] > 1e-10 * cn) {   /* a direction this level can use */
                double t = 0.0;
                for (int j = 0; j < d; j++) t += E[j][e] * gr[j];
                for (int j = 0; j < d; j++) uz[j] += E[j][e] * t / ev[e];
            } else {   /* left free for the levels below */
                for (int a = 0; a < m; a++) {
                    double t = 0.0;
                    for (int j = 0; j < d; j++) t += Z[a][j] * E[j][e];
                    Zn[a][dn] = t;
                }
                dn++;
            }
        }
        for (int a = 0; a < m; a++) {
            double t = 0.0;
            for (int j = 0; j < d; j++) t += Z[a][j] * uz[j];
            y[a] += t;
        }
        for (int a = 0; a < m; a++)
            for (int j = 0; j < dn; j++) Z[a][j] = Zn[a][j];
        d = dn;
    }
    for (int a = 0; a < m; a++) f[fid[a]] = P->fpref[fid[a]] + y[a];
}

/* the lexicographic optimum over the box; returns the feasible faces */
static int h_brute(const hprob_t *P, double *fbest, double *Jbest, double *scale)
{
    const int n = P->n;
    long total = 1;
    for (int i = 0; i < n; i++) total *= 3;
    for (int l = 0; l <= P->nlev; l++) scale[l] = 0.0;
    for (int k = 0; k < 6; k++) {
        double a = fabs(P->v[k]);
        for (int i = 0; i < n; i++) a += fabs(P->B[k][i]) * P->fmax[i];
        for (int l = 0; l < P->nlev; l++)
            if (P->lev[l] >> k & 1u) scale[l] += P->w[k] * a * a;
    }
    for (int i = 0; i < n; i++) scale[P->nlev] += P->fmax[i] * P->fmax[i] + P->fpref[i] * P->fpref[i];
    int nf = 0, have = 0;
    for (long code = 0; code < total; code++) {
        int st[NMAX];
        long c = code;
        for (int i = 0; i < n; i++) { st[i] = (int)(c % 3); c /= 3; }
        double f[NMAX], J[7];
        h_face(P, st, f);
        int feas = 1;
        for (int i = 0; i < n; i++) {
            double tol = 1e-12 * (P->fmax[i] - P->fmin[i] + 1.0);
            if (f[i] < P->fmin[i] - tol || f[i] > P->fmax[i] + tol) feas = 0;
        }
        if (!feas) continue;
        nf++;
        h_costs(P, f, J);
        int better = !have;
        for (int l = 0; l <= P->nlev && have; l++) {
            const double tol = 1e-11 * scale[l];
            if (J[l] < Jbest[l] - tol) { better = 1; break; }
            if (J[l] > Jbest[l] + tol) break;
        }
        if (better) {
            have = 1;
            memcpy(fbest, f, sizeof(double) * n);
            memcpy(Jbest, J, sizeof(double) * (P->nlev + 1));
        }
    }
    return nf;
}

/* Also under the real-time bound (ALLOC_RT_*: one unit of work per call, the
 * factorisation, its zetas and the multiplier check split over calls): warm
 * from the optimum of another demand, the calls with this demand stay
 * feasible and within one unit, and end at ALLOC_OK on the same optimum. */
TEST(brute_force_strict_priority)
{
    const geom_t named[5] = {geom_quad(), geom_hexa(), geom_octo(), geom_tilted_hexa(), geom_omni()};
    double wJ = 0.0, wf = 0.0;
    int bad = 0, cases = 0, rt_calls_max = 0;
    cfg_max_iter = 200;
    /* ALLOC_BRUTE_COUNT=20000 in the environment: a longer run (by hand) */
    const char *count_env = getenv("ALLOC_BRUTE_COUNT");
    const int count = count_env && atoi(count_env) > 0 ? atoi(count_env) : 300;
    for (int t = 0; t < count; t++) {
        /* the named airframes a few times each (3^8 faces for the octo and the
         * omnicopter), random geometries of 3..6 rotors otherwise */
        geom_t g = t < 20 ? named[t % 5] : geom_random(3 + t % 4);
        if (t < 20 && g.n == 8 && t >= 10) continue;
        alloc_t al;
        prob_t P;
        float fpref[NMAX];
        for (int i = 0; i < g.n; i++) fpref[i] = (float)urange(0.5, 3.5);
        configure(&al, &P, &g, NULL, urand() < 0.5 ? fpref : NULL, 0);
        hprob_t H;
        memset(&H, 0, sizeof H);
        H.n = g.n;
        H.nlev = 3;   /* alloc.h's default priorities: tx ty > tz > fx fy fz */
        H.lev[0] = ALLOC_AXIS_BIT(ALLOC_TX) | ALLOC_AXIS_BIT(ALLOC_TY);
        H.lev[1] = ALLOC_AXIS_BIT(ALLOC_TZ);
        H.lev[2] = ALLOC_AXIS_BIT(ALLOC_FX) | ALLOC_AXIS_BIT(ALLOC_FY) | ALLOC_AXIS_BIT(ALLOC_FZ);
        float v[6];
        for (int i = 0; i < g.n; i++) {
            P.fmin[i] = (float)urange(0.0, 1.0);
            P.fmax[i] = P.fmin[i] + (float)urange(2.0, 6.0);
            H.fmin[i] = P.fmin[i];
            H.fmax[i] = P.fmax[i];
            H.fpref[i] = P.fpref[i];
        }
        for (int k = 0; k < 6; k++) {
            /* from well inside to far beyond the reach, per axis */
            double a = 0.0, lo = 0.0, hi = 0.0;
            for (int i = 0; i < g.n; i++) {
                a += P.B[k][i] * urange(0.2, 0.8) * P.fmax[i];
                double p0 = (double)P.B[k][i] * P.fmin[i], p1 = (double)P.B[k][i] * P.fmax[i];
                lo += fmin(p0, p1);
                hi += fmax(p0, p1);
            }
            v[k] = (float)(a * urange(0.5, 3.0));
            H.v[k] = fmin(fmax((double)v[k], lo), hi);   /* the documented clip */
            H.w[k] = P.w[k];
            for (int i = 0; i < g.n; i++) H.B[k][i] = P.B[k][i];
        }
        alloc_result_t out;
        alloc_status_t st = alloc_solve(&al, v, P.fmin, P.fmax, &out);
        double fb[NMAX], Jb[7], sc[7];
        int nf = h_brute(&H, fb, Jb, sc);
        for (int rt = 0; rt < 2; rt++) {
        if (rt) {   /* the same allocator under the real-time bound, warm */
            al.max_iter = ALLOC_RT_MAX_ITER;
            al.count_factor = ALLOC_RT_COUNT_FACTOR;
            alloc_reset(&al);
            float v0[6];
            for (int k = 0; k < 6; k++) v0[k] = 0.3f * v[k] - 0.2f * v[(k + 3) % 6];
            for (int c = 0; c < 300 && alloc_solve(&al, v0, P.fmin, P.fmax, &out) != ALLOC_OK; c++) {}
            int calls = 0;
            do {
                st = alloc_solve(&al, v, P.fmin, P.fmax, &out);
                calls++;
                if (!feasible(&P, out.f_n) || out.iterations > ALLOC_RT_MAX_ITER) st = ALLOC_ERR_CONFIG;
            } while (st == ALLOC_CAPPED && calls < 300);
            if (calls > rt_calls_max) rt_calls_max = calls;
        }
        double Js[7], fs[NMAX];
        for (int i = 0; i < g.n; i++) fs[i] = out.f_n[i];
        h_costs(&H, fs, Js);
        /* each level's cost against the truth's, relative to it and floored by
         * what float32 can resolve (~1e-7 of the level's size in the residual) */
        double rel = 0.0, df = 0.0, rmax = 0.0;
        for (int l = 0; l < H.nlev; l++) {
            const double den = fmax(fmax(Jb[l], sqrt(Jb[l] * sc[l])), 1e-7 * sc[l]);
            rel = fmax(rel, fabs(Js[l] - Jb[l]) / den);
        }
        for (int i = 0; i < g.n; i++) {
            rmax = fmax(rmax, P.fmax[i] - P.fmin[i]);
            df = fmax(df, fabs(fs[i] - fb[i]));
        }
        df /= rmax;
        cases++;
        wJ = fmax(wJ, rel);
        wf = fmax(wf, df);
        if (st != ALLOC_OK || !feasible(&P, out.f_n) || nf < 1 || rel > 1e-5 || df > 2e-4) {
            bad++;
            printf("    t=%d n=%d%s st=%d J:", t, g.n, rt ? " (RT bound)" : "", st);
            for (int l = 0; l <= H.nlev; l++) printf(" %.6g/%.6g", Js[l], Jb[l]);
            printf(" rel %.3g df %.3g\n", rel, df);
        }
        }
    }
    cfg_max_iter = 0;
    printf("    %d problems, each also under the RT bound (optimum within %d calls): worst level cost\n"
           "    |J_l - J_l*| (relative) %.3g, worst |f - f*|/range %.3g\n", cases / 2, rt_calls_max, wJ, wf);
    CHECK(bad == 0, "%d of %d disagree", bad, cases);
}

/* (d2) two faces a 20,000-problem run of the test above found wrong (before
 * the fixes they test): a rotor banned on one face (released there on a clear
 * multiplier, then blocked at once) and never checked again on the next face;
 * and a row at squared distance ~2e-8 from the face's other row of its level
 * taken as out of reach, because the downdated norm 0.65 - 0.65 lost its
 * digits. Against the brute force, exact and under the real-time bound. */
TEST(brute_force_hard_faces)
{
    static const struct {
        int n;
        float B[6][6], fmin[6], fmax[6], fpref[6], v[6];
    } cases[2] = {
        {6,
         {{-0.0214979034f, 0.197210744f, 0.287075788f, 0.745719552f, -0.820651054f, 0.939822257f},
          {-0.276050866f, 0.979387641f, -0.348583281f, -0.524397373f, 0.542743802f, -0.253290892f},
          {0.960902572f, 0.0436779372f, 0.892231584f, 0.410986304f, 0.178776383f, 0.229298577f},
          {0.133193284f, 0.139273331f, -0.0156031447f, 0.0611043535f, -0.114368878f, -0.0166086704f},
          {0.0292056948f, -0.00799849629f, 0.061207559f, 0.133427516f, -0.192968115f, -0.234235391f},
          {0.0425694659f, 0.236890927f, 0.0625338703f, -0.0135701494f, -0.106860697f, -0.321414828f}},
         {0.961516976f, 0.976626575f, 0.90191102f, 0.29555437f, 0.54008466f, 0.607042611f},
         {3.57822466f, 4.48683453f, 4.42998171f, 5.20295143f, 3.17671919f, 4.21323347f},
         {0, 0, 0, 0, 0, 0},
         {10.0433664f, 0.139798433f, 3.32622027f, 1.20777106f, -0.287511557f, -0.439523518f}},
        {4,
         {{0.357420176f, -0.0922207609f, 0.651553154f, 0.394494623f},
          {-0.0979452804f, 0.984643698f, 0.749452293f, 0.169876277f},
          {0.928793609f, -0.148229823f, 0.117472358f, 0.903059244f},
          {-0.236795768f, 0.0454076566f, -0.0458703302f, 0.103910498f},
          {-0.100179136f, 0.0192566477f, 0.0689258501f, 0.346409768f},
          {0.1036181f, -0.0448149219f, -0.00300805108f, -0.0868410543f}},
         {0.273313344f, 0.827685177f, 0.339200795f, 0.101202242f},
         {4.88560963f, 6.24020529f, 5.80493832f, 5.99117994f},
         {1.32268965f, 1.27294481f, 1.87867498f, 2.90268064f},
         {3.52482224f, 4.8664217f, 13.9802876f, -0.438687563f, 2.18308926f, -0.154620573f}}};
    for (int c = 0; c < 2; c++) {
        const int n = cases[c].n;
        alloc_config_t cfg;
        memset(&cfg, 0, sizeof cfg);
        cfg.n_rotors = n;
        for (int k = 0; k < 6; k++)
            for (int i = 0; i < n; i++) cfg.B[k][i] = cases[c].B[k][i];
        cfg.f_pref_n = cases[c].fpref;
        cfg.max_iter = 200;
        alloc_t al;
        CHECK(alloc_configure(&al, &cfg) == 0, "case %d configures", c);
        hprob_t H;
        memset(&H, 0, sizeof H);
        H.n = n;
        H.nlev = 3;   /* alloc.h's default priorities: tx ty > tz > fx fy fz */
        H.lev[0] = ALLOC_AXIS_BIT(ALLOC_TX) | ALLOC_AXIS_BIT(ALLOC_TY);
        H.lev[1] = ALLOC_AXIS_BIT(ALLOC_TZ);
        H.lev[2] = ALLOC_AXIS_BIT(ALLOC_FX) | ALLOC_AXIS_BIT(ALLOC_FY) | ALLOC_AXIS_BIT(ALLOC_FZ);
        for (int i = 0; i < n; i++) {
            H.fmin[i] = cases[c].fmin[i];
            H.fmax[i] = cases[c].fmax[i];
            H.fpref[i] = cases[c].fpref[i];
        }
        for (int k = 0; k < 6; k++) {
            double lo = 0.0, hi = 0.0;
            for (int i = 0; i < n; i++) {
                H.B[k][i] = cases[c].B[k][i];
                const double p0 = H.B[k][i] * H.fmin[i], p1 = H.B[k][i] * H.fmax[i];
                lo += fmin(p0, p1);
                hi += fmax(p0, p1);
            }
            H.w[k] = al.w[k];
            H.v[k] = fmin(fmax((double)cases[c].v[k], lo), hi);   /* the documented clip */
        }
        double fb[NMAX], Jb[7], sc[7];
        h_brute(&H, fb, Jb, sc);
        for (int rt = 0; rt < 2; rt++) {
            alloc_result_t out;
            alloc_status_t st;
            int calls = 1;
            if (!rt) {
                st = alloc_solve(&al, cases[c].v, cases[c].fmin, cases[c].fmax, &out);
            } else {
                alloc_reset(&al);
                do st = alloc_solve_bounded(&al, cases[c].v, cases[c].fmin, cases[c].fmax, ALLOC_RT_MAX_ITER,
                                            ALLOC_RT_COUNT_FACTOR, &out);
                while (st == ALLOC_CAPPED && ++calls < 300);
            }
            double fs[NMAX], Js[7], rel = 0.0;
            for (int i = 0; i < n; i++) fs[i] = out.f_n[i];
            h_costs(&H, fs, Js);
            for (int l = 0; l < H.nlev; l++)
                rel = fmax(rel, fabs(Js[l] - Jb[l]) / fmax(fmax(Jb[l], sqrt(Jb[l] * sc[l])), 1e-7 * sc[l]));
            CHECK(st == ALLOC_OK && rel < 1e-5, "case %d%s: status %d after %d calls, level costs %.6g %.6g %.6g vs %.6g %.6g %.6g",
                  c, rt ? " (RT bound)" : "", st, calls, Js[0], Js[1], Js[2], Jb[0], Jb[1], Jb[2]);
        }
    }
}

/* (e) with caps 1, 2, 3, ... the answer is always feasible, the cap is
 * respected, a large cap reaches OK, and on the raw problem (no demand clip,
 * which would move the demand between passes) J1 never grows with the cap. */
TEST(iteration_cap)
{
    int bad = 0;
    for (int trial = 0; trial < 150; trial++) {
        int n = 4 + trial % 9;
        alloc_t al;
        prob_t P;
        random_problem(&al, &P, n, 1);
        double prevJ = INFINITY, Jv = 0.0;
        for (int k = 0; k < 6; k++) Jv += (double)P.w[k] * P.v[k] * P.v[k];
        for (int cap = 1; cap <= 40; cap++) {
            alloc_config_t cfg;
            memset(&cfg, 0, sizeof cfg);
            cfg.n_rotors = n;
            memcpy(cfg.B, P.B, sizeof cfg.B);
            memcpy(cfg.weight, P.w, sizeof cfg.weight);
            cfg.f_pref_n = P.fpref;
            cfg.max_iter = cap;
            cfg.no_demand_clip = trial % 2;   /* with the clip the demand moves: no J1 order */
            alloc_t ac;
            alloc_configure(&ac, &cfg);
            alloc_result_t out;
            alloc_status_t st = alloc_solve(&ac, P.v, P.fmin, P.fmax, &out);
            double J = J1_of_f(&P, out.f_n);
            if (!feasible(&P, out.f_n) || out.iterations > cap || (st != ALLOC_OK && st != ALLOC_CAPPED) ||
                (cfg.no_demand_clip && J > prevJ * (1.0 + 1e-5) + 1e-12 * Jv)) {
                bad++;
                printf("    n=%d cap=%d it=%d st=%d J=%.9g prev=%.9g\n", n, cap, out.iterations, st, J, prevJ);
                break;
            }
            prevJ = J;
            if (st == ALLOC_OK) break;
            if (cap == 40) { bad++; printf("    n=%d not OK at cap 40\n", n); }
        }
    }
    CHECK(bad == 0, "%d bad", bad);
}

/* (e2) capped calls in sequence (the real-time use: max_iter 1 or 2, with and
 * without count_factor) on the raw problem with a fixed demand, warm from the
 * optimum of another demand: every call is feasible and within its cap, J1
 * never grows from one call to the next (each call goes on from the last
 * one's feasible point by descent steps), and the run ends at ALLOC_OK with
 * the brute-force optimum J1*. */
TEST(capped_calls_descend)
{
    static const int caps[4][2] = {{1, 0}, {1, 1}, {2, 1}, {1, 2}};   /* max_iter, count_factor */
    int bad = 0, worst_calls = 0;
    double worst_rel = 0.0;
    for (int trial = 0; trial < 60; trial++) {
        const int n = 4 + trial % 5;
        alloc_t al;
        prob_t P;
        random_problem(&al, &P, n, 1);
        double fb[NMAX], J1b;
        brute_force(&P, fb, &J1b);
        double Jv = 0.0;
        for (int k = 0; k < 6; k++) Jv += (double)P.w[k] * P.v[k] * P.v[k];
        float v0[6];
        for (int k = 0; k < 6; k++) v0[k] = -0.7f * P.v[k] + 0.1f * (float)(k - 2);
        for (int c = 0; c < 4; c++) {
            alloc_config_t cfg;
            memset(&cfg, 0, sizeof cfg);
            cfg.n_rotors = n;
            memcpy(cfg.B, P.B, sizeof cfg.B);
            memcpy(cfg.weight, P.w, sizeof cfg.weight);
            cfg.f_pref_n = P.fpref;
            cfg.no_demand_clip = 1;
            cfg.max_iter = caps[c][0];
            cfg.count_factor = caps[c][1];
            alloc_t ac;
            alloc_configure(&ac, &cfg);
            alloc_result_t out;
            int calls = 0;
            while (alloc_solve(&ac, v0, P.fmin, P.fmax, &out) == ALLOC_CAPPED && ++calls < 400) {}
            double prevJ = INFINITY;
            alloc_status_t st = ALLOC_CAPPED;
            for (calls = 1; calls <= 400; calls++) {
                st = alloc_solve(&ac, P.v, P.fmin, P.fmax, &out);
                const double J = J1_of_f(&P, out.f_n);
                if (!feasible(&P, out.f_n) || out.iterations > cfg.max_iter ||
                    (st != ALLOC_OK && st != ALLOC_CAPPED) || J > prevJ * (1.0 + 1e-5) + 1e-12 * Jv) {
                    bad++;
                    printf("    n=%d cap=%d/%d call %d: it=%d st=%d J=%.9g prev=%.9g\n", n, caps[c][0],
                           caps[c][1], calls, out.iterations, st, J, prevJ);
                    break;
                }
                prevJ = J;
                if (st == ALLOC_OK) break;
            }
            if (st != ALLOC_OK) { bad++; printf("    n=%d cap=%d/%d: not OK after 400 calls\n", n, caps[c][0], caps[c][1]); continue; }
            if (calls > worst_calls) worst_calls = calls;
            const double rel = (prevJ - J1b) / (J1b + 1e-9 * Jv + 1e-30);
            if (rel > worst_rel) worst_rel = rel;
            if (rel > 1e-5) { bad++; printf("    n=%d cap=%d/%d: J1 %.9g vs brute force %.9g\n", n, caps[c][0], caps[c][1], prevJ, J1b); }
        }
    }
    printf("    240 capped runs: optimum after at most %d calls, worst (J1 - J1*)/J1* %.2g\n", worst_calls, worst_rel);
    CHECK(bad == 0, "%d bad", bad);

    /* a fresh allocator (no previous output) with a failed rotor (f_min =
     * f_max = 0) under the real-time bound: its first call starts from the
     * clamped unbounded optimum, so a hover demand the other seven can meet
     * gets most of its thrust at once (sum f = fz on a flat octo), and the
     * calls that follow reach it exactly */
    const geom_t g = geom_octo();
    for (int c = 0; c < 4; c++) {
        alloc_t al;
        prob_t P;
        cfg_max_iter = caps[c][0];
        configure(&al, &P, &g, NULL, NULL, 0);
        cfg_max_iter = 0;
        al.count_factor = caps[c][1];
        set_bounds(&P, 0.2f, 6.0f);
        P.fmin[0] = P.fmax[0] = 0.0f;
        const float v[6] = {0.0f, 0.0f, 20.0f, 0.0f, 0.0f, 0.0f};
        alloc_result_t out;
        alloc_status_t st = alloc_solve(&al, v, P.fmin, P.fmax, &out);
        double fz = 0.0;
        for (int i = 0; i < P.n; i++) fz += out.f_n[i];
        CHECK(feasible(&P, out.f_n) && fz > 0.8 * 20.0, "cap %d/%d: first call sum f %.3f", caps[c][0], caps[c][1], fz);
        int calls = 1;
        while (st == ALLOC_CAPPED && calls < 100) { st = alloc_solve(&al, v, P.fmin, P.fmax, &out); calls++; }
        fz = 0.0;
        for (int i = 0; i < P.n; i++) fz += out.f_n[i];
        CHECK(st == ALLOC_OK && fabs(fz - 20.0) < 1e-4 && out.f_n[0] == 0.0f, "cap %d/%d: %d calls, sum f %.6f", caps[c][0], caps[c][1], calls, fz);
    }
}

/* (f) a slowly turning saturating demand: the warm-started allocator gives the
 * same thrusts as a cold one (reset each call) in fewer face solves. */
TEST(warm_start)
{
    const geom_t gs[3] = {geom_hexa(), geom_octo(), geom_tilted_hexa()};
    for (int gi = 0; gi < 3; gi++) {
        alloc_t warm, cold;
        prob_t P;
        configure(&warm, &P, &gs[gi], NULL, NULL, 0);
        configure(&cold, &P, &gs[gi], NULL, NULL, 0);
        set_bounds(&P, 0.3f, 6.0f);
        long it_warm = 0, it_cold = 0;
        double df = 0.0;
        int bad = 0;
        for (int step = 0; step < 300; step++) {
            double ph = 0.02 * step;
            float v[6] = {(float)(2.0 * cos(ph)), (float)(2.0 * sin(ph)), 20.0f,
                          (float)(1.5 * sin(ph)), (float)(1.5 * cos(1.3 * ph)), (float)(0.8 * sin(0.7 * ph))};
            alloc_result_t ow, oc;
            alloc_reset(&cold);
            if (alloc_solve(&warm, v, P.fmin, P.fmax, &ow) != ALLOC_OK) bad++;
            alloc_status_t sc = alloc_solve(&cold, v, P.fmin, P.fmax, &oc);
            if (sc == ALLOC_CAPPED) sc = alloc_solve(&cold, v, P.fmin, P.fmax, &oc);
            it_warm += ow.iterations;
            it_cold += oc.iterations;
            for (int i = 0; i < P.n; i++) df = fmax(df, fabs(ow.f_n[i] - oc.f_n[i]));
        }
        printf("    geom %d: face solves warm %ld, cold %ld over 300 steps; max |f_warm - f_cold| %.3g N\n",
               gi, it_warm, it_cold, df);
        CHECK(bad == 0);
        CHECK(df <= 1e-4, "%.3g", df);
        CHECK(it_warm < it_cold);
    }
}

/* (g) bad input: a NaN/inf wanted wrench gives the previous thrusts (clamped to
 * the bounds) or f_min before any solve, all axes flagged and an error code;
 * bad bounds and a bad configuration are refused. */
TEST(bad_input_safe)
{
    alloc_t al;
    prob_t P;
    geom_t g = geom_hexa();
    configure(&al, &P, &g, NULL, NULL, 0);
    set_bounds(&P, 0.3f, 6.0f);
    float v[6] = {0, 0, NAN, 0, 0, 0};
    alloc_result_t out;
    CHECK(alloc_solve(&al, v, P.fmin, P.fmax, &out) == ALLOC_ERR_INPUT);
    for (int i = 0; i < 6; i++) CHECK(out.f_n[i] == P.fmin[i]);
    CHECK(out.sat_axes == 0x3f);
    const float vg[6] = {0.1f, 0, 15.0f, 0.2f, 0, 0.05f};
    alloc_result_t good;
    CHECK(alloc_solve(&al, vg, P.fmin, P.fmax, &good) == ALLOC_OK);
    v[2] = 15.0f;
    v[4] = INFINITY;
    CHECK(alloc_solve(&al, v, P.fmin, P.fmax, &out) == ALLOC_ERR_INPUT);
    for (int i = 0; i < 6; i++) CHECK(out.f_n[i] == good.f_n[i]);
    float lo2[6], hi2[6];
    for (int i = 0; i < 6; i++) { lo2[i] = 0.3f; hi2[i] = 2.0f; }
    v[4] = -NAN;
    alloc_solve(&al, v, lo2, hi2, &out);
    CHECK(feasible(&(prob_t){.n = 6, .fmin = {0.3f, 0.3f, 0.3f, 0.3f, 0.3f, 0.3f},
                               .fmax = {2, 2, 2, 2, 2, 2}}, out.f_n), "clamped to the new bounds");
    hi2[3] = NAN;
    CHECK(alloc_solve(&al, vg, lo2, hi2, &out) == ALLOC_ERR_BOUNDS);
    for (int i = 0; i < 6; i++) CHECK(fm_isfinitef(out.f_n[i]) && out.f_n[i] >= 0.0f);
    hi2[3] = 0.1f;  /* below f_min */
    CHECK(alloc_solve(&al, vg, lo2, hi2, &out) == ALLOC_ERR_BOUNDS);
    lo2[3] = -1.0f;
    hi2[3] = 2.0f;
    CHECK(alloc_solve(&al, vg, lo2, hi2, &out) == ALLOC_ERR_BOUNDS);
    /* the warm start survives bad input: the good problem again is one face solve */
    CHECK(alloc_solve(&al, vg, P.fmin, P.fmax, &out) == ALLOC_OK);
    for (int i = 0; i < 6; i++) CHECK_NEAR(out.f_n[i], good.f_n[i], 1e-6);
    /* configuration */
    alloc_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.n_rotors = 0;
    CHECK(alloc_configure(&al, &cfg) == ALLOC_ERR_CONFIG);
    CHECK(alloc_solve(&al, vg, P.fmin, P.fmax, &out) == ALLOC_ERR_CONFIG);
    cfg.n_rotors = 13;
    CHECK(alloc_configure(&al, &cfg) == ALLOC_ERR_CONFIG);
    cfg.n_rotors = 4;
    CHECK(alloc_configure(&al, &cfg) == ALLOC_ERR_CONFIG, "B = 0");
    geom_B(&g, cfg.B);
    cfg.B[3][1] = NAN;
    CHECK(alloc_configure(&al, &cfg) == ALLOC_ERR_CONFIG);
    cfg.B[3][1] = 0.1f;
    cfg.weight[2] = -1.0f;
    CHECK(alloc_configure(&al, &cfg) == ALLOC_ERR_CONFIG);
}

/* (h) rank and controllable directions: a planar multirotor with parallel
 * axes cannot push sideways, so quad/hexa/octo have rank 4 with the
 * complement spanned by fx and fy; the canted hexa and the omnicopter have
 * rank 6. Bases are orthonormal and the complement is orthogonal to every
 * column of B. */
TEST(rank_report)
{
    const geom_t gs[5] = {geom_quad(), geom_hexa(), geom_octo(), geom_tilted_hexa(), geom_omni()};
    const int want[5] = {4, 4, 4, 6, 6};
    for (int gi = 0; gi < 5; gi++) {
        float B[6][NMAX];
        geom_B(&gs[gi], B);
        alloc_rank_t rr;
        CHECK(alloc_rank_report(B, gs[gi].n, 0.0f, &rr) == want[gi], "geom %d rank %d", gi, rr.rank);
        for (int a = 0; a < 6; a++)
            for (int b = 0; b < 6; b++) {
                double d = 0.0;
                for (int k = 0; k < 6; k++) d += (double)rr.basis[a][k] * rr.basis[b][k];
                CHECK_NEAR(d, a == b ? 1.0 : 0.0, 1e-5);
            }
        for (int j = rr.rank; j < 6; j++)
            for (int i = 0; i < gs[gi].n; i++) {
                double d = 0.0;
                for (int k = 0; k < 6; k++) d += (double)rr.basis[j][k] * B[k][i];
                CHECK_NEAR(d, 0.0, 1e-5);
            }
        if (want[gi] == 4) {
            /* complement projector = diag(1, 1, 0, 0, 0, 0) */
            for (int a = 0; a < 6; a++)
                for (int b = 0; b < 6; b++) {
                    double p = 0.0;
                    for (int j = 4; j < 6; j++) p += (double)rr.basis[j][a] * rr.basis[j][b];
                    CHECK_NEAR(p, (a == b && a < 2) ? 1.0 : 0.0, 1e-5);
                }
            CHECK(rr.uncontrollable_axes == (ALLOC_AXIS_BIT(ALLOC_FX) | ALLOC_AXIS_BIT(ALLOC_FY)),
                  "%x", rr.uncontrollable_axes);
        } else {
            CHECK(rr.uncontrollable_axes == 0);
        }
    }
    float B[6][NMAX];
    memset(B, 0, sizeof B);
    alloc_rank_t rr;
    CHECK(alloc_rank_report(B, 0, 0.0f, &rr) == -1);
    CHECK(alloc_rank_report(B, 3, 0.0f, &rr) == 0);
}

/* (i) the fixed-point fast path against the double value of the float
 * expression clamp(f0 + M v), within the bound documented in alloc_fixed.h,
 * and against the float solver wherever nothing is clamped. */
TEST(fixed_point_fast_path)
{
    const geom_t gs[4] = {geom_quad(), geom_octo(), geom_tilted_hexa(), geom_omni()};
    double worst_ratio = 0.0, worst_abs = 0.0, worst_float = 0.0;
    int bad = 0, unclamped = 0;
    for (int gi = 0; gi < 4; gi++) {
        alloc_t al;
        prob_t P;
        float fpref[NMAX];
        for (int i = 0; i < gs[gi].n; i++) fpref[i] = 2.0f;
        configure(&al, &P, &gs[gi], NULL, gi % 2 ? fpref : NULL, 0);
        alloc_fixed_t fx;
        CHECK(alloc_fixed_from_float(&fx, &al) == 0);
        for (int t = 0; t < 2000; t++) {
            int32_t vq[6], lo[NMAX], hi[NMAX], fq[NMAX];
            const double span[6] = {3, 3, 30, 1.5, 1.5, 0.5};
            for (int k = 0; k < 6; k++) vq[k] = (int32_t)lround(urange(-1, 1) * span[k] * 65536.0);
            if (gi != 2 && gi != 3) vq[0] = vq[1] = 0;
            if (t % 2 == 0) vq[2] = (int32_t)lround(urange(5, 25) * 65536.0);
            for (int i = 0; i < P.n; i++) { lo[i] = (int32_t)(0.2 * 65536); hi[i] = (int32_t)(7.0 * 65536); }
            uint32_t mask = alloc_fixed_fast(&fx, vq, lo, hi, fq);
            float vf[6], fl[NMAX], fh[NMAX];
            double vs = 0.0;
            for (int k = 0; k < 6; k++) { vf[k] = (float)(vq[k] / 65536.0); vs += fabs(vf[k]); }
            double bound = ldexp(1.0, -(fx.m_frac + 1)) * vs + 2.0 * ldexp(1.0, -17);
            for (int i = 0; i < P.n; i++) {
                fl[i] = 0.2f;
                fh[i] = 7.0f;
                double ref = al.f0[i];
                for (int k = 0; k < 6; k++) ref += (double)al.M[i][k] * vf[k];
                ref = fmin(fmax(ref, lo[i] / 65536.0), hi[i] / 65536.0);
                double e = fabs(fq[i] / 65536.0 - ref);
                worst_abs = fmax(worst_abs, e);
                worst_ratio = fmax(worst_ratio, e / bound);
                if (e > bound * (1.0 + 1e-9)) bad++;
            }
            if (mask == 0) {
                alloc_result_t out;
                alloc_reset(&al);
                alloc_solve(&al, vf, fl, fh, &out);
                unclamped++;
                for (int i = 0; i < P.n; i++)
                    worst_float = fmax(worst_float, fabs(fq[i] / 65536.0 - out.f_n[i]));
            }
        }
    }
    printf("    fixed vs exact: worst %.3g N (%.2f of the bound); vs float solver (%d unclamped) %.3g N\n",
           worst_abs, worst_ratio, unclamped, worst_float);
    CHECK(bad == 0, "%d over the bound", bad);
    CHECK(worst_float <= 1e-4, "%.3g", worst_float);
    CHECK(unclamped > 100);
}

/* B from the model parameters (mixer/effectiveness.c) against the cross
 * products written out here, for the shipped-style quad_x and tilted hexa. */
TEST(effectiveness_from_model)
{
    static const char *text =
        "name t\nmass 1.0\ninertia 0.011 0.011 0.021 0 0 0\nc_lift 8.9e-6\nkappa 0.016\n"
        "k_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n"
        "rotor 0.238157 0.137500 0.0 0.25 -0.433013 0.866025 cw\n"
        "rotor 0.238157 -0.137500 0.05 0.25 0.433013 0.866025 ccw\n"
        "rotor 0.0 -0.275 0.0 -0.5 0.0 0.866025 cw\n"
        "rotor -0.238157 -0.1375 -0.02 0.25 -0.433013 0.866025 ccw\n";
    airframe_t af;
    af_error_t err;
    CHECK(airframe_parse(text, strlen(text), &af, &err) == 0, "%s", err.msg);
    model_params_f mp;
    CHECK(model_params_from_airframe_f(&mp, &af) == 0);
    float B[6][NMAX];
    effectiveness_from_params_f(&mp, B);
    geom_t g;
    memset(&g, 0, sizeof g);
    g.n = af.n_rotors;
    g.kappa = af.kappa_m;
    for (int i = 0; i < g.n; i++) {
        memcpy(g.p[i], af.rotor[i].pos_m, sizeof g.p[i]);
        memcpy(g.k[i], af.rotor[i].axis, sizeof g.k[i]);
        g.spin[i] = af.rotor[i].spin;
    }
    float Bt[6][NMAX];
    geom_B(&g, Bt);
    for (int k = 0; k < 6; k++)
        for (int i = 0; i < NMAX; i++) CHECK_NEAR(B[k][i], i < g.n ? Bt[k][i] : 0.0f, 2e-7);
}

int main(void)
{
    RUN(hover_quad_analytic);
    RUN(omni_null_space_analytic);
    RUN(brute_force_random);
    RUN(brute_force_octo_yaw_secondary);
    RUN(kkt_random_up_to_12);
    RUN(attainable_reproduced);
    RUN(priority_yaw_saturation);
    RUN(brute_force_strict_priority);
    RUN(brute_force_hard_faces);
    RUN(iteration_cap);
    RUN(capped_calls_descend);
    RUN(warm_start);
    RUN(bad_input_safe);
    RUN(rank_report);
    RUN(fixed_point_fast_path);
    RUN(effectiveness_from_model);
    TEST_MAIN_END();
}
