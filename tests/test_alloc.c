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

int main(void)
{
    (void)axis_reach; (void)geom_tilted_hexa;
    RUN(hover_quad_analytic);
    RUN(omni_null_space_analytic);
    RUN(brute_force_random);
    RUN(brute_force_octo_yaw_secondary);
    TEST_MAIN_END();
}
