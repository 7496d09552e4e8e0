/* firmware/settings.h - the board's settings, kept with its airframe.
 *
 * The parameter store's blob (firmware/link_service.h) is a header, the
 * airframe file's text, then settings_len bytes of settings: this is their
 * layout. Today one field, little-endian:
 *   u16 loop_rate_hz   1000, 2000, 4000 or 8000
 * An area shorter than a field, or a value out of range, gives that field's
 * default (an upload writes no settings: 1 kHz). Portable, no heap. */
#ifndef FIRMWARE_SETTINGS_H
#define FIRMWARE_SETTINGS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define SETTINGS_RATE_DEFAULT_HZ 1000u
#define SETTINGS_AREA_BYTES 2u          /* what settings_put writes */

/* 1, 2, 4 or 8 kHz: the rates the loop runs at. */
bool settings_rate_ok(uint32_t hz);
/* The loop rate an area of len bytes holds (the default when it holds none). */
uint16_t settings_loop_rate(const uint8_t *area, size_t len);
/* Write the settings for loop_rate_hz: SETTINGS_AREA_BYTES, or 0 (bad rate, cap too small). */
size_t settings_put(uint8_t *area, size_t cap, uint32_t loop_rate_hz);

#endif
