/* opt: every program's command line from one table. Each row names a long option, whether it
 * takes a value, an optional short letter, the value's name (FILE, N) and its help text; from the
 * table opt builds getopt_long's `struct option[]` and optstring, reports a bad command line in
 * words that name the option, and prints the --help text (usage line, then one aligned entry per
 * option, in the table's order). Numbers given to options are read by opt_number / opt_integer,
 * whose messages name the option, the value and the allowed range.
 *
 *     enum { O_HELP, O_CONFIG, O_DOMAIN };
 *     static const opt_t rows[] = {
 *         OPT_HELP_ROW(O_HELP),
 *         {O_CONFIG, "config", OPT_ARG, 0, "FILE", "the press (default config/press-50t.ini)"},
 *         {O_DOMAIN, "domain", OPT_ARG, 0, "N", "DDS domain (default 0)"},
 *         OPT_END_ROW};
 *     static const opt_spec_t spec = {"press-x", NULL, NULL, rows, NULL, 0};
 *     opt_parser_t p;
 *     opt_init(&p, &spec);
 *     const char *arg;
 *     for (int id; (id = opt_next(&p, argc, argv, &arg)) != OPT_END;) ...
 *
 * set-up only: not realtime-safe. No state of its own beyond the caller's opt_parser_t, but
 * getopt_long keeps its position in libc's optind/optarg, so one parse at a time per process
 * (opt_init restarts it: optind = 0). */
#ifndef PRESS_OPT_H
#define PRESS_OPT_H

#include <getopt.h>
#include <stddef.h>
#include <stdio.h>

#define OPT_FLAG no_argument       /* --quiet */
#define OPT_ARG  required_argument /* --config FILE, --config=FILE */

/* One option. The table ends with OPT_END_ROW (name NULL). */
typedef struct opt {
    int id;           /* what opt_next returns for it: the caller's enum, >= 0 */
    const char *name; /* long name without the dashes: "config" */
    int has_arg;      /* OPT_FLAG or OPT_ARG */
    int key;          /* short letter ('h' for -h), or 0 */
    const char *arg;  /* the value's name in the help ("FILE"); NULL for a flag */
    const char *help; /* what it does; '\n' starts a continuation line, indented to the column */
} opt_t;

#define OPT_END_ROW                                                                                \
    {                                                                                              \
        0, NULL, 0, 0, NULL, NULL                                                                  \
    }
#define OPT_HELP_ROW(id)                                                                           \
    {                                                                                              \
        (id), "help", OPT_FLAG, 'h', NULL, "print this help and exit"                              \
    }

/* A program's (or a sub-command's) command line. */
typedef struct opt_spec {
    const char *prog;  /* in the usage line and every message: "press-plant", "pressctl cmd" */
    const char *usage; /* the synopsis after prog (NULL: "[options]") */
    const char *intro; /* text between the usage line and the options (NULL: none) */
    const opt_t *rows;
    const char *outro; /* text after the options (exit codes, ...; NULL: none) */
    int flags;         /* OPT_WORDS, OPT_STOP_AT_WORD */
} opt_spec_t;

/* Words that are no option (FILE..., a sub-command's NAME) are returned as OPT_WORD, in their
 * place among the options; without this flag a word is an error. */
#define OPT_WORDS 1
/* The first word ends the options (opt_next returns OPT_END, opt_index() is the word's index):
 * for a program whose sub-command parses the rest (pressctl). */
#define OPT_STOP_AT_WORD 2

/* Error codes, each with a string (opt_strerror). */
#define OPT_ERR_LIST(X)                                                                            \
    X(OPT_OK, "ok")                                                                                \
    X(OPT_EUNKNOWN, "unknown option")                                                              \
    X(OPT_EAMBIGUOUS, "ambiguous option")                                                          \
    X(OPT_EMISSING, "option needs a value")                                                        \
    X(OPT_EEXTRA, "option takes no value")                                                         \
    X(OPT_EWORD, "unexpected argument")                                                            \
    X(OPT_ENUMBER, "not a number")                                                                 \
    X(OPT_ERANGE, "number out of range")                                                           \
    X(OPT_ETABLE, "bad option table")

typedef enum opt_err {
#define OPT_ERR_ENUM(name, text) name,
    OPT_ERR_LIST(OPT_ERR_ENUM)
#undef OPT_ERR_ENUM
} opt_err_t;

const char *opt_strerror(opt_err_t e);

#define OPT_MAX_ROWS 64
#define OPT_ERR_LEN  512

/* What opt_next returns besides a row's id. */
#define OPT_END   (-1) /* no more options */
#define OPT_ERROR (-2) /* a bad command line: p->e and p->err say what */
#define OPT_WORD  (-3) /* a word that is no option (with OPT_WORDS), in *arg */

/* The parser, caller-owned: the getopt_long tables built from the spec and the last error. */
typedef struct opt_parser {
    const opt_spec_t *spec;
    int n_rows;
    struct option longopts[OPT_MAX_ROWS + 1];
    char optstring[3 + 2 * OPT_MAX_ROWS + 1];
    char flag[80];         /* the option just returned as the user wrote it: "--config" or "-h" */
    int done;              /* getopt_long returned -1: what is left are words */
    opt_err_t e;           /* the last error */
    char err[OPT_ERR_LEN]; /* its message: "PROG: unknown option '--x' (see PROG --help)" */
} opt_parser_t;

/* Builds the getopt_long tables and restarts getopt_long's scan. OPT_ETABLE (message in p->err)
 * when the table is wrong: more than OPT_MAX_ROWS rows, a negative id, a name twice, a short
 * letter twice, a value without its name or a flag with one. */
opt_err_t opt_init(opt_parser_t *p, const opt_spec_t *spec);

/* The next option of argv: its row's id (the value, when it takes one, in *arg), OPT_WORD (the
 * word in *arg), OPT_END, or OPT_ERROR with p->err, e.g.
 *   "press-plant: unknown option '--bogus' (see press-plant --help)"
 *   "press-plant: --config needs a value FILE (see press-plant --help)"
 *   "press-plant: --quiet takes no value (see press-plant --help)" */
int opt_next(opt_parser_t *p, int argc, char **argv, const char **arg);

/* The index in argv of the first argument not yet parsed (after OPT_END: the first word, with
 * OPT_STOP_AT_WORD; argc when all were options). */
int opt_index(void);

/* The --help text into buf (snprintf-like: returns the length it needs, writes at most n bytes
 * including the '\0'):
 *   usage: PROG USAGE
 *   INTRO
 *
 *     -h, --help             print this help and exit
 *         --config FILE      the press (default ...)
 *                            a continuation line
 *   OUTRO */
size_t opt_help(const opt_spec_t *spec, char *buf, size_t n);
/* The same to a stream (--help: stdout; a usage error: stderr). Returns 0 or -1 (write error). */
int opt_print_help(const opt_spec_t *spec, FILE *f);

/* A value for option `opt`: a finite number in [lo, hi] and nothing else ("12", "0.5e-3"; not
 * "", "1x", "nan", "inf"), the rule of a config value. OPT_OK with *out set, else OPT_ENUMBER or
 * OPT_ERANGE with "OPT VALUE: expected a number in [lo, hi]" in err and *out unchanged (s NULL:
 * "(missing)"). */
opt_err_t opt_number(const char *opt, const char *s, double lo, double hi, double *out, char *err,
                     size_t errlen);
/* An integer in [lo, hi]: decimal ("12", also "1e6" when whole), or hex with 0x ("0x7500").
 * Errors as opt_number's: "OPT VALUE: expected an integer in [lo, hi]". */
opt_err_t opt_integer(const char *opt, const char *s, long long lo, long long hi, long long *out,
                      char *err, size_t errlen);

/* opt_number / opt_integer for the option opt_next just returned: the message, prefixed with the
 * program ("press-plant: --domain 300: expected an integer in [0, 230]"), goes to p->err. */
opt_err_t opt_arg_number(opt_parser_t *p, const char *s, double lo, double hi, double *out);
opt_err_t opt_arg_integer(opt_parser_t *p, const char *s, long long lo, long long hi,
                          long long *out);

#endif
