/* host_sim/airframe_file.h - read an airframe file from disk and parse it
 * with the one parser (model/airframe.h), with messages that name the file. */
#ifndef HOST_SIM_AIRFRAME_FILE_H
#define HOST_SIM_AIRFRAME_FILE_H

#include <stddef.h>
#include "model/airframe.h"

#define AIRFRAME_FILE_MAX (64 * 1024)

/* 0 on success; -1 with "FILE:LINE: message" (or "FILE: message") in errbuf. */
int airframe_load(const char *path, airframe_t *af, char *errbuf, size_t errlen);

/* The file's text as it is (for a target's own parser), malloc'd, *len bytes;
 * NULL when it cannot be read or is larger than AIRFRAME_FILE_MAX. */
char *airframe_file_text(const char *path, size_t *len);

#endif
