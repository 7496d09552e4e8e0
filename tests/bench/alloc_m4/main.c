/* tests/bench/alloc_m4/main.c - Cortex-M4 instruction counts of alloc_solve in QEMU
 * (netduinoplus2, -icount shift=3: 8 ns of virtual time per instruction, SysTick
 * at 168 MHz, so instructions = ticks / 1.344; run.sh converts). Same geometry
 * and saturating set as tests/bench/bench_alloc.c (float, own sine), f_pref =
 * mid-range. Prints via semihosting. */
#include <stdint.h>
#include <string.h>
#include "mixer/alloc.h"
void sh_puts(const char *s);
#define SYST_CSR (*(volatile uint32_t *)0xE000E010)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018)
static void put_u(const char *label, uint32_t v)
{
    char b[64]; int n = 0;
    while (*label) b[n++] = *label++;
    char t[12]; int k = 0;
    do { t[k++] = (char)('0' + v % 10); v /= 10; } while (v);
    while (k) b[n++] = t[--k];
    b[n++] = '\n'; b[n] = 0;
    sh_puts(b);
}
static float fm_sinf_approx(float x) { /* range-reduced Taylor, enough for test wrenches */
    while (x > 3.14159265f) x -= 6.2831853f; while (x < -3.14159265f) x += 6.2831853f;
    float x2 = x * x; return x * (1 - x2 / 6 * (1 - x2 / 20 * (1 - x2 / 42 * (1 - x2 / 72))));
}
static float fm_cosf_approx(float x) { return fm_sinf_approx(x + 1.5707963f); }
static void ring(float B[6][AR_MAX_ROTORS], int n, float arm, float first_deg, float cant_deg)
{
    (void)cant_deg;
    memset(B, 0, sizeof(float) * 6 * AR_MAX_ROTORS);
    for (int i = 0; i < n; i++) {
        float a = (first_deg - 360.0f / (float)n * (float)i) * 3.14159265f / 180.0f;
        float px = arm * fm_cosf_approx(a), py = arm * fm_sinf_approx(a);
        int spin = i % 2 ? -1 : 1;
        B[2][i] = 1.0f; B[3][i] = py; B[4][i] = -px; B[5][i] = 0.016f * (float)spin;
    }
}
static void sat_wrench(int j, float fz, float v[6])
{
    float ph = 6.2831853f * (float)j / 64.0f, m = 1.0f + (float)(j % 4);
    v[0] = m * fm_cosf_approx(ph); v[1] = m * fm_sinf_approx(ph); v[2] = fz * (0.6f + 0.25f * (float)(j % 5));
    v[3] = 0.8f * m * fm_sinf_approx(ph); v[4] = 0.8f * m * fm_cosf_approx(3.0f * ph); v[5] = 0.6f * m * fm_sinf_approx(2.0f * ph + 0.3f);
}
int main(void)
{
    SYST_RVR = 0xFFFFFF; SYST_CVR = 0; SYST_CSR = 5;
    static alloc_t al;
    static const char *names[3] = {"quad ", "hexa ", "octo "};
    static const int ns[3] = {4, 6, 8};
    static const float fzs[3] = {9.8f, 17.7f, 24.5f};
    for (int a = 0; a < 3; a++) {
        alloc_config_t cfg;
        memset(&cfg, 0, sizeof cfg);
        cfg.n_rotors = ns[a];
        float pref[12];
        for (int i = 0; i < 12; i++) pref[i] = 3.15f;
        cfg.f_pref_n = pref;
        ring(cfg.B, ns[a], a == 0 ? 0.17f : (a == 1 ? 0.275f : 0.30f), a == 0 ? 45.0f : (a == 1 ? 30.0f : 22.5f), 0.0f);
        alloc_configure(&al, &cfg);
        float lo[12], hi[12];
        for (int i = 0; i < 12; i++) { lo[i] = 0.3f; hi[i] = 6.0f; }
        alloc_result_t out;
        uint32_t worst = 0, total = 0, wfaces = 0; int calls = 0;
        /* hover */
        float v[6] = {0, 0, fzs[a], 0.01f, 0, -0.005f};
        uint32_t t0 = SYST_CVR; alloc_solve(&al, v, lo, hi, &out); uint32_t t1 = SYST_CVR;
        sh_puts(names[a]);
        sh_puts("\n");
        put_u("  hover ticks ", (t0 - t1) & 0xFFFFFF);
        for (int j = 0; j < 64; j++) {
            sat_wrench(j, fzs[a], v);
            alloc_reset(&al);
            t0 = SYST_CVR; alloc_solve(&al, v, lo, hi, &out); t1 = SYST_CVR;
            uint32_t d = (t0 - t1) & 0xFFFFFF;
            total += d; calls++;
            if (d > worst) { worst = d; wfaces = (uint32_t)out.iterations; }
        }
        put_u("  sat_cold mean ticks ", total / calls);
        put_u("  sat_cold worst ticks ", worst);
        put_u("  worst faces ", wfaces);
        total = 0; worst = 0; calls = 0;
        for (int r = 0; r < 400; r++) {
            float ph = 6.2831853f * (float)r / 400.0f;
            v[0] = 0; v[1] = 0; v[2] = fzs[a] * 1.2f; v[3] = 1.2f * fm_sinf_approx(ph); v[4] = 1.2f * fm_sinf_approx(ph + 1.5707963f); v[5] = 0.5f * fm_sinf_approx(2.0f * ph);
            t0 = SYST_CVR; alloc_solve(&al, v, lo, hi, &out); t1 = SYST_CVR;
            uint32_t d = (t0 - t1) & 0xFFFFFF;
            total += d; calls++;
            if (d > worst) worst = d;
        }
        put_u("  sat_warm mean ticks ", total / calls);
        put_u("  sat_warm worst ticks ", worst);
        cfg.desat_passes = -1;   /* the same without the desaturation passes */
        alloc_configure(&al, &cfg);
        total = 0; worst = 0; calls = 0;
        for (int r = 0; r < 400; r++) {
            float ph = 6.2831853f * (float)r / 400.0f;
            v[0] = 0; v[1] = 0; v[2] = fzs[a] * 1.2f; v[3] = 1.2f * fm_sinf_approx(ph); v[4] = 1.2f * fm_sinf_approx(ph + 1.5707963f); v[5] = 0.5f * fm_sinf_approx(2.0f * ph);
            t0 = SYST_CVR; alloc_solve(&al, v, lo, hi, &out); t1 = SYST_CVR;
            uint32_t d = (t0 - t1) & 0xFFFFFF;
            total += d; calls++;
            if (d > worst) worst = d;
        }
        put_u("  sat_warm_nodesat mean ticks ", total / calls);
        put_u("  sat_warm_nodesat worst ticks ", worst);
    }
    return 0;
}
