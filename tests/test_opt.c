/* opt: the table gives getopt_long's parse and the --help text; every bad command line (unknown
 * option, missing value, bad number, number out of range, stray word) gives one message that
 * names the option and points to --help. */
#include "press_test.h"

#include <string.h>

#include "press/opt.h"

enum { O_HELP, O_CONFIG, O_DOMAIN, O_QUIET, O_DELAY_PCT, O_DELAY_CYCLES, O_PLANT_ARG };

static const opt_t rows[] = {
    OPT_HELP_ROW(O_HELP),
    {O_CONFIG, "config", OPT_ARG, 'c', "FILE", "the press (default config/press-50t.ini)"},
    {O_DOMAIN, "domain", OPT_ARG, 0, "N", "DDS domain"},
    {O_QUIET, "quiet", OPT_FLAG, 0, NULL, "fewer log lines"},
    {O_DELAY_PCT, "delay-pct", OPT_ARG, 0, "P", "answers held back (percent)"},
    {O_DELAY_CYCLES, "delay-cycles", OPT_ARG, 0, "N", "by N cycles"},
    {O_PLANT_ARG, "plant-arg", OPT_ARG, 0, "ARG", "pass ARG on to the plant\n(repeatable)"},
    OPT_END_ROW};

static const opt_spec_t spec = {"press-x", NULL, NULL, rows, NULL, 0};
static const opt_spec_t spec_words = {"press-x", "[options] FILE...", NULL, rows, NULL, OPT_WORDS};

/* Parses argv (NULL-terminated) and returns the ids (and OPT_WORD, OPT_ERROR) in ids, the values
 * in args; stops after the first error. Returns the count. */
static int parse(const opt_spec_t *s, opt_parser_t *p, char **argv, int *ids, const char **args)
{
    int argc = 0;
    while (argv[argc] != NULL)
        argc++;
    assert_int_equal(opt_init(p, s), OPT_OK);
    int n = 0, id;
    const char *arg;
    while ((id = opt_next(p, argc, argv, &arg)) != OPT_END) {
        ids[n] = id;
        args[n++] = arg;
        if (id == OPT_ERROR)
            break;
    }
    return n;
}

static void test_opt_parses_long_short_and_joined_values_in_order(void **state)
{
    (void)state;
    char *argv[] = {"press-x", "--config",       "a.ini",      "-c",
                    "b.ini",   "--domain=7",     "--quiet",    "--plant-arg",
                    "--ideal", "--plant-arg",    "--drop-pct", "--plant-arg",
                    "5",       "--delay-cycles", "-3",         NULL};
    opt_parser_t p;
    int ids[32];
    const char *args[32];
    int n = parse(&spec, &p, argv, ids, args);
    assert_int_equal(n, 8);
    int want[] = {O_CONFIG,    O_CONFIG,    O_DOMAIN,    O_QUIET,
                  O_PLANT_ARG, O_PLANT_ARG, O_PLANT_ARG, O_DELAY_CYCLES};
    const char *want_arg[] = {"a.ini", "b.ini", "7", NULL, "--ideal", "--drop-pct", "5", "-3"};
    for (int i = 0; i < n; i++) {
        assert_int_equal(ids[i], want[i]);
        if (want_arg[i] == NULL)
            assert_null(args[i]);
        else
            assert_string_equal(args[i], want_arg[i]);
    }
    /* argv is not permuted: a parent may hand it on unchanged. */
    assert_string_equal(argv[7], "--plant-arg");
    assert_string_equal(argv[8], "--ideal");
}

static void test_opt_words_keep_their_place_among_the_options(void **state)
{
    (void)state;
    char *argv[] = {"press-x", "one.json", "--quiet", "two.json", "--", "--three", NULL};
    opt_parser_t p;
    int ids[8];
    const char *args[8];
    int n = parse(&spec_words, &p, argv, ids, args);
    assert_int_equal(n, 4);
    assert_int_equal(ids[0], OPT_WORD);
    assert_string_equal(args[0], "one.json");
    assert_int_equal(ids[1], O_QUIET);
    assert_int_equal(ids[2], OPT_WORD);
    assert_string_equal(args[2], "two.json");
    assert_int_equal(ids[3], OPT_WORD); /* after "--" every argument is a word */
    assert_string_equal(args[3], "--three");

    /* Without OPT_WORDS a word is an error that names it. */
    char *argv2[] = {"press-x", "--quiet", "extra", NULL};
    n = parse(&spec, &p, argv2, ids, args);
    assert_int_equal(ids[n - 1], OPT_ERROR);
    assert_int_equal(p.e, OPT_EWORD);
    assert_string_equal(p.err, "press-x: unexpected argument 'extra' (see press-x --help)");
}

static void test_opt_stop_at_word_leaves_the_rest_to_a_sub_command(void **state)
{
    (void)state;
    static const opt_spec_t stop = {"pressctl", NULL, NULL, rows, NULL, OPT_STOP_AT_WORD};
    char *argv[] = {"pressctl", "--quiet", "cmd", "start", "--domain", "7", NULL};
    opt_parser_t p;
    int ids[8];
    const char *args[8];
    int n = parse(&stop, &p, argv, ids, args);
    assert_int_equal(n, 1);
    assert_int_equal(ids[0], O_QUIET);
    assert_int_equal(opt_index(), 2);
    /* The sub-command parses its own argv (argv[0] its name) with a parser of its own. */
    n = parse(&spec_words, &p, argv + 2, ids, args);
    assert_int_equal(n, 2);
    assert_int_equal(ids[0], OPT_WORD);
    assert_string_equal(args[0], "start");
    assert_int_equal(ids[1], O_DOMAIN);
    assert_string_equal(args[1], "7");
}

/* Each bad option: the last id is OPT_ERROR with the code and the whole message. */
static void test_opt_bad_options_name_the_option_and_point_to_help(void **state)
{
    (void)state;
    static const struct {
        char *argv[4];
        opt_err_t e;
        const char *msg;
    } cases[] = {
        {{"press-x", "--bogus", NULL},
         OPT_EUNKNOWN,
         "press-x: unknown option '--bogus' (see press-x --help)"},
        {{"press-x", "--bogus=3", NULL},
         OPT_EUNKNOWN,
         "press-x: unknown option '--bogus' (see press-x --help)"},
        {{"press-x", "-z", NULL},
         OPT_EUNKNOWN,
         "press-x: unknown option '-z' (see press-x --help)"},
        {{"press-x", "--config", NULL},
         OPT_EMISSING,
         "press-x: --config needs a value FILE (see press-x --help)"},
        {{"press-x", "-c", NULL},
         OPT_EMISSING,
         "press-x: -c needs a value FILE (see press-x --help)"},
        {{"press-x", "--quiet=1", NULL},
         OPT_EEXTRA,
         "press-x: --quiet takes no value (see press-x --help)"},
        {{"press-x", "--delay", "3", NULL},
         OPT_EAMBIGUOUS,
         "press-x: ambiguous option '--delay': --delay-pct, --delay-cycles (see press-x --help)"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        opt_parser_t p;
        int ids[8];
        const char *args[8];
        int n = parse(&spec, &p, (char **)cases[i].argv, ids, args);
        assert_int_equal(ids[n - 1], OPT_ERROR);
        assert_int_equal(p.e, cases[i].e);
        assert_string_equal(p.err, cases[i].msg);
    }
}

static void test_opt_help_lists_every_option_aligned_from_the_table(void **state)
{
    (void)state;
    static const opt_spec_t s = {
        "press-x", "[options] FILE", "Runs the press.", rows, "exit codes: 0 ok, 2 usage", 0};
    char buf[2048];
    size_t need = opt_help(&s, buf, sizeof buf);
    assert_int_equal(need, strlen(buf));
    const char *want = "usage: press-x [options] FILE\n"
                       "Runs the press.\n"
                       "\n"
                       "  -h, --help            print this help and exit\n"
                       "  -c, --config FILE     the press (default config/press-50t.ini)\n"
                       "      --domain N        DDS domain\n"
                       "      --quiet           fewer log lines\n"
                       "      --delay-pct P     answers held back (percent)\n"
                       "      --delay-cycles N  by N cycles\n"
                       "      --plant-arg ARG   pass ARG on to the plant\n"
                       "                        (repeatable)\n"
                       "\n"
                       "exit codes: 0 ok, 2 usage\n";
    assert_string_equal(buf, want);
    /* Truncated like snprintf: the length it needs, a terminated prefix. */
    char small[16];
    assert_int_equal(opt_help(&s, small, sizeof small), need);
    assert_int_equal(strlen(small), sizeof small - 1);
    assert_memory_equal(small, want, sizeof small - 1);
}

static void test_opt_table_errors_are_refused(void **state)
{
    (void)state;
    static const opt_t twice[] = {
        {0, "config", OPT_ARG, 0, "FILE", "a"}, {1, "config", OPT_FLAG, 0, NULL, "b"}, OPT_END_ROW};
    static const opt_t no_name[] = {{0, "config", OPT_ARG, 0, NULL, "a"}, OPT_END_ROW};
    static const opt_t same_key[] = {
        {0, "config", OPT_ARG, 'c', "FILE", "a"}, {1, "cpu", OPT_ARG, 'c', "N", "b"}, OPT_END_ROW};
    const opt_t *bad[] = {twice, no_name, same_key};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        opt_spec_t s = {"press-x", NULL, NULL, bad[i], NULL, 0};
        opt_parser_t p;
        assert_int_equal(opt_init(&p, &s), OPT_ETABLE);
        assert_true(strncmp(p.err, "press-x: ", 9) == 0);
        const char *arg;
        char *argv[] = {"press-x", NULL};
        assert_int_equal(opt_next(&p, 1, argv, &arg), OPT_ERROR);
    }
}

static void test_opt_numbers_name_the_option_the_value_and_the_range(void **state)
{
    (void)state;
    char err[128];
    double x = -1.0;
    assert_int_equal(opt_number("--drop-pct", "2.5", 0, 100, &x, err, sizeof err), OPT_OK);
    assert_true(x == 2.5);
    assert_int_equal(opt_number("--drop-pct", "150", 0, 100, &x, err, sizeof err), OPT_ERANGE);
    assert_string_equal(err, "--drop-pct 150: expected a number in [0, 100]");
    assert_int_equal(opt_number("--drop-pct", "lots", 0, 100, &x, err, sizeof err), OPT_ENUMBER);
    assert_string_equal(err, "--drop-pct lots: expected a number in [0, 100]");
    assert_true(x == 2.5); /* unchanged */
    static const char *const not_numbers[] = {"", "1x", "nan", "inf", "1e999"};
    for (size_t i = 0; i < sizeof not_numbers / sizeof not_numbers[0]; i++)
        assert_int_equal(opt_number("--seed", not_numbers[i], 0, 1e15, &x, err, sizeof err),
                         OPT_ENUMBER);

    long long n = -1;
    static const struct {
        const char *s;
        long long v;
    } good[] = {{"7", 7}, {"-3", -3}, {"1e6", 1000000}, {"0x7500", 0x7500}, {"230", 230}};
    for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
        assert_int_equal(opt_integer("--x", good[i].s, -10, 1000000, &n, err, sizeof err), OPT_OK);
        assert_true(n == good[i].v);
    }
    assert_int_equal(opt_integer("--domain", "2.5", 0, 230, &n, err, sizeof err), OPT_ENUMBER);
    assert_string_equal(err, "--domain 2.5: expected an integer in [0, 230]");
    assert_int_equal(opt_integer("--domain", "231", 0, 230, &n, err, sizeof err), OPT_ERANGE);
    assert_string_equal(err, "--domain 231: expected an integer in [0, 230]");
    assert_int_equal(opt_integer("--domain", "0x", 0, 230, &n, err, sizeof err), OPT_ENUMBER);
    assert_int_equal(opt_integer("--domain", NULL, 0, 230, &n, err, sizeof err), OPT_ENUMBER);
    assert_string_equal(err, "--domain (missing): expected an integer in [0, 230]");
    assert_true(n == 230); /* unchanged */

    /* The option as written: "-c" for the short letter, also with its value apart. */
    {
        char *av[] = {"press-x", "-c", "a.ini", "--config", "b.ini", NULL};
        opt_parser_t q;
        const char *a;
        assert_int_equal(opt_init(&q, &spec), OPT_OK);
        assert_int_equal(opt_next(&q, 5, av, &a), O_CONFIG);
        assert_string_equal(q.flag, "-c");
        assert_int_equal(opt_next(&q, 5, av, &a), O_CONFIG);
        assert_string_equal(q.flag, "--config");
    }

    /* For the option just parsed: the message names the program and the option as written. */
    char *argv[] = {"press-x", "--dom", "300", NULL};
    opt_parser_t p;
    assert_int_equal(opt_init(&p, &spec), OPT_OK);
    const char *arg;
    assert_int_equal(opt_next(&p, 3, argv, &arg), O_DOMAIN);
    assert_int_equal(opt_arg_integer(&p, arg, 0, 230, &n), OPT_ERANGE);
    assert_string_equal(p.err, "press-x: --domain 300: expected an integer in [0, 230]");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_opt_parses_long_short_and_joined_values_in_order),
        cmocka_unit_test(test_opt_words_keep_their_place_among_the_options),
        cmocka_unit_test(test_opt_stop_at_word_leaves_the_rest_to_a_sub_command),
        cmocka_unit_test(test_opt_bad_options_name_the_option_and_point_to_help),
        cmocka_unit_test(test_opt_help_lists_every_option_aligned_from_the_table),
        cmocka_unit_test(test_opt_table_errors_are_refused),
        cmocka_unit_test(test_opt_numbers_name_the_option_the_value_and_the_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
