/* host_sim/benchfit_read.h - read motor bench logs into one table for
 * `anyrotor benchfit` (issue 6): every quantity in SI, NaN where a cell is empty.
 *
 * Formats (sniffed from the content, not the file name):
 *  - the anyrotor bench log: CSV whose first line is "# anyrotor bench log v1",
 *    "# key value" lines (poles, vcc, ...), then a header such as
 *    t_s,state,duty,vbat_v,current_a,erpm1[,erpm2..],thrust_n,torque_nm;
 *  - the firmware's binary link records (firmware/bench_mode.h), a raw capture
 *    of the serial stream: resynchronised on sync byte + CRC, eRPM -> speed with
 *    --poles;
 *  - RCbenchmark / Tyto Robotics exports: "Time (s)", "ESC signal (µs)",
 *    "Thrust (gf|kgf|N)", "Torque (N·m)", "Voltage (V)", "Current (A)",
 *    "Motor Optical Speed (RPM)", "Motor Electrical Speed (RPM)" (needs --poles);
 *  - the Crazyflie thrust-stand sweep: weight[g] (all motors), pwm 0..65535,
 *    vbat[V], rpm1..rpm4, v[V], i[A], p[W];
 *  - any CSV with named columns: time/t, duty/throttle (0..1, or %), pulse/pwm
 *    (us), rpm/speed/phi/omega (rpm, rad/s, Hz), erpm, thrust, torque,
 *    voltage/vbat, current; the unit from "name (unit)", "name[unit]" or a
 *    snake suffix (t_s, thrust_n); without a unit: SI (rpm for rpm columns).
 *    Per-motor speeds as rpm1..rpmN (thrust, torque and current are then the
 *    totals of those motors).
 * Text handling: UTF-8 BOM, CRLF, quoted cells, separators , ; or tab (decimal
 * commas with ; or tab), extra columns ignored, empty cells allowed, rows at
 * uneven times (non-decreasing). Anything else is refused with "FILE:LINE: why". */
#ifndef HOST_SIM_BENCHFIT_READ_H
#define HOST_SIM_BENCHFIT_READ_H

#include <stddef.h>
#include "model/config.h"

#define BF_MAX_MOTORS AR_MAX_ROTORS
#define BF_FILE_MAX (512L * 1024 * 1024)

typedef struct {
    double t_s;                        /* NaN when the log has no time */
    double duty;                       /* alpha in [0, 1] applied to every measured motor */
    double vcc_v;                      /* supply (battery) voltage */
    double current_a;                  /* supply current of all measured motors */
    double thrust_n;                   /* total thrust of the measured motors */
    double torque_nm;                  /* reaction torque (sign as logged) */
    double phi_rad_s[BF_MAX_MOTORS];   /* rotor speeds */
    long line;                         /* source line, or record number for binary logs */
} bf_sample_t;

typedef struct {
    char source[256];                  /* file name used in messages */
    char layout[48];                   /* which format was recognised */
    int n_motors;                      /* speed columns */
    int has_time, has_duty, has_vcc, has_current, has_thrust, has_torque;
    int poles;                         /* used for electrical speeds (0 none) */
    char columns[512];                 /* "quantity<-header" list of the columns used */
    char notes[512];                   /* what the reader decided (ignored columns, sign flips) */
    bf_sample_t *s;
    size_t n, cap;
} bf_data_t;

typedef struct {
    int poles;                         /* magnet poles for electrical rpm; 0 = from the log or none */
    double pwm_min_us, pwm_max_us;     /* pulse width at duty 0 and 1 (default 1000, 2000) */
    double pwm_full;                   /* raw pwm count at duty 1 (0 = unknown; Crazyflie 65535) */
    double vcc_v;                      /* supply voltage when the log has none (0 = none) */
    const char *columns;               /* overrides "quantity=Header,...": time duty pulse pwm
                                          rpm erpm rads thrust torque voltage current */
} bf_read_opts_t;

typedef struct {
    char msg[512];                     /* "FILE:LINE: why" */
} bf_err_t;

void bf_read_opts_default(bf_read_opts_t *o);
void bf_data_init(bf_data_t *d);
void bf_data_free(bf_data_t *d);

/* Parse a log held in memory (text or binary). 0, or -1 with err set and d empty. */
int bf_read_buffer(const char *buf, size_t len, const char *name, const bf_read_opts_t *o,
                   bf_data_t *d, bf_err_t *err);

/* Read a file and parse it. */
int bf_read_file(const char *path, const bf_read_opts_t *o, bf_data_t *d, bf_err_t *err);

/* Parse a CSV text alone (bf_read_buffer picks this or the records). */
int bf_read_csv(const char *buf, size_t len, const char *name, const bf_read_opts_t *o, bf_data_t *d,
                bf_err_t *err);

/* Parse a binary stream of bench records (firmware/bench_mode.h) alone. */
int bf_read_records(const unsigned char *buf, size_t len, const char *name,
                    const bf_read_opts_t *o, bf_data_t *d, bf_err_t *err);

#endif
