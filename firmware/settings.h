/* firmware/settings.h - what the parameter store holds: the board's airframe and settings.
 *
 * One blob (hal_param_save/hal_param_load):
 *   u32 magic "ARS1", u16 loop_rate_hz (1000, 2000, 4000 or 8000), u16 0,
 *   u32 text_len, then the airframe file's text (text_len bytes, as the file has it).
 * All little-endian. A blob without the magic is taken as bare airframe text
 * at the default rate (an upload that stores only the file). The text is
 * parsed at boot by the one parser (model/airframe.c); a blob that does not
 * parse leaves the board on the image's built-in airframe. Portable, no heap. */
#ifndef FIRMWARE_SETTINGS_H
#define FIRMWARE_SETTINGS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define SETTINGS_MAGIC 0x31535241u      /* "ARS1" */
#define SETTINGS_HEADER_BYTES 12u
#define SETTINGS_RATE_DEFAULT_HZ 1000u

typedef struct {
    uint16_t loop_rate_hz;
    const char *text;                   /* points into the blob */
    size_t text_len;
} settings_t;

/* 1, 2, 4 or 8 kHz: the rates the loop runs at. */
bool settings_rate_ok(uint32_t hz);
/* Read a stored blob: 0, or -1 if it is empty or its header is inconsistent. */
int settings_parse(const uint8_t *blob, size_t len, settings_t *s);
/* Write the blob for s into buf: its length, or -1 (bad rate, no room). buf may
 * hold the text already at buf + SETTINGS_HEADER_BYTES (s->text == that: no copy). */
int settings_pack(uint8_t *buf, size_t cap, const settings_t *s);

#endif
