/* mixer/dshot_reply.h - the bidirectional-DShot answer: decode (firmware)
 * and encode (the plant's simulated ESC) of the eRPM / extended-telemetry
 * frame the ESC sends back on the signal wire.
 *
 * Layers, from the wire up (each a function below):
 *
 * 1. Line: 21 bits at 5/4 of the command bit rate, MSB first, ~30 us after
 *    the command frame. The line idles high; bit 20 is the start bit, low.
 *    `line` holds the levels, 1 = high, first bit received in bit 20. An
 *    input-capture HAL hands over edge times instead: dshot_reply_decode_edges
 *    turns them into the same 21 levels (each level lasts 1..3 bit times; a
 *    last high level runs into the idle, so its length is what remains of 21.
 *    A good frame always ends high - its GCR word has odd parity - but a
 *    frame that ends low, with the rising edge back to idle, is read too).
 * 2. GCR, 20 bits: a 1 is a level change, a 0 none (NRZI):
 *        gcr = (line ^ (line >> 1)) & 0xFFFFF
 *    and back: line = inverse Gray code of gcr (the prefix XOR from the top).
 * 3. 16 bits: four 5-bit GCR symbols, most significant nibble first, each
 *    the 4-bit nibble through this table (the other 16 symbols are invalid):
 *        nibble 0    1    2    3    4    5    6    7
 *        symbol 0x19 0x1B 0x12 0x13 0x1D 0x15 0x16 0x17
 *        nibble 8    9    A    B    C    D    E    F
 *        symbol 0x1A 0x09 0x0A 0x0B 0x1E 0x0D 0x0E 0x0F
 * 4. 16 bits = 12-bit value << 4 | checksum, the checksum inverted as in
 *    bidirectional command frames: c = ~(v ^ v >> 4 ^ v >> 8) & 0xF, so the
 *    XOR of all four nibbles of a good frame is 0xF.
 * 5. The 12-bit value, eeem mmmm mmmm:
 *        period_us = m << e    (electrical period, 9-bit mantissa m, exponent e)
 *        eRPM = 60e6 / period_us
 *    0xFFF (m = 511, e = 7) means stopped; the ESC sends it when the motor
 *    does not run. A period of 0 (m = 0) has no speed and is refused.
 *    Encoders use the canonical form (what EDT relies on): e = 0 below 512 us,
 *    else the smallest e with m < 512, i.e. m >= 256; the period is truncated
 *    to m << e as an ESC's shift does. Periods >= 65408 us encode as 0xFFF.
 * 6. Extended DShot telemetry (EDT, bird-sanctuary/extended-dshot-telemetry),
 *    only when enabled (command 13): a value with e != 0 and m bit 8 clear,
 *    "eee0 dddd dddd", is no speed but type e with 8 data bits d:
 *        e = 1 temperature, 1 degC     e = 2 voltage, 0.25 V    e = 3 current, 1 A
 *        e = 4 debug 1   e = 5 debug 2   e = 6 stress level 0..255
 *        e = 7 status (bit 7 alert, 6 warning, 5 error, 3..0 max stress) -
 *              also the version answer to command 13 and 0xFF to command 14.
 *    With EDT off the same bits are read as a (non-canonical) period.
 *
 * Every bad frame - wrong length, start bit high, edge times that are not a
 * frame, an invalid GCR symbol, a bad checksum, a zero period - returns an
 * error code, is counted in the caller's stats, and leaves *out untouched:
 * it never becomes a speed. Decoded speeds are finite and >= 0. */
#ifndef MIXER_DSHOT_REPLY_H
#define MIXER_DSHOT_REPLY_H

#include <stdint.h>

#define DSHOT_REPLY_LINE_BITS 21
#define DSHOT_REPLY_STOPPED 0xFFFu
#define DSHOT_REPLY_PERIOD_MAX_US 65408u   /* 511 << 7: periods from here on read as stopped */

typedef enum {
    DSHOT_REPLY_OK = 0,
    DSHOT_REPLY_ERR_LENGTH = -1,    /* not 21 bits, or bits set above bit 20 */
    DSHOT_REPLY_ERR_START = -2,     /* start bit (bit 20) not low */
    DSHOT_REPLY_ERR_EDGES = -3,     /* edge times do not form 21 bits of 1..3-bit levels */
    DSHOT_REPLY_ERR_GCR = -4,       /* a 5-bit symbol outside the GCR table */
    DSHOT_REPLY_ERR_CHECKSUM = -5,  /* XOR of the four nibbles is not 0xF */
    DSHOT_REPLY_ERR_PERIOD = -6     /* eRPM frame with period 0 */
} dshot_reply_err_t;

/* What a good frame carries: eRPM, or an EDT type numbered as its prefix e. */
typedef enum {
    DSHOT_REPLY_ERPM = 0,
    DSHOT_EDT_TEMPERATURE = 1,
    DSHOT_EDT_VOLTAGE = 2,
    DSHOT_EDT_CURRENT = 3,
    DSHOT_EDT_DEBUG1 = 4,
    DSHOT_EDT_DEBUG2 = 5,
    DSHOT_EDT_STRESS = 6,
    DSHOT_EDT_STATUS = 7
} dshot_reply_kind_t;

typedef struct {
    dshot_reply_kind_t kind;
    uint16_t value12;       /* the 12 payload bits as received */
    uint32_t period_us;     /* eRPM: electrical period; 0 = stopped */
    float erpm;             /* eRPM: electrical rev/min; 0 = stopped */
    uint8_t edt_data;       /* EDT: the 8 data bits */
    float edt_value;        /* EDT: degC, V or A for types 1..3, else edt_data */
} dshot_reply_t;

/* Caller-owned counters (wrap modulo 2^32). frames = ok + sum of errors. */
typedef struct {
    uint32_t frames, ok;
    uint32_t err_length, err_start, err_edges, err_gcr, err_checksum, err_period;
} dshot_reply_stats_t;

/* Layer 2 and 3 helpers (also the plant's encoder). */
uint32_t dshot_reply_gcr_of_line(uint32_t line);
uint32_t dshot_reply_line_of_gcr(uint32_t gcr20);
int dshot_reply_gcr_decode(uint32_t gcr20, uint16_t *frame16);  /* DSHOT_REPLY_OK or _ERR_GCR */
uint32_t dshot_reply_gcr_encode(uint16_t frame16);

/* Decode a line word of n_bits bits (must be 21). edt_enabled: the ESC was
 * told command 13, so EDT prefixes are telemetry, not speed. stats may be
 * NULL. Returns DSHOT_REPLY_OK with *out filled, or an error. */
int dshot_reply_decode(uint32_t line, unsigned n_bits, int edt_enabled, dshot_reply_t *out,
                       dshot_reply_stats_t *stats);

/* Decode from input-capture times: edge_ticks[0] the falling edge of the
 * start bit, then every following edge (alternately rising, falling), as a
 * free-running timer's counts; differences are taken modulo 2^16, so a
 * 16-bit timer may wrap inside the frame. bit_ticks: reply bit period
 * (dshot_timing_t.reply_bit_ticks), 4..16384. */
int dshot_reply_decode_edges(const uint16_t *edge_ticks, unsigned n_edges, uint32_t bit_ticks,
                             int edt_enabled, dshot_reply_t *out, dshot_reply_stats_t *stats);

/* Encoders for the simulated ESC. */
uint16_t dshot_reply_value_of_period(uint32_t period_us);       /* 0 -> 1 us; >= 65408 -> stopped */
uint16_t dshot_reply_value_of_erpm(float erpm);                 /* <= 0 or NaN -> stopped */
uint16_t dshot_reply_value_of_edt(dshot_reply_kind_t kind, uint8_t data); /* kind 1..7, else stopped */
uint32_t dshot_reply_line_of_value(uint16_t value12);           /* the 21-bit line word */

/* Mechanical speed of an eRPM: eRPM / (poles / 2) * 2 pi / 60. A pole count
 * that is not even and >= 2 gives 0 rather than a wrong speed. */
float dshot_rad_s_of_erpm(float erpm, int motor_poles);

#endif
