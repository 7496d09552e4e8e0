/* tests/bench/alloc_m4/main.c - Cortex-M4 instruction counts of alloc_solve in QEMU
 * (netduinoplus2, -icount shift=3: 8 ns of virtual time per instruction, SysTick
 * at 168 MHz, so instructions = ticks / 1.344; run.sh converts). Same geometry
 * and saturating set as tests/bench/bench_alloc.c (float, own sine), bounds
 * 0.3 .. 6 N, f_pref = mid-range. Cases per airframe (quad, hexa, octo):
 *   hover      the fast path (a small attainable torque); hover_jitter the
 *              same with bounds that change on every call
 *   sat_cold   the 64 saturating wrenches, each solved from a reset allocator
 *   warm_turn  a slowly turning saturating demand, as in flight with a big yaw
 *              demand: 1.2 x hover thrust, 1.2 N m roll/pitch turning once in
 *              400 calls, yaw 0.5 sin(2 phase) N m (beyond the yaw reach)
 *   warm_sweep the 64 saturating wrenches visited in turn, 40 calls from one to
 *              the next (linear), warm: the same demands changing slowly
 *   *_capK     the two warm cases with max_iter = K face solves per call
 *              (K = 1, 2, 4; ALLOC_RT_MAX_ITER is one of them): a capped call
 *              returns its feasible best-so-far and the next call goes on from
 *              there. "capped" counts those calls, "run" the longest run of
 *              consecutive capped calls: a capped transition reaches the exact
 *              optimum (ALLOC_OK) on the call after its run
 *   *_rt       the two warm cases with the real-time bound ALLOC_RT_MAX_ITER,
 *              ALLOC_RT_COUNT_FACTOR; "dev" is the largest |f - f*| of a call
 *              (uN), f* from an uncapped allocator fed the same calls
 *   warm_jitter the warm sweep with bounds that change on every call (as in
 *              flight, where f_max follows the filtered battery voltage), with
 *              the real-time bound: nothing cached on the bounds helps here
 * Prints one "<airframe> <case> <statistic> ticks <n>" line per figure via
 * semihosting; the worst face count of each warm case as "faces <n>". */
#include <stdint.h>
#include <string.h>
#include "mixer/alloc.h"
#include "tests/bench/alloc_m4/probe.h"

static void put_line(const char *a, const char *b, const char *c, uint32_t v)
{
    char buf[96];
    int n = 0;
    const char *parts[3] = {a, b, c};
    for (int p = 0; p < 3; p++) {
        for (const char *s = parts[p]; *s; s++) buf[n++] = *s;
        buf[n++] = ' ';
    }
    char t[12];
    int k = 0;
    do { t[k++] = (char)('0' + v % 10); v /= 10; } while (v);
    while (k) buf[n++] = t[--k];
    buf[n++] = '\n';
    buf[n] = 0;
    sh_puts(buf);
}

static float sin_approx(float x)   /* range-reduced Taylor, enough for test wrenches */
{
    while (x > 3.14159265f) x -= 6.2831853f;
    while (x < -3.14159265f) x += 6.2831853f;
    float x2 = x * x;
    return x * (1 - x2 / 6 * (1 - x2 / 20 * (1 - x2 / 42 * (1 - x2 / 72))));
}
static float cos_approx(float x) { return sin_approx(x + 1.5707963f); }

static void ring(float B[6][AR_MAX_ROTORS], int n, float arm, float first_deg)
{
    memset(B, 0, sizeof(float) * 6 * AR_MAX_ROTORS);
    for (int i = 0; i < n; i++) {
        float a = (first_deg - 360.0f / (float)n * (float)i) * 3.14159265f / 180.0f;
        float px = arm * cos_approx(a), py = arm * sin_approx(a);
        int spin = i % 2 ? -1 : 1;
        B[2][i] = 1.0f;
        B[3][i] = py;
        B[4][i] = -px;
        B[5][i] = 0.016f * (float)spin;
    }
}

#define N_SAT 64
static void sat_wrench(int j, float fz, float v[6])
{
    float ph = 6.2831853f * (float)j / (float)N_SAT, m = 1.0f + (float)(j % 4);
    v[0] = m * cos_approx(ph);
    v[1] = m * sin_approx(ph);
    v[2] = fz * (0.6f + 0.25f * (float)(j % 5));
    v[3] = 0.8f * m * sin_approx(ph);
    v[4] = 0.8f * m * cos_approx(3.0f * ph);
    v[5] = 0.6f * m * sin_approx(2.0f * ph + 0.3f);
}

typedef struct {
    uint32_t worst, total, calls, worst_faces, capped, run, max_run, dev_un;
} stat_t;

static alloc_t exact;    /* uncapped, for the deviation of the capped calls */
static int use_exact;

static uint32_t timed(alloc_t *al, const float v[6], const float *lo, const float *hi,
                      alloc_result_t *out, stat_t *st)
{
    uint32_t t0 = SYST_CVR;
    alloc_solve(al, v, lo, hi, out);
    uint32_t t1 = SYST_CVR;
    uint32_t d = (t0 - t1) & 0xFFFFFF;
    st->total += d;
    st->calls++;
    if (d > st->worst) st->worst = d;
    if ((uint32_t)out->iterations > st->worst_faces) st->worst_faces = (uint32_t)out->iterations;
    if (out->status == ALLOC_CAPPED) {
        st->capped++;
        if (++st->run > st->max_run) st->max_run = st->run;
    } else {
        st->run = 0;
    }
    if (use_exact) {
        alloc_result_t ox;
        alloc_solve(&exact, v, lo, hi, &ox);
        for (int i = 0; i < al->n; i++) {
            float e = out->f_n[i] - ox.f_n[i];
            if (e < 0.0f) e = -e;
            const uint32_t u = (uint32_t)(e * 1e6f + 0.5f);
            if (u > st->dev_un) st->dev_un = u;
        }
    }
    return d;
}

static void report(const char *af, const char *sc, const stat_t *st)
{
    put_line(af, sc, "worst ticks", st->worst);
    put_line(af, sc, "mean ticks", st->total / st->calls);
    put_line(af, sc, "faces", st->worst_faces);
    put_line(af, sc, "capped", st->capped);
    put_line(af, sc, "run", st->max_run);
    put_line(af, sc, "dev", st->dev_un);
}

static void warm_cases(alloc_t *al, const char *name, float fz, const float *lo, const float *hi,
                       const char *turn_name, const char *sweep_name, int jitter)
{
    alloc_result_t out;
    float v[6];
    stat_t turn = {0};
    alloc_reset(al);
    alloc_reset(&exact);
    for (int r = 0; r < 800; r++) {   /* two turns: the first warms the face cache */
        float ph = 6.2831853f * (float)r / 400.0f;
        v[0] = v[1] = 0.0f;
        v[2] = fz * 1.2f;
        v[3] = 1.2f * sin_approx(ph);
        v[4] = 1.2f * cos_approx(ph);
        v[5] = 0.5f * sin_approx(2.0f * ph);
        if (r < 400) {
            alloc_solve(al, v, lo, hi, &out);
            if (use_exact) alloc_solve(&exact, v, lo, hi, &out);
        }
        else timed(al, v, lo, hi, &out, &turn);
    }
    report(name, turn_name, &turn);

    stat_t sweep = {0};
    alloc_reset(al);
    alloc_reset(&exact);
    sat_wrench(0, fz, v);
    alloc_solve(al, v, lo, hi, &out);   /* start warm */
    if (use_exact) alloc_solve(&exact, v, lo, hi, &out);
    float va[6], vb[6];
    for (int j = 0; j < N_SAT; j++) {
        sat_wrench(j, fz, va);
        sat_wrench((j + 1) % N_SAT, fz, vb);
        for (int s = 0; s < 40; s++) {
            const float t = (float)s / 40.0f;
            for (int k = 0; k < 6; k++) v[k] = va[k] + t * (vb[k] - va[k]);
            float hj[AR_MAX_ROTORS];
            for (int i = 0; i < AR_MAX_ROTORS; i++)   /* +-2 mN, a new value every call */
                hj[i] = hi[i] - 0.001f * (float)((j * 40 + s + i) % 5);
            timed(al, v, lo, jitter ? hj : hi, &out, &sweep);
        }
    }
    report(name, sweep_name, &sweep);
}

int main(void)
{
    SYST_RVR = 0xFFFFFF;
    SYST_CVR = 0;
    SYST_CSR = 5;
    static alloc_t al;
    static const char *names[3] = {"quad", "hexa", "octo"};
    static const int ns[3] = {4, 6, 8};
    static const float fzs[3] = {9.8f, 17.7f, 24.5f}, arms[3] = {0.17f, 0.275f, 0.30f},
                       first[3] = {45.0f, 30.0f, 22.5f};
    for (int a = 0; a < 3; a++) {
        alloc_config_t cfg;
        memset(&cfg, 0, sizeof cfg);
        cfg.n_rotors = ns[a];
        float pref[AR_MAX_ROTORS], lo[AR_MAX_ROTORS], hi[AR_MAX_ROTORS];
        for (int i = 0; i < AR_MAX_ROTORS; i++) { pref[i] = 3.15f; lo[i] = 0.3f; hi[i] = 6.0f; }
        cfg.f_pref_n = pref;
        ring(cfg.B, ns[a], arms[a], first[a]);
        alloc_configure(&al, &cfg);
        alloc_result_t out;
        float v[6];

        stat_t hov = {0};
        for (int r = 0; r < 8; r++) {
            v[0] = v[1] = 0.0f;
            v[2] = fzs[a];
            v[3] = 0.01f * (float)(r % 7);
            v[4] = 0.0f;
            v[5] = -0.005f * (float)(r % 5);
            timed(&al, v, lo, hi, &out, &hov);
        }
        report(names[a], "hover", &hov);
        stat_t hovj = {0};
        for (int r = 0; r < 8; r++) {
            float hj[AR_MAX_ROTORS];
            for (int i = 0; i < AR_MAX_ROTORS; i++) hj[i] = hi[i] - 0.001f * (float)((r + i) % 5);
            v[0] = v[1] = 0.0f;
            v[2] = fzs[a];
            v[3] = 0.01f * (float)(r % 7);
            v[4] = 0.0f;
            v[5] = -0.005f * (float)(r % 5);
            timed(&al, v, lo, hj, &out, &hovj);
        }
        report(names[a], "hover_jitter", &hovj);

        stat_t cold = {0};
        for (int j = 0; j < N_SAT; j++) {
            sat_wrench(j, fzs[a], v);
            alloc_reset(&al);
            timed(&al, v, lo, hi, &out, &cold);
        }
        report(names[a], "sat_cold", &cold);

        warm_cases(&al, names[a], fzs[a], lo, hi, "warm_turn", "warm_sweep", 0);
        static const int caps[3] = {1, 2, 4};
        static const char *tn[3] = {"warm_turn_cap1", "warm_turn_cap2", "warm_turn_cap4"};
        static const char *sn[3] = {"warm_sweep_cap1", "warm_sweep_cap2", "warm_sweep_cap4"};
        alloc_configure(&exact, &cfg);   /* uncapped: max_iter 0 = 2N + 4 */
        use_exact = 1;
        for (int c = 0; c < 3; c++) {
            cfg.max_iter = caps[c];
            alloc_configure(&al, &cfg);
            warm_cases(&al, names[a], fzs[a], lo, hi, tn[c], sn[c], 0);
        }
        cfg.max_iter = ALLOC_RT_MAX_ITER;
        cfg.count_factor = ALLOC_RT_COUNT_FACTOR;
        alloc_configure(&al, &cfg);
        warm_cases(&al, names[a], fzs[a], lo, hi, "warm_turn_rt", "warm_sweep_rt", 0);
        warm_cases(&al, names[a], fzs[a], lo, hi, "warm_turn_rtj", "warm_jitter", 1);
        use_exact = 0;
        cfg.count_factor = 0;
    }
    return 0;
}
