/* The profile parser, compiler and validator never crash on hostile input: random bytes,
 * every truncation of every library file, and random byte mutations of them. This program is
 * built with AddressSanitizer and UndefinedBehaviorSanitizer (tests/profile.cmake), which turn
 * any out-of-bounds access, use after free, leak, overflow or undefined shift into a failure.
 * The generator is a fixed-seed xorshift, so a failure reproduces. */
#include "press_test.h"

#include <stdlib.h>
#include <string.h>

#include "press/fileio.h"
#include "press/profile.h"

static cfg_press_t cfg;

static int setup(void **state)
{
    (void)state;
    diag_t d;
    diag_init(&d);
    int bad = cfg_load(PRESS_SOURCE_DIR "/config/press-50t.ini", &cfg, &d);
    diag_fini(&d);
    return bad ? -1 : 0;
}

static uint64_t rng = 0x9E3779B97F4A7C15ull;

static uint64_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

/* One build; the table is released when it was made. Returns the problem count. */
static int build(const char *text, size_t len)
{
    cam_table_t cam;
    prof_figures_t f;
    diag_t d;
    diag_init(&d);
    int bad = prof_build(text, len, "fuzz.json", &cfg, &cam, &f, &d);
    if (bad == 0) {
        cam_sample_t cs;
        cam_eval(&cam, 0.5 * cam.cycle_time_s, &cs);
        cam_fini(&cam);
    }
    char buf[1024];
    diag_join(&d, buf, sizeof buf);
    diag_fini(&d);
    return bad;
}

static const char *const library[] = {"soft-motion", "crank",      "pendulum",
                                      "coining",     "multi-step", "link"};

static char *read_lib(const char *name, size_t *len)
{
    char path[512], err[512], *text = NULL;
    snprintf(path, sizeof path, "%s/profiles/%s.json", PRESS_SOURCE_DIR, name);
    assert_int_equal(fio_read_file(path, PROF_MAX_FILE_BYTES, &text, len, err, sizeof err), 0);
    return text;
}

/* 3000 random buffers of 0..2 KiB, some of pure noise and some of JSON punctuation, digits and
 * the format's words, which reach deeper into the parser. None is a valid profile. */
static void test_random_bytes_never_crash(void **state)
{
    (void)state;
    static const char *const words[] = {"{",
                                        "}",
                                        "[",
                                        "]",
                                        ",",
                                        ":",
                                        "\"",
                                        "0",
                                        "1e999",
                                        "-3",
                                        "0.2",
                                        "null",
                                        "true",
                                        "\"points\"",
                                        "\"table\"",
                                        "\"t_s\"",
                                        "\"height_m\"",
                                        "\"law\"",
                                        "\"poly345\"",
                                        "\"mode\"",
                                        "\"rotary\"",
                                        "\"pendulum\"",
                                        "\"cycle_time_s\"",
                                        "\"format_version\"",
                                        "\"force\"",
                                        "\"heights_m\"",
                                        "\"forces_N\"",
                                        "\"limits\"",
                                        "\"dwell\"",
                                        " "};
    const size_t n_words = sizeof words / sizeof words[0];
    char *buf = malloc(4096);
    assert_non_null(buf);
    for (int it = 0; it < 3000; it++) {
        size_t len = (size_t)(next() % 2048);
        if (it % 2 == 0) {
            for (size_t i = 0; i < len; i++)
                buf[i] = (char)(next() & 0xff);
        } else {
            size_t n = 0;
            while (n < len) {
                const char *w = words[next() % n_words];
                size_t wl = strlen(w);
                if (n + wl > len)
                    break;
                memcpy(buf + n, w, wl);
                n += wl;
            }
            len = n;
        }
        assert_true(build(buf, len) > 0);
    }
    free(buf);
}

/* Every prefix of every library file; those that stop before the closing brace are invalid. */
static void test_truncations_of_valid_files_never_crash(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof library / sizeof library[0]; i++) {
        size_t len;
        char *text = read_lib(library[i], &len);
        const char *close = strrchr(text, '}');
        assert_non_null(close);
        size_t full = (size_t)(close - text) + 1;
        /* A copy of exactly cut bytes, so that the sanitizer sees any read past the cut. */
        for (size_t cut = 0; cut <= len; cut++) {
            char *part = malloc(cut ? cut : 1);
            assert_non_null(part);
            memcpy(part, text, cut);
            int bad = build(part, cut);
            if (cut < full)
                assert_true(bad > 0);
            else
                assert_int_equal(bad, 0);
            free(part);
        }
        free(text);
    }
}

/* Random mutations of the library files: 1-4 bytes replaced by digits, signs, punctuation or
 * noise. Some stay valid profiles with odd numbers and go through the compiler and validator. */
static void test_mutations_of_valid_files_never_crash(void **state)
{
    (void)state;
    static const char subst[] = "0123456789.-+eE,:[]{}\" \x01\xff";
    for (size_t i = 0; i < sizeof library / sizeof library[0]; i++) {
        size_t len;
        char *text = read_lib(library[i], &len);
        char *m = malloc(len);
        assert_non_null(m);
        for (int it = 0; it < 150; it++) {
            memcpy(m, text, len);
            int k = 1 + (int)(next() % 4);
            for (int j = 0; j < k; j++)
                m[next() % len] = subst[next() % (sizeof subst - 1)];
            build(m, len);
        }
        free(m);
        free(text);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_bytes_never_crash),
        cmocka_unit_test(test_truncations_of_valid_files_never_crash),
        cmocka_unit_test(test_mutations_of_valid_files_never_crash),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
