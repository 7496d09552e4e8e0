/* tests/bench/bench_alloc.c - host cost of mixer/alloc: ns per call and face solves
 * for the quad, hexa, octo, canted hexa and omnicopter, at hover (the fast
 * path) and over a fixed set of saturating wrenches (cold and warm start).
 * The geometry is written here (arms, cants, cube diagonals), as in
 * tests/test_alloc.c; B from an airframe comes from mixer/effectiveness.c. */
#include "tests/bench/bench_alloc.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include "mixer/alloc.h"

#define B_PI 3.14159265358979323846

static void ring(float B[6][AR_MAX_ROTORS], int n, double arm, double first_deg, double cant_deg)
{
    for (int i = 0; i < n; i++) {
        double a = (first_deg - 360.0 / n * i) * B_PI / 180.0;
        double p[3] = {arm * cos(a), arm * sin(a), 0.0};
        double c = cos(cant_deg * B_PI / 180.0), s = sin(cant_deg * B_PI / 180.0) * (i % 2 ? -1 : 1);
        double k[3] = {s * sin(a), -s * cos(a), c};   /* cant about the arm: c z + s (r x z) */
        int spin = i % 2 ? -1 : 1;
        double t[3] = {p[1] * k[2] - p[2] * k[1], p[2] * k[0] - p[0] * k[2], p[0] * k[1] - p[1] * k[0]};
        for (int q = 0; q < 3; q++) {
            B[q][i] = (float)k[q];
            B[3 + q][i] = (float)(t[q] + 0.016 * spin * k[q]);
        }
    }
}

static void omni(float B[6][AR_MAX_ROTORS])
{
    static const int corner[8][3] = {{1, 1, 1},  {1, -1, 1},  {-1, -1, 1},  {-1, 1, 1},
                                     {1, 1, -1}, {1, -1, -1}, {-1, -1, -1}, {-1, 1, -1}};
    static const int spin[8] = {1, -1, 1, -1, -1, 1, -1, 1};
    for (int i = 0; i < 8; i++) {
        double p[3], k[3] = {corner[i][2] / sqrt(3.0), corner[i][1] / sqrt(3.0), corner[i][0] / sqrt(3.0)};
        for (int q = 0; q < 3; q++) p[q] = 0.15 * corner[i][q];
        double t[3] = {p[1] * k[2] - p[2] * k[1], p[2] * k[0] - p[0] * k[2], p[0] * k[1] - p[1] * k[0]};
        for (int q = 0; q < 3; q++) {
            B[q][i] = (float)k[q];
            B[3 + q][i] = (float)(t[q] + 0.016 * spin[i] * k[q]);
        }
    }
}

/* returns n, or 0 for an unknown name; hover thrust in *fz */
static int airframe_B(const char *name, float B[6][AR_MAX_ROTORS], float *fz)
{
    memset(B, 0, sizeof(float) * 6 * AR_MAX_ROTORS);
    if (!strcmp(name, "quad")) { ring(B, 4, 0.17, 45.0, 0.0); *fz = 9.8f; return 4; }
    if (!strcmp(name, "hexa")) { ring(B, 6, 0.275, 30.0, 0.0); *fz = 17.7f; return 6; }
    if (!strcmp(name, "octo")) { ring(B, 8, 0.30, 22.5, 0.0); *fz = 24.5f; return 8; }
    if (!strcmp(name, "tilted_hexa")) { ring(B, 6, 0.275, 30.0, 30.0); *fz = 17.7f; return 6; }
    if (!strcmp(name, "omni")) { omni(B); *fz = 15.7f; return 8; }
    return 0;
}

#define N_SAT 64
/* the saturating set: yaw, roll/pitch and thrust demands beyond what the
 * rotors (0.3 .. 6 N) can give, alone and combined, in 64 directions */
static void sat_wrench(int j, float fz, float v[6])
{
    double ph = 2.0 * B_PI * j / N_SAT;
    double m = 1.0 + (j % 4);          /* 1x .. 4x */
    v[0] = (float)(1.0 * m * cos(ph));
    v[1] = (float)(1.0 * m * sin(ph));
    v[2] = fz * (float)(0.6 + 0.25 * (j % 5));
    v[3] = (float)(0.8 * m * sin(ph));
    v[4] = (float)(0.8 * m * cos(3.0 * ph));
    v[5] = (float)(0.6 * m * sin(2.0 * ph + 0.3));
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

typedef struct {
    long calls, face_solves;
    int max_face;
    float sink;
} run_stats_t;

static int bench_single = 0;   /* alloc_config_t.single_level of the runs */
static int run(const char *af, const char *sc, int reps, run_stats_t *st)
{
    alloc_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.single_level = bench_single;
    float fz;
    cfg.n_rotors = airframe_B(af, cfg.B, &fz);
    if (!cfg.n_rotors) return -1;
    /* f_pref = mid-range: what a mixer should configure (with 0 the
     * omnicopter's least-norm hover needs negative thrusts) */
    float lo[AR_MAX_ROTORS], hi[AR_MAX_ROTORS], pref[AR_MAX_ROTORS];
    for (int i = 0; i < cfg.n_rotors; i++) { lo[i] = 0.3f; hi[i] = 6.0f; pref[i] = 3.15f; }
    cfg.f_pref_n = pref;
    alloc_t al;
    if (alloc_configure(&al, &cfg) != 0) return -1;
    memset(st, 0, sizeof *st);
    alloc_result_t out;
    const int hover = !strcmp(sc, "hover"), cold = !strcmp(sc, "sat_cold");
    if (!hover && !cold && strcmp(sc, "sat_warm")) return -1;
    for (int r = 0; r < reps; r++) {
        float v[6] = {0, 0, fz, 0, 0, 0};
        if (hover) {
            v[3] = 0.01f * (float)(r % 7);    /* small attainable torques */
            v[5] = -0.005f * (float)(r % 5);
        } else if (cold) {
            sat_wrench(r % N_SAT, fz, v);
            alloc_reset(&al);
        } else {
            /* slowly turning: 400 steps per turn of the saturating set */
            double ph = 2.0 * B_PI * (r % 400) / 400.0;
            v[2] = fz * 1.2f;
            v[3] = (float)(1.2 * sin(ph));
            v[4] = (float)(1.2 * cos(ph));
            v[5] = (float)(0.5 * sin(2.0 * ph));
        }
        alloc_solve(&al, v, lo, hi, &out);
        st->calls++;
        st->face_solves += out.iterations;
        if (out.iterations > st->max_face) st->max_face = out.iterations;
        st->sink += out.f_n[0];
    }
    return 0;
}

long bench_alloc_run(const char *airframe, const char *scenario, int reps)
{
    run_stats_t st;
    if (run(airframe, scenario, reps, &st) != 0) return -1;
    return st.face_solves;
}

void bench_alloc_report(void)
{
    static const char *afs[5] = {"quad", "hexa", "octo", "tilted_hexa", "omni"};
    static const char *scs[4] = {"hover", "sat_cold", "sat_warm", "sat_warm"};
    printf("%-32s %10s %10s %8s\n", "allocator (host, f_pref mid)", "ns/call", "faces/call", "max");
    for (int a = 0; a < 5; a++)
        for (int s = 0; s < 4; s++) {
            bench_single = s == 3;   /* last row: one weighted level (no strict priority) */
            run_stats_t st;
            const int reps = 20000;
            run(afs[a], scs[s], reps / 10, &st);   /* warm the caches */
            double t0 = now_s();
            run(afs[a], scs[s], reps, &st);
            double dt = now_s() - t0;
            char name[48];
            snprintf(name, sizeof name, "alloc %s %s%s", afs[a], scs[s], s == 3 ? " 1level" : "");
            printf("%-32s %10.0f %10.2f %8d\n", name, 1e9 * dt / (double)st.calls,
                   (double)st.face_solves / (double)st.calls, st.max_face);
        }
    bench_single = 0;
}
