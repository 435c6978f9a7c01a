/* fuzz_profile: libFuzzer target for the profile parser, compiler and validator (prof_build on
 * arbitrary bytes), the code that every ProfileUpload reaches in press-runtime. Built with clang
 * -fsanitize=fuzzer,address,undefined (tests/faults.cmake), so a crash, an out-of-bounds access,
 * a leak or undefined behaviour anywhere in the model library is a finding.
 *
 * Besides "does not crash", every input must satisfy the contract of prof_build():
 *   - it accepts (0 problems) or rejects with at least one message, and every message is a
 *     terminated, non-empty string;
 *   - an accepted table is usable: finite setpoints over the whole stroke, a positive cycle time
 *     within PROF_MAX_CYCLE_TIME_S, finite figures.
 * A violation aborts (libFuzzer reports it with the input).
 *
 * Short run in the test suite (test_fault_fuzz_profile, fixed time), long run: `make fuzz`. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "press/profile.h"

static cfg_press_t g_cfg; /* the reference press, loaded once */

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    const char *src = getenv("PRESS_SOURCE_DIR");
    char path[1024];
    snprintf(path, sizeof path, "%s/config/press-50t.ini", src != NULL ? src : PRESS_SOURCE_DIR);
    diag_t d;
    diag_init(&d);
    int bad = cfg_load(path, &g_cfg, &d);
    diag_fini(&d);
    if (bad != 0) {
        fprintf(stderr, "fuzz_profile: %s: cannot load the press config\n", path);
        abort();
    }
    return 0;
}

static void check(int ok, const char *what)
{
    if (!ok) {
        fprintf(stderr, "fuzz_profile: contract violated: %s\n", what);
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    /* The bytes as they arrive in ProfileUpload.text would be NUL-terminated; prof_build takes a
     * length and must not read past it, so the input is passed as is (ASan sees an over-read). */
    cam_table_t cam;
    prof_figures_t fig;
    diag_t d;
    diag_init(&d);
    int bad = prof_build((const char *)data, size, "fuzz.json", &g_cfg, &cam, &fig, &d);
    check(bad >= 0, "negative problem count");
    if (bad == 0) {
        check(d.n_msgs == 0, "accepted with messages");
        check(cam.cycle_time_s > 0.0 && cam.cycle_time_s <= PROF_MAX_CYCLE_TIME_S,
              "accepted cycle time out of (0, 60] s");
        for (int i = 0; i <= 16; i++) {
            cam_sample_t cs;
            cam_eval(&cam, cam.cycle_time_s * i / 16.0, &cs);
            check(isfinite(cs.theta_rad) && isfinite(cs.w_rad_s) && isfinite(cs.al_rad_s2),
                  "accepted table gives a non-finite setpoint");
        }
        check(isfinite(fig.spm) && isfinite(fig.motor_torque_peak_Nm) &&
                  isfinite(fig.motor_torque_rms_Nm) && isfinite(fig.crank_speed_max_rad_s),
              "accepted profile with non-finite figures");
        cam_fini(&cam);
    } else {
        check(d.n_msgs > 0, "rejected without a reason");
        for (int i = 0; i < d.n_msgs; i++)
            check(d.msgs[i] != NULL && d.msgs[i][0] != '\0' && strlen(d.msgs[i]) < 65536,
                  "empty or unterminated reason");
    }
    diag_fini(&d);
    return 0;
}
