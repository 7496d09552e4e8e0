/* tests/lib/load_airframe.h - load an airframe file for a test, or stop the
 * test program with the parser's message (a broken fixture is not a result). */
#ifndef TESTS_LOAD_AIRFRAME_H
#define TESTS_LOAD_AIRFRAME_H
#include "model/airframe.h"
airframe_t test_load_airframe(const char *path);
/* firmware/airframes/NAME.af (tests run from the repository root) */
airframe_t test_load_shipped(const char *name);
#endif
