/* libFuzzer target: sil_params_parse (params.h) on arbitrary bytes.
 *
 * Built by mk/flight.mk with clang -fsanitize=fuzzer,address,undefined; run a bounded number
 * of inputs by `make check` and for FUZZ_SECONDS by `make fuzz`, from the rendered scenario
 * files and tools/fuzz_params.dict. Beyond "no crash, no sanitizer report", every input must
 * keep the parser's contract (params.h):
 *   - the result is 0 or -1;
 *   - the message is NUL-terminated within err_size and one line (no CR or LF);
 *   - on success the message is empty and the table passes ctl_params_check, with
 *     |initial_deflection| < plant_max_deflection and positive plant bounds;
 *   - on failure the message is not empty and the caller's table is not written at all;
 *   - a second call gives the same result and message (no state kept between calls);
 *   - with a small err_size (from the first byte) the result is the same and the message is
 *     the first err_size - 1 bytes of the full one (truncated, still terminated). */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "params.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void fail(const char *what, const char *err)
{
    fprintf(stderr, "fuzz_params: contract broken: %s (message: \"%s\")\n", what, err != NULL ? err : "");
    abort();
}

static int one_line(const char *s, size_t cap)
{
    size_t i;
    for (i = 0u; i < cap; ++i) {
        if (s[i] == '\0') {
            return 1;
        }
        if (s[i] == '\n' || s[i] == '\r') {
            return 0;
        }
    }
    return 0; /* not terminated within cap */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static sil_params_t out, sentinel, out2;
    static char err[512], err2[512], small[80];
    const char *text = (const char *)data;
    size_t small_size;
    int rc, rc2, rc3;
    (void)memset(&sentinel, 0xA5, sizeof sentinel);
    out = sentinel;
    (void)memset(err, 'x', sizeof err);
    rc = sil_params_parse(text, size, &out, err, sizeof err);
    if (rc != 0 && rc != -1) {
        fail("result neither 0 nor -1", NULL);
    }
    if (!one_line(err, sizeof err)) {
        fail("message not terminated or not one line", NULL);
    }
    if (rc == 0) {
        const char *what = NULL;
        size_t i;
        if (err[0] != '\0') {
            fail("success with a message", err);
        }
        if (ctl_params_check(&out.ctl, &what) != CTL_OK) {
            fail("accepted table fails ctl_params_check", what);
        }
        if (!(out.plant.max_deflection > 0.0) || !(out.plant.max_rate > 0.0) || !(out.rest >= 0.0)) {
            fail("accepted plant bounds or rest out of range", NULL);
        }
        for (i = 0u; i < (size_t)FBM_NB; ++i) {
            const double x = out.initial_deflection[i];
            if (!(x < out.plant.max_deflection && x > -out.plant.max_deflection)) {
                fail("accepted initial deflection beyond the plant bound", NULL);
            }
        }
    } else {
        if (err[0] == '\0') {
            fail("failure without a message", NULL);
        }
        if (memcmp(&out, &sentinel, sizeof out) != 0) {
            fail("failure wrote the caller's table", err);
        }
    }
    out2 = sentinel;
    rc2 = sil_params_parse(text, size, &out2, err2, sizeof err2);
    if (rc2 != rc || strcmp(err, err2) != 0 || (rc == 0 && memcmp(&out, &out2, sizeof out) != 0)) {
        fail("a second call differs", err2);
    }
    small_size = size > 0u ? 1u + (size_t)data[0] % (sizeof small) : 1u;
    out2 = sentinel;
    rc3 = sil_params_parse(text, size, &out2, small, small_size);
    if (rc3 != rc || !one_line(small, small_size) || strncmp(small, err, small_size - 1u) != 0) {
        fail("a small message buffer changes the result or does not hold the message's start", small);
    }
    return 0;
}
