/* host_sim/sitl.h - lockstep software-in-the-loop: the firmware's loop body
 * (firmware/loop.h: IMU filters, command selection, fc_step) against the
 * double-precision plant, one control period at a time.
 *
 * Each period (dt, 1 ms by default): the sensors sample the plant at the
 * period's start (into s->in; rotor speeds become eRPM as bidirectional
 * DShot reports them), the scenario's command in s->in.cmd is delivered as the
 * anyrotor link's (CMD_SRC_LINK), and loop_step turns them into duties (the
 * radio of the rc-* scenarios and a ground station reach the loop body as
 * bytes: host_sim/rc_sim.c and mav_sitl.c attach their decoders to s->loop
 * and feed them before the step), and the plant integrates the period in `substeps`
 * RK4 steps under those duties (held: the ESC's zero-order hold). A floor at
 * z = 0 (optional) holds the vehicle when it sits or lands: the plant itself
 * has no ground (DESIGN.md section 5), so the runner clamps the state after
 * each substep: height 0, no downward velocity, no rates, level, heading kept.
 * Nothing here is random except the sensors' seeded generator, so a seed
 * fixes the run bit for bit. */
#ifndef HOST_SIM_SITL_H
#define HOST_SIM_SITL_H

#include <stdint.h>
#include "firmware/fc.h"
#include "firmware/loop.h"
#include "host_sim/plant.h"
#include "host_sim/rc_sim.h"
#include "host_sim/sensors.h"

typedef struct {
    double dt_s;                /* control period */
    int substeps;               /* plant RK4 steps per period */
    plant_extras_t extras;
    sensors_cfg_t sensors;
    uint64_t seed;
    int ground;                 /* floor at z = 0 */
    rc_sim_cfg_t rc;            /* the radio of the rc-* scenarios (host_sim/rc_sim.h) */
    loop_cfg_t loop;            /* the loop body's settings (loop_cfg_default); the
                                 * simulated IMU is mounted as loop.rotation says */
} sitl_cfg_t;

typedef struct sitl {
    sitl_cfg_t cfg;
    airframe_t af;
    plant_t plant;
    sensors_t sens;
    loop_t loop;                /* the loop body; loop.fc the flight stack */
    fc_input_t in;              /* the sensors' raw samples and the scenario's command */
    fc_output_t out;
    long step;
    double t_s;
    int on_ground;
    /* PIL seam: when set, sitl_step runs loop_prepare, calls this with its
     * fc_step input (s->loop.in) instead of fc_step (host_sim/cmd_pil.c: fc_step
     * runs on the target, over the link; the filters and selection here), then
     * loop_finish */
    void (*fc_step_fn)(void *ctx, const fc_input_t *in, fc_output_t *out);
    void *fc_step_ctx;
    /* I/O seam: when set, sitl_step calls it first in every period (host_sim/
     * mav_sitl.c: a ground station's link and the wall-clock pacing); it may
     * set stop to end the scenario after this period */
    void (*io_fn)(void *ctx, struct sitl *s);
    void *io_ctx;
    int stop;
} sitl_t;

/* Defaults: 1 ms control, 1 plant step per period, all plant extras, noisy
 * sensors, seed 1, floor on. */
void sitl_cfg_default(sitl_cfg_t *c);

/* Set up at rest on the floor at the origin. Returns 0, or -1 if the plant
 * refuses the airframe. fc_init's verdict is in s->loop.fc.ok (a bad airframe still
 * runs, disarmed). */
int sitl_init(sitl_t *s, const airframe_t *af, const sitl_cfg_t *cfg);

/* The period's samples as the board's HAL gives them (from s->in, which
 * sensors_sample filled): what sitl_step hands loop_step; HITL sends the same. */
void sitl_loop_sample(const sitl_t *s, loop_sample_t *smp);

/* One control period. */
void sitl_step(sitl_t *s);

#endif
