/* Shared test helpers: cmocka includes, GPU fixture (validation on, any message fails),
 * numeric comparisons with stated tolerances, finite differences, shared-data lookup, temporary
 * folders and files, running the tool binary, glTF validation. */
#ifndef T2S_TESTUTIL_H
#define T2S_TESTUTIL_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
/* cmocka needs the four headers above first */
#include <cmocka.h>

#include "core/rng.h"
#include "gpu/gpu.h"
#include "io/image.h"

/* The device every GPU test uses (created once per test binary by tu_gpu_setup). */
extern gpu_ctx *tu_gpu;
/* cmocka group fixtures: create the context with validation on / destroy it and fail when the
 * validation layer said anything. */
int tu_gpu_setup(void **state);
int tu_gpu_teardown(void **state);
/* Per-test check: no new validation messages since the last call. */
void tu_assert_no_validation_messages(void);

/* Normalised MSE: sum (a-b)^2 / max(sum b^2, tiny). The op tolerance is 1e-7 (fp32). */
double tu_nmse(const float *a, const float *ref, size_t n);
#define TU_NMSE_TOL 1e-7
/* Fail with a message naming what, showing nmse and the worst element, when nmse > tol. */
void tu_assert_nmse(const char *what, const float *got, const float *ref, size_t n, double tol);
/* Relative L2 error ||a-b|| / ||b||. */
double tu_rel_l2(const float *a, const float *ref, size_t n);

void tu_fill_uniform(float *x, size_t n, float lo, float hi, uint64_t seed);
void tu_fill_normal(float *x, size_t n, float stddev, uint64_t seed);

/* Upload host data to a fresh gpu buffer / download into a malloc'd array. */
gpu_buf tu_upload(const float *x, size_t n);
gpu_buf tu_alloc(size_t n_floats);
float *tu_download(gpu_buf b, size_t n);

/* Path of a file under ../shared/data (T2S_SHARED_DATA), or NULL (and a printed
 * "SKIP: ... (shared data absent)") when the folder or file is missing. */
const char *tu_shared_data(const char *rel, char *buf, size_t size);

/* Skips that show: every check that cannot run prints "SKIP: <why>" through tu_skip_note and is
 * counted; main returns tu_exit(cmocka_run_group_tests(...)), which turns a run with skips into
 * exit 77, ctest's SKIP_RETURN_CODE, so the binary shows as skipped, not passed. What CI must
 * have (the shared data, the glTF validator: required_in_ci) fails instead under CI=true. */
extern int tu_skipped;

/* A small random CLIP model of the ViT-B/32 architecture (width 64, 2 layers, 2 heads) in the
 * Hugging Face layout at dir/clip, with the real vocabulary and merges from the shared data;
 * its path in model. NULL (and a SKIP line) when the shared vocabulary is absent. */
const char *tu_tiny_clip(const char *dir, char *model, size_t size);
/* The same at dir/name with another image size and seed (e.g. 224 px: the paper's). */
const char *tu_clip_model(const char *dir, const char *name, int image_size, uint64_t seed, char *model, size_t size);
/* dir/small.json: the demo room's walls with its lamp and chair (the chair with a text of its own),
 * the small scene of the end-to-end tests with CLIP; its path in path. */
const char *tu_small_scene(const char *dir, char *path, size_t size);
/* A finished run's final L_hist (summary.json losses.hist_after), and its renders/overview.png. */
double tu_run_hist_after(const char *run_dir);
t2s_image tu_run_overview(const char *run_dir);
/* Mean absolute sRGB difference over RGB of columns [xa, xa + w) of a and [xb, xb + w) of b (same
 * height), and of two runs' whole overviews. */
double tu_image_mad(const t2s_image *a, uint32_t xa, const t2s_image *b, uint32_t xb, uint32_t w);
double tu_overview_mad(const char *a_dir, const char *b_dir);
void tu_skip_note(int required_in_ci, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
int tu_exit(int failed);

/* Every test binary runs its cases through tu_run_tests (not cmocka_run_group_tests, which is
 * disabled below), so one case filter works everywhere (docs/testing.md):
 *   T2S_TEST_CASE='pattern[,pattern...]'
 * Each pattern is a shell glob (fnmatch) over the case names (the names cmocka prints); one with
 * a leading '-' excludes. A case runs when it matches a plain pattern (any case, when there are
 * only exclusions) and no exclusion. Unset or empty: every case. A filter that leaves no case is
 * a failure that lists the binary's cases, never a silent pass. Returns what cmocka returns (the
 * number of failed cases); main passes it to tu_exit. tu_run_group is the same for an array
 * built at run time (test_nn_ops: one case per op descriptor). */
int tu_run_group(const char *group, const struct CMUnitTest *tests, size_t n, CMFixtureFunction setup,
                 CMFixtureFunction teardown);
/* The filter itself, with the pattern from environment variable var (test_nn_ops: T2S_TEST_OP
 * over its op descriptors): copies the cases it passes into out (room for n) and returns how
 * many; 0 (after listing the cases on stderr) when it passes none. */
size_t tu_filter_cases(const char *var, const char *group, const struct CMUnitTest *tests, size_t n,
                       struct CMUnitTest *out);
#define tu_run_tests(tests, setup, teardown) \
    tu_run_group(NULL, tests, sizeof(tests) / sizeof((tests)[0]), setup, teardown)
#undef cmocka_run_group_tests
#define cmocka_run_group_tests(...) use_tu_run_tests_so_that_T2S_TEST_CASE_filters_the_cases
/* A fresh empty temporary directory for this test. */
const char *tu_tmpdir(char *buf, size_t size);
/* Remove dir and everything below it (nftw, no shell; symlinks are removed, not followed).
 * Returns 0 when dir is gone (also when it never existed), -1 when something could not go. */
int tu_rmtree(const char *dir);
/* Write n bytes to path (created or truncated); fails the test naming the path on error. */
void tu_write_file(const char *path, const void *data, size_t n);
/* tu_write_file of a NUL-terminated string, without the NUL. */
void tu_write_text(const char *path, const char *text);
/* dir/rel parsed as JSON (fails the test when unreadable or invalid); free with cJSON_Delete. */
struct cJSON *tu_read_json(const char *dir, const char *rel);

/* The tool binary ($T2S_TOOL, set by ctest and tools/run-test.sh), or NULL after a SKIP line
 * when it is not set or not executable. */
const char *tu_tool(void);
/* Run "$T2S_TOOL args" through /bin/sh (args may quote and redirect), with env_prefix
 * ("NAME=value ...", or NULL) in front. stderr goes to a temporary file whose text, when err is
 * not NULL, is copied into err (truncated to err_size - 1); stdout is left alone. Returns the
 * exit code, 128 + the signal when the tool was killed, -1 when it could not be started. Fails
 * the test when T2S_TOOL is not set (check that first to skip). */
int tu_run_tool(const char *env_prefix, const char *args, char *err, size_t err_size);
/* tu_run_tool that also captures stdout into out (truncated to out_size - 1). */
int tu_run_tool_out(const char *env_prefix, const char *args, char *out, size_t out_size, char *err, size_t err_size);

/* Two tool runs at once (tu_run_tool's arguments, each with its own env prefix and stderr text):
 * the comparisons of one stylize under two environments (profiles, devices, forced limits) take
 * the time of one where a core is free. Fails the test naming `what` and the environment of a
 * run that exits non-zero, with its stderr; when err is not NULL, err[k] gets run k's stderr
 * (truncated to err_size - 1). */
void tu_run_tool_pair(const char *what, const char *const env[2], const char *const args[2], char *const err[2],
                      size_t err_size);

/* Check a .gltf/.glb with the Khronos glTF Validator (node tools/validate-gltf.js; the npm module
 * is found through NODE_PATH, $T2S_BUILD_DIR/node/node_modules or <repo>/build/node). Returns 1
 * when it is valid; 0 when node, the script or the module is absent (one "SKIP: ..." line per
 * test binary); fails the test with the validator's output when the file has errors. */
int tu_validate_gltf(const char *path);
/* The JSON and BIN chunks of a .glb the exporter wrote (4-byte aligned, JSON then BIN); fails
 * the test when the file cannot be read. *bin: malloc'd. */
struct cJSON *tu_read_glb(const char *path, uint8_t **bin);
/* Texture `texture` of that glb, its PNG decoded as stored (t2s_image_load_memory). */
t2s_image tu_glb_texture(const struct cJSON *root, const uint8_t *bin, int texture);

#endif
