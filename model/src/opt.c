/* opt: getopt_long from one table, the --help text from the same table, and the numbers given to
 * options (opt.h). */
#include "press/opt.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "press/cfg.h"

/* getopt_long's return value for a row without a short letter: past every char. */
#define OPT_LONG_BASE 256
/* The help text's column: where the help of every option starts (unless its flag is longer). */
#define OPT_HELP_COL_MAX 28

const char *opt_strerror(opt_err_t e)
{
    switch (e) {
#define OPT_ERR_CASE(name, text)                                                                   \
    case name:                                                                                     \
        return text;
        OPT_ERR_LIST(OPT_ERR_CASE)
#undef OPT_ERR_CASE
    }
    return "unknown error";
}

static opt_err_t fail(opt_parser_t *p, opt_err_t e, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static opt_err_t fail(opt_parser_t *p, opt_err_t e, const char *fmt, ...)
{
    int k = snprintf(p->err, sizeof p->err, "%s: ", p->spec->prog);
    va_list ap;
    va_start(ap, fmt);
    if (k > 0 && (size_t)k < sizeof p->err)
        vsnprintf(p->err + k, sizeof p->err - (size_t)k, fmt, ap);
    va_end(ap);
    p->e = e;
    return e;
}

opt_err_t opt_init(opt_parser_t *p, const opt_spec_t *spec)
{
    memset(p, 0, sizeof *p);
    p->spec = spec;
    const opt_t *r = spec->rows;
    char *s = p->optstring;
    *s++ = (spec->flags & OPT_STOP_AT_WORD) ? '+' : '-'; /* never permute argv */
    *s++ = ':';                                          /* a missing value returns ':' */
    int n = 0;
    for (; r[n].name != NULL; n++) {
        if (n >= OPT_MAX_ROWS)
            return fail(p, OPT_ETABLE, "more than %d options", OPT_MAX_ROWS);
        const opt_t *o = &r[n];
        if (o->id < 0)
            return fail(p, OPT_ETABLE, "--%s: id %d is negative", o->name, o->id);
        if ((o->has_arg != OPT_FLAG && o->has_arg != OPT_ARG) ||
            (o->has_arg == OPT_ARG) != (o->arg != NULL))
            return fail(p, OPT_ETABLE, "--%s: a value needs its name, a flag has none", o->name);
        for (int j = 0; j < n; j++) {
            if (strcmp(r[j].name, o->name) == 0)
                return fail(p, OPT_ETABLE, "--%s is in the table twice", o->name);
            if (o->key != 0 && r[j].key == o->key)
                return fail(p, OPT_ETABLE, "-%c is in the table twice", o->key);
        }
        if (o->key != 0) {
            if (o->key == ':' || o->key == '?' || o->key == '-' || o->key <= ' ' || o->key > '~')
                return fail(p, OPT_ETABLE, "--%s: short letter %d not usable", o->name, o->key);
            *s++ = (char)o->key;
            if (o->has_arg == OPT_ARG)
                *s++ = ':';
        }
        p->longopts[n].name = o->name;
        p->longopts[n].has_arg = o->has_arg;
        p->longopts[n].flag = NULL;
        p->longopts[n].val = o->key != 0 ? o->key : OPT_LONG_BASE + n;
    }
    *s = '\0';
    p->n_rows = n;
    p->e = OPT_OK;
    optind = 0; /* glibc: start a new scan (and read the optstring's '+'/'-' again) */
    opterr = 0; /* the messages are ours */
    return OPT_OK;
}

/* The row getopt_long's value (or optopt) stands for; -1 when none. */
static int row_of(const opt_parser_t *p, int val)
{
    if (val >= OPT_LONG_BASE && val < OPT_LONG_BASE + p->n_rows)
        return val - OPT_LONG_BASE;
    for (int i = 0; i < p->n_rows; i++)
        if (val != 0 && p->spec->rows[i].key == val)
            return i;
    return -1;
}

/* An option the table does not have: unknown, or a prefix of several long names. */
static int unknown(opt_parser_t *p, const char *word)
{
    char name[64];
    snprintf(name, sizeof name, "%s", word);
    char *eq = strchr(name, '=');
    if (eq != NULL)
        *eq = '\0';
    const char *prog = p->spec->prog;
    if (strncmp(name, "--", 2) == 0 && name[2] != '\0') {
        char list[256] = "";
        int matches = 0;
        size_t len = strlen(name + 2);
        for (int i = 0; i < p->n_rows; i++)
            if (strncmp(p->spec->rows[i].name, name + 2, len) == 0) {
                size_t k = strlen(list);
                snprintf(list + k, sizeof list - k, "%s--%s", matches ? ", " : "",
                         p->spec->rows[i].name);
                matches++;
            }
        if (matches > 1) {
            fail(p, OPT_EAMBIGUOUS, "ambiguous option '%s': %s (see %s --help)", name, list, prog);
            return OPT_ERROR;
        }
    }
    fail(p, OPT_EUNKNOWN, "unknown option '%s' (see %s --help)", name, prog);
    return OPT_ERROR;
}

/* The option as the user wrote it: "-h", or "--" and the row's name. */
static void set_flag(opt_parser_t *p, int row, char **argv)
{
    const opt_t *o = &p->spec->rows[row];
    /* The word that held it: the last one parsed, or the one before for "-c VALUE". */
    const char *w = optind > 0 ? argv[optind - 1] : NULL;
    const char *w2 = optind > 1 ? argv[optind - 2] : NULL;
    int is_short = o->key != 0 && w != NULL && w[0] == '-' && w[1] == o->key;
    if (o->key != 0 && o->has_arg == OPT_ARG && w2 != NULL && w2[0] == '-' && w2[1] == o->key &&
        w2[2] == '\0')
        is_short = 1;
    if (is_short)
        snprintf(p->flag, sizeof p->flag, "-%c", o->key);
    else
        snprintf(p->flag, sizeof p->flag, "--%s", o->name);
}

int opt_next(opt_parser_t *p, int argc, char **argv, const char **arg)
{
    *arg = NULL;
    p->flag[0] = '\0';
    if (p->spec == NULL || p->e == OPT_ETABLE)
        return OPT_ERROR;
    const char *prog = p->spec->prog;
    int before = optind > 0 ? optind : 1;
    int c = p->done ? -1 : getopt_long(argc, argv, p->optstring, p->longopts, NULL);
    if (c == -1) {
        /* The end; or "--", after which every argument is a word (not with OPT_STOP_AT_WORD,
         * whose caller takes the rest from opt_index()). */
        p->done = 1;
        if ((p->spec->flags & OPT_STOP_AT_WORD) || optind >= argc)
            return OPT_END;
        optarg = argv[optind++];
        c = 1;
    }
    if (c == 1) { /* a word, in order ('-' in the optstring) */
        *arg = optarg;
        if (p->spec->flags & OPT_WORDS)
            return OPT_WORD;
        fail(p, OPT_EWORD, "unexpected argument '%s' (see %s --help)", optarg, prog);
        return OPT_ERROR;
    }
    if (c == ':') {
        int row = row_of(p, optopt);
        if (row < 0) /* cannot happen: a missing value is always one of ours */
            return unknown(p, argv[optind - 1]);
        set_flag(p, row, argv);
        fail(p, OPT_EMISSING, "%s needs a value %s (see %s --help)", p->flag,
             p->spec->rows[row].arg, prog);
        return OPT_ERROR;
    }
    if (c == '?') {
        int row = row_of(p, optopt);
        if (row >= 0 && p->spec->rows[row].has_arg == OPT_FLAG) { /* --quiet=1 */
            fail(p, OPT_EEXTRA, "--%s takes no value (see %s --help)", p->spec->rows[row].name,
                 prog);
            return OPT_ERROR;
        }
        if (optopt != 0) { /* -x (in a group of short letters, optind may not have moved) */
            char w[3] = {'-', (char)optopt, '\0'};
            return unknown(p, w);
        }
        return unknown(p, argv[optind > before ? optind - 1 : before]);
    }
    int row = row_of(p, c);
    if (row < 0)
        return unknown(p, argv[optind - 1]);
    set_flag(p, row, argv);
    *arg = p->spec->rows[row].has_arg == OPT_ARG ? optarg : NULL;
    return p->spec->rows[row].id;
}

int opt_index(void)
{
    return optind;
}

/* ---- help ---------------------------------------------------------------------------------- */

/* Where the help text goes: a buffer (len counts what it needs) or a stream. */
typedef struct sink {
    char *buf;
    size_t n, len;
    FILE *f;
    int failed;
} sink_t;

static void put(sink_t *s, const char *text, size_t k)
{
    if (s->f != NULL) {
        if (k > 0 && fwrite(text, 1, k, s->f) != k)
            s->failed = 1;
    } else if (s->buf != NULL && s->len + 1 < s->n) {
        size_t room = s->n - 1 - s->len;
        memcpy(s->buf + s->len, text, k < room ? k : room);
    }
    s->len += k;
}

static void puts_(sink_t *s, const char *text)
{
    put(s, text, strlen(text));
}

static void spaces(sink_t *s, size_t k)
{
    while (k-- > 0)
        put(s, " ", 1);
}

/* "  -h, --help" or "      --config FILE": the flag part of an option's entry. */
static size_t flag_text(const opt_t *o, char *buf, size_t n)
{
    int k;
    if (o->key != 0)
        k = snprintf(buf, n, "  -%c, --%s%s%s", o->key, o->name, o->arg ? " " : "",
                     o->arg ? o->arg : "");
    else
        k = snprintf(buf, n, "      --%s%s%s", o->name, o->arg ? " " : "", o->arg ? o->arg : "");
    return k > 0 ? (size_t)k : 0;
}

/* Text verbatim, ending in a newline. */
static void block(sink_t *s, const char *text)
{
    puts_(s, text);
    size_t k = strlen(text);
    if (k > 0 && text[k - 1] != '\n')
        puts_(s, "\n");
}

static void help(const opt_spec_t *spec, sink_t *s)
{
    puts_(s, "usage: ");
    puts_(s, spec->prog);
    puts_(s, " ");
    block(s, spec->usage != NULL ? spec->usage : "[options]");
    if (spec->intro != NULL)
        block(s, spec->intro);
    puts_(s, "\n");
    size_t col = 0;
    char f[160];
    for (const opt_t *o = spec->rows; o->name != NULL; o++) {
        size_t k = flag_text(o, f, sizeof f);
        if (k <= OPT_HELP_COL_MAX && k > col)
            col = k;
    }
    col += 2;
    for (const opt_t *o = spec->rows; o->name != NULL; o++) {
        size_t k = flag_text(o, f, sizeof f);
        puts_(s, f);
        spaces(s, k + 2 <= col ? col - k : 2);
        /* The help, its continuation lines indented to the column. */
        const char *h = o->help != NULL ? o->help : "";
        for (;;) {
            const char *nl = strchr(h, '\n');
            put(s, h, nl != NULL ? (size_t)(nl - h) : strlen(h));
            puts_(s, "\n");
            if (nl == NULL || nl[1] == '\0')
                break;
            h = nl + 1;
            spaces(s, col);
        }
    }
    if (spec->outro != NULL) {
        puts_(s, "\n");
        block(s, spec->outro);
    }
}

size_t opt_help(const opt_spec_t *spec, char *buf, size_t n)
{
    sink_t s = {.buf = buf, .n = n};
    help(spec, &s);
    if (buf != NULL && n > 0)
        buf[s.len < n ? s.len : n - 1] = '\0';
    return s.len;
}

int opt_print_help(const opt_spec_t *spec, FILE *f)
{
    sink_t s = {.f = f};
    help(spec, &s);
    return s.failed || fflush(f) != 0 ? -1 : 0;
}

/* ---- numbers ------------------------------------------------------------------------------- */

opt_err_t opt_number(const char *opt, const char *s, double lo, double hi, double *out, char *err,
                     size_t errlen)
{
    double v = 0.0;
    /* The number rule is the config's (cfg_option_number); the range is checked here. */
    opt_err_t e = OPT_OK;
    if (s == NULL || cfg_option_number(opt, s, -HUGE_VAL, HUGE_VAL, &v, err, errlen) != 0)
        e = OPT_ENUMBER;
    else if (!(v >= lo && v <= hi))
        e = OPT_ERANGE;
    if (e != OPT_OK) {
        snprintf(err, errlen, "%s %s: expected a number in [%g, %g]", opt,
                 s != NULL ? s : "(missing)", lo, hi);
        return e;
    }
    *out = v;
    return OPT_OK;
}

/* A whole number written in decimal ("-12"), hex ("0x7500") or as a whole double ("1e6"). */
static int parse_integer(const char *s, long long *out)
{
    char *end = NULL;
    errno = 0;
    int hex = s[0] == '0' && (s[1] == 'x' || s[1] == 'X');
    long long v = strtoll(s, &end, hex ? 16 : 10);
    if (end != s && *end == '\0' && errno == 0 && (!hex || s[2] != '\0')) {
        *out = v;
        return 0;
    }
    if (hex)
        return -1;
    double d = 0.0;
    char scratch[8];
    if (cfg_option_number("", s, -9.2e18, 9.2e18, &d, scratch, sizeof scratch) != 0 ||
        d != floor(d))
        return -1;
    *out = (long long)d;
    return 0;
}

opt_err_t opt_integer(const char *opt, const char *s, long long lo, long long hi, long long *out,
                      char *err, size_t errlen)
{
    long long v = 0;
    opt_err_t e = OPT_OK;
    if (s == NULL || parse_integer(s, &v) != 0)
        e = OPT_ENUMBER;
    else if (v < lo || v > hi)
        e = OPT_ERANGE;
    if (e != OPT_OK) {
        snprintf(err, errlen, "%s %s: expected an integer in [%lld, %lld]", opt,
                 s != NULL ? s : "(missing)", lo, hi);
        return e;
    }
    *out = v;
    return OPT_OK;
}

opt_err_t opt_arg_number(opt_parser_t *p, const char *s, double lo, double hi, double *out)
{
    char m[OPT_ERR_LEN - 80];
    opt_err_t e = opt_number(p->flag, s, lo, hi, out, m, sizeof m);
    if (e != OPT_OK)
        fail(p, e, "%s", m);
    return e;
}

opt_err_t opt_arg_integer(opt_parser_t *p, const char *s, long long lo, long long hi,
                          long long *out)
{
    char m[OPT_ERR_LEN - 80];
    opt_err_t e = opt_integer(p->flag, s, lo, hi, out, m, sizeof m);
    if (e != OPT_OK)
        fail(p, e, "%s", m);
    return e;
}
