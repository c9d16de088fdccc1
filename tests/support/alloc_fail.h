/* Allocation-failure injection for the out-of-memory tests (core/status.h's policy): a test
 * binary linked with -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=strdup,--wrap=free
 * (tests/CMakeLists.txt: every test_host_io_alloc_failures*) sends every allocation of the project's
 * code through these wrappers, including cJSON's (its hook calls malloc from core/json_alloc.c);
 * libraries' own allocations (C++ new in the adapters, libc internals) are not seen.
 *
 * ta_sweep runs an entry point with its k-th allocation failing, for every k from 1 until a run
 * needs no more (past 400 allocations, every few k), and fails the test when a failing run
 * crashes, returns an error without a message or with more than one line, still holds an
 * allocation afterwards (a leak), or absorbs the failure (returns OK) with a result different
 * from that of a run without failures. */
#ifndef T2S_TEST_ALLOC_FAIL_H
#define T2S_TEST_ALLOC_FAIL_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

/* An entry point: frees everything it made before returning; *digest identifies its result. */
typedef t2s_status (*ta_entry_fn)(uint64_t *digest);
void ta_sweep(const char *name, ta_entry_fn run);

/* The test's scratch folder (ta_dir, filled by its setup) and a path in it; the last four
 * results stay valid, so a call can take a few of them at once. */
extern char ta_dir[512];
const char *ta_path(const char *name);

#endif
