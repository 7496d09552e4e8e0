/* firmware/mavlink/mav_params.c - every setting as a named MAVLink parameter
 * (mav_vehicle.h). One table: name, where the value lives (airframe key,
 * controller gain, failsafe time, flight-stack constant, MAVLink setting),
 * its range, and whether it may change while armed. Airframe values are
 * checked by the airframe parser's own ranges (airframe_check_value) and the
 * inertia by its positive-definiteness test; a changed airframe value asks
 * for fc_init (the gains are then derived from the airframe again, as at
 * boot). Rotor geometry follows the static table: AF_R<i>_PX..PZ (hub, m),
 * _KX.._KZ (thrust axis, renormalised), _SPIN (+1 cw, -1 ccw) per rotor.
 * Values travel as float (MAV_PARAM_TYPE_REAL32, or INT32 by C cast). */
#include <stddef.h>
#include <string.h>
#include "firmware/mavlink/mav_vehicle.h"
#include "model/binary64.h"

typedef enum { G_AF = 0, G_AF_INT, G_AF_ENUM, G_CTL, G_FS, G_FC, G_SET, G_SET_INT } pgroup_t;
enum { P_LIVE = 1 };       /* may change while armed */

typedef struct {
    const char *name;
    uint8_t group;          /* pgroup_t */
    uint8_t n;              /* consecutive floats written (x and y gains: 2) */
    uint8_t flags;
    uint16_t off;           /* byte offset in the group's struct */
    const char *key;        /* airframe key (range check) */
    float lo, hi;           /* range of non-airframe values */
} pdef_t;

#define AF(nm, key, field) {nm, G_AF, 1, 0, (uint16_t)offsetof(airframe_t, field), key, 0, 0}
#define AFI(nm, key, field) {nm, G_AF_INT, 1, 0, (uint16_t)offsetof(airframe_t, field), key, 0, 0}
#define CTL(nm, field, n, fl, lo, hi) {nm, G_CTL, n, fl, (uint16_t)offsetof(ctl_gains_t, field), NULL, lo, hi}
#define FS(nm, field, lo, hi) {nm, G_FS, 1, 0, (uint16_t)offsetof(fs_cfg_t, field), NULL, lo, hi}
#define FCP(nm, field, lo, hi) {nm, G_FC, 1, 0, (uint16_t)offsetof(fc_params_t, field), NULL, lo, hi}
#define SETF(nm, field, lo, hi) {nm, G_SET, 1, P_LIVE, (uint16_t)offsetof(mav_settings_t, field), NULL, lo, hi}
#define SETI(nm, field, lo, hi) {nm, G_SET_INT, 1, P_LIVE, (uint16_t)offsetof(mav_settings_t, field), NULL, lo, hi}

static const pdef_t P[] = {
    AF("AF_MASS", "mass", mass_kg),
    AF("AF_IXX", "inertia", inertia_kg_m2[0]), AF("AF_IYY", "inertia", inertia_kg_m2[1]),
    AF("AF_IZZ", "inertia", inertia_kg_m2[2]), AF("AF_IXY", "inertia", inertia_kg_m2[3]),
    AF("AF_IXZ", "inertia", inertia_kg_m2[4]), AF("AF_IYZ", "inertia", inertia_kg_m2[5]),
    AF("AF_C_LIFT", "c_lift", c_lift), AF("AF_KAPPA", "kappa", kappa_m), AF("AF_K_T", "k_t", k_t),
    AF("AF_R_MOTOR", "r_motor", r_motor_ohm), AF("AF_J_ROTOR", "j_rotor", j_rotor_kg_m2),
    AF("AF_VCC", "vcc", vcc_v), AF("AF_DUTY_MIN", "duty_min", duty_min),
    AF("AF_DUTY_MAX", "duty_max", duty_max), AF("AF_PWM_MIN_US", "pwm_min_us", pwm_min_us),
    AF("AF_PWM_MAX_US", "pwm_max_us", pwm_max_us), AF("AF_ESC_FRAME_HZ", "esc_frame_hz", esc_frame_hz),
    AFI("AF_MOTOR_POLES", "motor_poles", motor_poles),
    {"AF_ESC_PROTO", G_AF_ENUM, 1, 0, (uint16_t)offsetof(airframe_t, esc_protocol), NULL, 0,
     (float)(AF_ESC_PROTOCOL_COUNT - 1)},
    {"AF_ESC_TELEM", G_AF_ENUM, 1, 0, (uint16_t)offsetof(airframe_t, esc_telemetry), NULL, 0,
     (float)(AF_ESC_TELEM_COUNT - 1)},
    AF("AF_BATT_R", "battery_r", battery_r_ohm),
    CTL("CTL_KPOS_XY", k_pos, 2, P_LIVE, 0, 1e4f), CTL("CTL_KPOS_Z", k_pos[2], 1, P_LIVE, 0, 1e4f),
    CTL("CTL_KVEL_XY", k_vel, 2, P_LIVE, 0, 1e4f), CTL("CTL_KVEL_Z", k_vel[2], 1, P_LIVE, 0, 1e4f),
    CTL("CTL_KPOSI_XY", k_pos_i, 2, P_LIVE, 0, 1e4f), CTL("CTL_KPOSI_Z", k_pos_i[2], 1, P_LIVE, 0, 1e4f),
    CTL("CTL_KATT_RP", k_att, 2, P_LIVE, 0, 1e6f), CTL("CTL_KATT_Y", k_att[2], 1, P_LIVE, 0, 1e6f),
    CTL("CTL_KRATE_RP", k_rate, 2, P_LIVE, 0, 1e4f), CTL("CTL_KRATE_Y", k_rate[2], 1, P_LIVE, 0, 1e4f),
    CTL("CTL_KATTI_RP", k_att_i, 2, P_LIVE, 0, 1e8f), CTL("CTL_KATTI_Y", k_att_i[2], 1, P_LIVE, 0, 1e8f),
    CTL("CTL_AXY_MAX", a_xy_max_m_s2, 1, 0, 0.1f, 50), CTL("CTL_AUP_MAX", a_up_max_m_s2, 1, 0, 0.1f, 50),
    CTL("CTL_ADN_MAX", a_down_max_m_s2, 1, 0, 0.1f, 9.8f), CTL("CTL_TILT_MAX", tilt_max_rad, 1, 0, 0.05f, 1.4f),
    CTL("CTL_VREF_MAX", v_ref_max_m_s, 1, 0, 0.05f, 20), CTL("CTL_AREF_MAX", a_ref_max_m_s2, 1, 0, 0.05f, 20),
    CTL("CTL_VDN_MAX", v_ref_down_max_m_s, 1, 0, 0.05f, 10), CTL("CTL_VLAND", v_land_m_s, 1, 0, 0.05f, 5),
    CTL("CTL_RATE_MAX", rate_max_rad_s, 1, 0, 0.1f, 35), CTL("CTL_THR_MIN", thrust_min_frac, 1, 0, 0, 0.9f),
    FS("FS_LINK_TO_S", link_timeout_s, 0.02f, 10), FS("FS_HOLD_S", hold_s, 0, 120),
    FS("FS_CRASH_RAD", crash_angle_rad, 0.2f, 3.2f), FS("FS_CRASH_S", crash_s, 0.01f, 5),
    FS("FS_LAND_DET_S", land_detect_s, 0.05f, 10), FS("FS_ARM_TILT_RAD", arm_tilt_max_rad, 0.02f, 1.6f),
    FS("FS_READY_S", ready_s, 0, 60), FS("FS_VBAT_MIN_V", vbat_min_v, 0, 1000),
    FS("FS_VBAT_MAX_V", vbat_max_v, 0, 1000),
    FCP("FD_DETECT_S", fail_detect_s, 0.001f, 1), FCP("FD_REL", fail_rel, 0, 1),
    FCP("FD_ABS_RAD_S", fail_abs_rad_s, 0, 1e4f), FCP("ARM_THR_MAX", arm_throttle_max, 0, 0.5f),
    SETI("MAV_SYS_ID", sys_id, 1, 254), SETF("MAV_GCS_TO_S", gcs_timeout_s, 0.5f, 60),
    SETF("MAV_OFFB_TO_S", offb_timeout_s, 0.05f, 10), SETF("MAV_TKOFF_ALT", takeoff_alt_m, 0.2f, 100),
    SETF("MAV_ACC_RAD", accept_radius_m, 0.05f, 100),
    SETF("ORIGIN_LAT", origin_lat_deg, -90, 90), SETF("ORIGIN_LON", origin_lon_deg, -180, 180),
    SETF("ORIGIN_ALT", origin_alt_m, -1000, 10000),
    SETI("MAV_UART", mav_uart, 0, 6), SETI("MAV_BAUD", mav_baud, 1200, 3000000),
    SETI("RC_UART", rc_uart, 0, 6), SETI("RC_BAUD", rc_baud, 1200, 3000000),
    SETF("LOOP_RATE_HZ", loop_rate_hz, 100, 8000), SETI("MAV_SAVE_ON_SET", save_on_set, 0, 1),
};
#define N_STATIC ((int)(sizeof P / sizeof P[0]))
#define ROTOR_VALUES 7

void mav_settings_default(mav_settings_t *s)
{
    memset(s, 0, sizeof *s);
    s->sys_id = 1;
    s->gcs_timeout_s = 5.0f;
    s->offb_timeout_s = 0.5f;
    s->takeoff_alt_m = 2.5f;
    s->accept_radius_m = 0.3f;
    s->origin_lat_deg = 47.397742f; /* the customary SITL field (Zurich) */
    s->origin_lon_deg = 8.545594f;
    s->origin_alt_m = 488.0f;
    s->mav_uart = 2;
    s->mav_baud = 115200;
    s->rc_uart = 1;
    s->rc_baud = 420000;
    s->loop_rate_hz = 1000.0f;
    s->save_on_set = 1;
}

static int n_rotors(const mav_env_t *env)
{
    int n = env->af->n_rotors;
    return n < 0 ? 0 : (n > AR_MAX_ROTORS ? AR_MAX_ROTORS : n);
}

int mav_param_count(const mav_env_t *env) { return N_STATIC + ROTOR_VALUES * n_rotors(env); }

static const char *const ROTOR_SUFFIX[ROTOR_VALUES] = {"PX", "PY", "PZ", "KX", "KY", "KZ", "SPIN"};

static void rotor_name(int idx, char name[MAV_PARAM_ID_LEN + 1])
{
    int r = idx / ROTOR_VALUES + 1, c = idx % ROTOR_VALUES;
    size_t k = 0;
    name[k++] = 'A'; name[k++] = 'F'; name[k++] = '_'; name[k++] = 'R';
    if (r >= 10) name[k++] = (char)('0' + r / 10);
    name[k++] = (char)('0' + r % 10);
    name[k++] = '_';
    for (const char *s = ROTOR_SUFFIX[c]; *s; s++) name[k++] = *s;
    name[k] = '\0';
}

static void name_of(const mav_env_t *env, int idx, char name[MAV_PARAM_ID_LEN + 1])
{
    (void)env;
    if (idx < N_STATIC) {
        size_t k = 0;
        for (; P[idx].name[k] && k < MAV_PARAM_ID_LEN; k++) name[k] = P[idx].name[k];
        name[k] = '\0';
    } else {
        rotor_name(idx - N_STATIC, name);
    }
}

int mav_param_find(const mav_env_t *env, const char *id)
{
    char want[MAV_PARAM_ID_LEN + 1];
    size_t k = 0;
    for (; k < MAV_PARAM_ID_LEN && id[k]; k++) want[k] = id[k];
    want[k] = '\0';
    int n = mav_param_count(env);
    for (int i = 0; i < n; i++) {
        char nm[MAV_PARAM_ID_LEN + 1];
        name_of(env, i, nm);
        if (strcmp(nm, want) == 0) return i;
    }
    return -1;
}

static void *field(mav_env_t *env, mav_settings_t *set, const pdef_t *d)
{
    switch (d->group) {
    case G_AF: case G_AF_INT: case G_AF_ENUM: return (char *)env->af + d->off;
    case G_CTL: return (char *)&env->fc->prm.ctl + d->off;
    case G_FS: return (char *)&env->fc->prm.fs + d->off;
    case G_FC: return (char *)&env->fc->prm + d->off;
    default: return (char *)set + d->off;
    }
}

int mav_param_get(const mav_env_t *env, const mav_settings_t *set, int idx, char name[MAV_PARAM_ID_LEN + 1],
                  float *value, uint8_t *type)
{
    if (idx < 0 || idx >= mav_param_count(env)) return -1;
    name_of(env, idx, name);
    if (idx >= N_STATIC) {
        const af_rotor_t *r = &env->af->rotor[(idx - N_STATIC) / ROTOR_VALUES];
        int c = (idx - N_STATIC) % ROTOR_VALUES;
        *type = c == 6 ? MAV_PARAM_INT32 : MAV_PARAM_REAL32;
        *value = c < 3 ? (float)r->pos_m[c] : (c < 6 ? (float)r->axis[c - 3] : (float)r->spin);
        return 0;
    }
    const pdef_t *d = &P[idx];
    const void *f = field((mav_env_t *)(uintptr_t)env, (mav_settings_t *)(uintptr_t)set, d);
    switch (d->group) {
    case G_AF: *value = (float)*(const double *)f; *type = MAV_PARAM_REAL32; break;
    case G_AF_INT: *value = (float)*(const int *)f; *type = MAV_PARAM_INT32; break;
    case G_AF_ENUM:
        *value = d->off == offsetof(airframe_t, esc_protocol) ? (float)env->af->esc_protocol
                                                              : (float)env->af->esc_telemetry;
        *type = MAV_PARAM_INT32;
        break;
    case G_SET_INT: *value = (float)*(const int32_t *)f; *type = MAV_PARAM_INT32; break;
    default: *value = *(const float *)f; *type = MAV_PARAM_REAL32; break;
    }
    return 0;
}

/* float -> binary64 bits, exactly (no double arithmetic on a float-only target) */
static uint64_t b64_of_float(float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    uint64_t sign = (uint64_t)(u >> 31) << 63;
    int e = (int)((u >> 23) & 0xFFu);
    uint64_t m = u & 0x7FFFFFu;
    if (e == 0xFF) return sign | 0x7FF0000000000000ull | (m << 29);
    if (e == 0) {
        if (m == 0) return sign;
        e = 1;
        while (!(m & 0x800000u)) { m <<= 1; e--; } /* subnormal: normalise */
        m &= 0x7FFFFFu;
    }
    return sign | ((uint64_t)(e - 127 + 1023) << 52) | (m << 29);
}

static double double_of_float(float f)
{
    uint64_t b = b64_of_float(f);
    return b64_double(b);
}

static int is_int(float v) { return v == (float)(int32_t)v && v > -2.1e9f && v < 2.1e9f; }

static mav_pset_t set_rotor(mav_env_t *env, int idx, float value, int *reinit)
{
    af_rotor_t *r = &env->af->rotor[idx / ROTOR_VALUES];
    int c = idx % ROTOR_VALUES;
    if (c == 6) {
        if (value != 1.0f && value != -1.0f) return MAV_PSET_RANGE;
        r->spin = (int)value;
    } else {
        if (airframe_check_value("rotor", b64_of_float(value))) return MAV_PSET_RANGE;
        if (c < 3) {
            r->pos_m[c] = double_of_float(value);
        } else {
            /* axis: the parser normalises; here the other two components stay and
             * the whole is renormalised in float (read back what results) */
            float a[3] = {(float)r->axis[0], (float)r->axis[1], (float)r->axis[2]};
            a[c - 3] = value;
            float n2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
            if (!(n2 > 1e-12f)) return MAV_PSET_RANGE;
            float inv = 1.0f / fm_sqrtf(n2);
            for (int k = 0; k < 3; k++) r->axis[k] = double_of_float(a[k] * inv);
        }
    }
    *reinit = 1;
    return MAV_PSET_OK;
}

mav_pset_t mav_param_set(mav_env_t *env, mav_settings_t *set, int idx, float value, int *reinit)
{
    *reinit = 0;
    if (idx < 0 || idx >= mav_param_count(env)) return MAV_PSET_UNKNOWN;
    if (!fm_isfinitef(value)) return MAV_PSET_RANGE;
    int armed = fs_is_armed(env->fc->fs.state);
    if (idx >= N_STATIC) return armed ? MAV_PSET_ARMED : set_rotor(env, idx - N_STATIC, value, reinit);
    const pdef_t *d = &P[idx];
    if (armed && !(d->flags & P_LIVE)) return MAV_PSET_ARMED;
    void *f = field(env, set, d);
    switch (d->group) {
    case G_AF: {
        if (airframe_check_value(d->key, b64_of_float(value))) return MAV_PSET_RANGE;
        double *x = f, old = *x;
        *x = double_of_float(value);
        af_error_t err;
        if (airframe_check(env->af, &err)) { /* inertia, duty and pulse ranges as the parser */
            *x = old;
            return MAV_PSET_RANGE;
        }
        *reinit = 1;
        return MAV_PSET_OK;
    }
    case G_AF_INT: {
        if (!is_int(value) || airframe_check_value(d->key, b64_of_float(value))) return MAV_PSET_RANGE;
        int *x = f, old = *x;
        *x = (int)value;
        af_error_t err;
        if (airframe_check(env->af, &err)) { /* e.g. odd motor_poles */
            *x = old;
            return MAV_PSET_RANGE;
        }
        *reinit = 1;
        return MAV_PSET_OK;
    }
    case G_AF_ENUM:
        if (!is_int(value) || value < d->lo || value > d->hi) return MAV_PSET_RANGE;
        if (d->off == offsetof(airframe_t, esc_protocol)) env->af->esc_protocol = (af_esc_protocol_t)(int)value;
        else env->af->esc_telemetry = (af_esc_telemetry_t)(int)value;
        *reinit = 1;
        return MAV_PSET_OK;
    case G_SET_INT:
        if (!is_int(value) || value < d->lo || value > d->hi) return MAV_PSET_RANGE;
        *(int32_t *)f = (int32_t)value;
        return MAV_PSET_OK;
    default:
        break;
    }
    if (value < d->lo || value > d->hi) return MAV_PSET_RANGE;
    for (int k = 0; k < d->n; k++) ((float *)f)[k] = value;
    fc_t *fc = env->fc;
    if (d->group == G_CTL) {
        if (armed) { /* a gain (P_LIVE) into the running controller */
            for (int k = 0; k < d->n; k++) ((float *)(void *)((char *)&fc->ctl.g + d->off))[k] = value;
        } else {
            ctl_init(&fc->ctl, &fc->prm.ctl, &fc->act);
        }
    } else if (d->group == G_FS) {
        fs_init(&fc->fs, &fc->prm.fs);
    }
    return MAV_PSET_OK;
}

void mav_reinit_fc(mav_env_t *env)
{
    fc_t *fc = env->fc;
    const mixer_backend_t *be = mixer_backend(&fc->mix);
    fc_init_mixer(fc, env->af, fc->prm.dt_s, be);
}

/* ---- the store blob ---- */

static uint32_t fnv1a(const char *s)
{
    uint32_t h = 2166136261u;
    while (*s) { h ^= (uint8_t)*s++; h *= 16777619u; }
    return h;
}

static void put32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

size_t mav_params_pack(const mav_env_t *env, const mav_settings_t *set, uint8_t *buf, size_t cap)
{
    int n = mav_param_count(env);
    size_t len = 6u + 8u * (size_t)n;
    if (cap < len) return 0;
    memcpy(buf, "MVP1", 4);
    buf[4] = (uint8_t)(n & 0xFF);
    buf[5] = (uint8_t)(n >> 8);
    for (int i = 0; i < n; i++) {
        char name[MAV_PARAM_ID_LEN + 1];
        float v;
        uint8_t type;
        mav_param_get(env, set, i, name, &v, &type);
        uint32_t bits;
        memcpy(&bits, &v, 4);
        put32(buf + 6 + 8 * i, fnv1a(name));
        put32(buf + 10 + 8 * i, bits);
    }
    return len;
}

int mav_params_unpack(mav_env_t *env, mav_settings_t *set, const uint8_t *buf, size_t len, int *reinit)
{
    *reinit = 0;
    if (len < 6 || memcmp(buf, "MVP1", 4) != 0) return -1;
    size_t n = (size_t)buf[4] | (size_t)buf[5] << 8;
    if (len != 6 + 8 * n) return -1;
    int applied = 0;
    for (int pass = 0; pass < 2; pass++) { /* airframe values first: they re-derive the rest */
        int count = mav_param_count(env);
        for (int i = 0; i < count; i++) {
            char name[MAV_PARAM_ID_LEN + 1];
            name_of(env, i, name);
            int is_af = name[0] == 'A' && name[1] == 'F' && name[2] == '_';
            if (is_af != (pass == 0)) continue;
            uint32_t h = fnv1a(name);
            for (size_t k = 0; k < n; k++) {
                if (get32(buf + 6 + 8 * k) != h) continue;
                uint32_t bits = get32(buf + 10 + 8 * k);
                float v;
                memcpy(&v, &bits, 4);
                int r = 0;
                if (mav_param_set(env, set, i, v, &r) == MAV_PSET_OK) applied++;
                *reinit |= r;
                break;
            }
        }
        if (pass == 0 && *reinit) mav_reinit_fc(env);
    }
    return applied;
}
