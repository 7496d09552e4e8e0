/* model/vecmath_tmpl.h - vectors, 3x3 matrices, quaternions (template, see real_begin.h).
 *
 * Quaternions are Hamilton, stored [w, x, y, z], and q_b^w maps body vectors to
 * world vectors: v^w = R(q) v^b. Arrays, not structs: v[3], m[3][3], q[4]. */

/* The four smallest (a call costs about what their body does) inline even
 * in the size-first (-Os) target image: its saturated periods -0.24 k
 * instructions, mean -0.36 k, for 200 B of flash. The others stay plain
 * static inline (the compiler's choice). */
#ifndef VM_INLINE
#define VM_INLINE static inline __attribute__((always_inline))
#endif

VM_INLINE real_t NAME(vec3_dot)(const real_t a[3], const real_t b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

VM_INLINE void NAME(vec3_cross)(const real_t a[3], const real_t b[3], real_t out[3])
{
    real_t x = a[1] * b[2] - a[2] * b[1];
    real_t y = a[2] * b[0] - a[0] * b[2];
    real_t z = a[0] * b[1] - a[1] * b[0];
    out[0] = x; out[1] = y; out[2] = z;
}

static inline real_t NAME(vec3_norm)(const real_t a[3])
{
    return R_SQRT(NAME(vec3_dot)(a, a));
}

/* [a]x, the cross-product matrix: skew(a) b = a x b */
static inline void NAME(mat3_skew)(const real_t a[3], real_t m[3][3])
{
    m[0][0] = 0;     m[0][1] = -a[2]; m[0][2] = a[1];
    m[1][0] = a[2];  m[1][1] = 0;     m[1][2] = -a[0];
    m[2][0] = -a[1]; m[2][1] = a[0];  m[2][2] = 0;
}

VM_INLINE void NAME(mat3_mul_vec)(const real_t m[3][3], const real_t v[3], real_t out[3])
{
    real_t x = m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2];
    real_t y = m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2];
    real_t z = m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2];
    out[0] = x; out[1] = y; out[2] = z;
}

/* out = m^T v */
VM_INLINE void NAME(mat3_tmul_vec)(const real_t m[3][3], const real_t v[3], real_t out[3])
{
    real_t x = m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2];
    real_t y = m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2];
    real_t z = m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2];
    out[0] = x; out[1] = y; out[2] = z;
}

/* Inverse by cofactors; returns the determinant (0: singular, out untouched). */
static inline real_t NAME(mat3_inverse)(const real_t m[3][3], real_t out[3][3])
{
    real_t c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    real_t c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    real_t c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    real_t det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    if (det == 0) return 0;
    real_t inv = RC(1.0) / det;
    out[0][0] = c00 * inv;
    out[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * inv;
    out[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * inv;
    out[1][0] = c01 * inv;
    out[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * inv;
    out[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * inv;
    out[2][0] = c02 * inv;
    out[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * inv;
    out[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * inv;
    return det;
}

/* R(q): body-to-world rotation matrix of a unit quaternion [w,x,y,z] */
static inline void NAME(quat_to_rotm)(const real_t q[4], real_t r[3][3])
{
    real_t w = q[0], x = q[1], y = q[2], z = q[3];
    r[0][0] = 1 - 2 * (y * y + z * z);
    r[0][1] = 2 * (x * y - w * z);
    r[0][2] = 2 * (x * z + w * y);
    r[1][0] = 2 * (x * y + w * z);
    r[1][1] = 1 - 2 * (x * x + z * z);
    r[1][2] = 2 * (y * z - w * x);
    r[2][0] = 2 * (x * z - w * y);
    r[2][1] = 2 * (y * z + w * x);
    r[2][2] = 1 - 2 * (x * x + y * y);
}

/* Hamilton product out = a (x) b */
static inline void NAME(quat_mul)(const real_t a[4], const real_t b[4], real_t out[4])
{
    real_t w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    real_t x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    real_t y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    real_t z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    out[0] = w; out[1] = x; out[2] = y; out[3] = z;
}

/* q' = 1/2 q (x) (0, omega^b), seed Eq. 3-4 in [w,x,y,z] order (DESIGN.md section 3) */
static inline void NAME(quat_deriv)(const real_t q[4], const real_t w_b[3], real_t dq[4])
{
    real_t a = w_b[0], b = w_b[1], c = w_b[2];
    dq[0] = RC(0.5) * (-q[1] * a - q[2] * b - q[3] * c);
    dq[1] = RC(0.5) * (q[0] * a + q[2] * c - q[3] * b);
    dq[2] = RC(0.5) * (q[0] * b + q[3] * a - q[1] * c);
    dq[3] = RC(0.5) * (q[0] * c + q[1] * b - q[2] * a);
}

static inline void NAME(quat_normalize)(real_t q[4])
{
    real_t n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    if (!(n2 > 0)) { q[0] = 1; q[1] = q[2] = q[3] = 0; return; }
    real_t inv = RC(1.0) / R_SQRT(n2);
    q[0] *= inv; q[1] *= inv; q[2] *= inv; q[3] *= inv;
}

static inline void NAME(quat_conj)(const real_t q[4], real_t out[4])
{
    out[0] = q[0]; out[1] = -q[1]; out[2] = -q[2]; out[3] = -q[3];
}

/* v_w = R(q) v_b without forming R */
static inline void NAME(quat_rotate)(const real_t q[4], const real_t v[3], real_t out[3])
{
    /* t = 2 (u x v); out = v + w t + u x t, with u = (x, y, z) */
    real_t u[3] = {q[1], q[2], q[3]}, t[3], ut[3];
    NAME(vec3_cross)(u, v, t);
    t[0] *= 2; t[1] *= 2; t[2] *= 2;
    NAME(vec3_cross)(u, t, ut);
    out[0] = v[0] + q[0] * t[0] + ut[0];
    out[1] = v[1] + q[0] * t[1] + ut[1];
    out[2] = v[2] + q[0] * t[2] + ut[2];
}

/* v_b = R(q)^T v_w */
static inline void NAME(quat_rotate_inv)(const real_t q[4], const real_t v[3], real_t out[3])
{
    real_t qc[4];
    NAME(quat_conj)(q, qc);
    NAME(quat_rotate)(qc, v, out);
}

/* Unit quaternion of a rotation by |rv| radians about rv (rotation vector). */
static inline void NAME(quat_from_rotvec)(const real_t rv[3], real_t q[4])
{
    real_t angle = NAME(vec3_norm)(rv);
    if (angle < RC(1e-12)) {
        q[0] = 1; q[1] = RC(0.5) * rv[0]; q[2] = RC(0.5) * rv[1]; q[3] = RC(0.5) * rv[2];
        NAME(quat_normalize)(q);
        return;
    }
    real_t s = R_SIN(RC(0.5) * angle) / angle;
    q[0] = R_COS(RC(0.5) * angle);
    q[1] = s * rv[0]; q[2] = s * rv[1]; q[3] = s * rv[2];
}

/* ZYX (yaw-pitch-roll) Euler angles of q_b^w, for display: out = roll, pitch, yaw (rad) */
static inline void NAME(quat_to_euler_zyx)(const real_t q[4], real_t out[3])
{
    real_t w = q[0], x = q[1], y = q[2], z = q[3];
    real_t sp = 2 * (w * y - z * x);
    if (sp > 1) sp = 1;
    if (sp < -1) sp = -1;
    out[0] = R_ATAN2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
    out[1] = R_ASIN(sp);
    out[2] = R_ATAN2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
}

/* Rodrigues: rotate v about the unit axis n by angle (seed Eq. 10-11) */
static inline void NAME(vec3_rotate_axis_angle)(const real_t v[3], const real_t n[3], real_t angle,
                                                real_t out[3])
{
    real_t c = R_COS(angle), s = R_SIN(angle), nxv[3];
    NAME(vec3_cross)(n, v, nxv);
    real_t k = NAME(vec3_dot)(n, v) * (1 - c);
    out[0] = v[0] * c + nxv[0] * s + n[0] * k;
    out[1] = v[1] * c + nxv[1] * s + n[1] * k;
    out[2] = v[2] * c + nxv[2] * s + n[2] * k;
}
