/* cell_csv: reading the cell's recordings (see cell_csv.h). */
#include "cell_csv.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "press/axis_state.h"

/* Splits the line in place at commas; returns the number of fields. */
static int split(char *line, char **fields, int max)
{
    int n = 0;
    char *p = line;
    size_t len = strlen(p);
    while (len > 0 && (p[len - 1] == '\n' || p[len - 1] == '\r'))
        p[--len] = '\0';
    for (;;) {
        if (n == max)
            return n;
        fields[n++] = p;
        char *c = strchr(p, ',');
        if (c == NULL)
            break;
        *c = '\0';
        p = c + 1;
    }
    return n;
}

int csv_open(csv_reader_t *r, const char *path, char *err, size_t errlen)
{
    memset(r, 0, sizeof *r);
    r->f = fopen(path, "r");
    if (r->f == NULL) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return -1;
    }
    char *hdr = NULL;
    size_t cap = 0;
    if (getline(&hdr, &cap, r->f) <= 0) {
        snprintf(err, errlen, "%s: empty file, no header line", path);
        free(hdr);
        fclose(r->f);
        r->f = NULL;
        return -1;
    }
    char *fields[CSV_MAX_COLS];
    r->n_cols = split(hdr, fields, CSV_MAX_COLS);
    for (int i = 0; i < r->n_cols; i++)
        r->names[i] = strdup(fields[i]);
    free(hdr);
    r->line_no = 1;
    return 0;
}

void csv_close(csv_reader_t *r)
{
    for (int i = 0; i < r->n_cols; i++)
        free(r->names[i]);
    free(r->line);
    if (r->f)
        fclose(r->f);
    r->f = NULL;
    r->line = NULL;
    r->n_cols = 0;
}

int csv_open_columns(csv_reader_t *r, const char *path, const char *const names[], int n,
                     int cols[], char *err, size_t errlen)
{
    if (csv_open(r, path, err, errlen) != 0)
        return -1;
    for (int i = 0; i < n; i++) {
        cols[i] = csv_column(r, names[i]);
        if (cols[i] < 0) {
            snprintf(err, errlen, "%s: no column '%s' in the header", path, names[i]);
            csv_close(r);
            return -1;
        }
    }
    return 0;
}

int csv_column(const csv_reader_t *r, const char *name)
{
    for (int i = 0; i < r->n_cols; i++)
        if (strcmp(r->names[i], name) == 0)
            return i;
    return -1;
}

int csv_next(csv_reader_t *r)
{
    for (;;) {
        ssize_t len = getline(&r->line, &r->cap, r->f);
        if (len <= 0)
            return 0;
        r->line_no++;
        if (len == 1 && r->line[0] == '\n')
            continue;
        bool complete = r->line[len - 1] == '\n';
        r->n_fields = split(r->line, r->fields, CSV_MAX_COLS);
        if (r->n_fields < r->n_cols) {
            /* A torn last line (a run killed mid-write) ends the data quietly; a short line in
             * the middle is an error. */
            int c = fgetc(r->f);
            if (c != EOF || complete)
                r->bad_line = r->line_no;
            return 0;
        }
        return 1;
    }
}

double csv_num(const csv_reader_t *r, int col)
{
    if (col < 0 || col >= r->n_fields)
        return NAN;
    const char *s = r->fields[col];
    if (strcmp(s, "true") == 0)
        return 1;
    if (strcmp(s, "false") == 0)
        return 0;
    char *end = NULL;
    double v = strtod(s, &end);
    return end == s ? NAN : v;
}

bool csv_bool(const csv_reader_t *r, int col)
{
    double v = csv_num(r, col);
    return !isnan(v) && v != 0;
}

int csv_axis_state(const csv_reader_t *r, int col)
{
    double v = csv_num(r, col);
    if (!isnan(v))
        return (int)v;
    if (col < 0 || col >= r->n_fields)
        return -1;
    /* A name as pdds_axis_state_name writes it: the one table (model/axis_state). */
    return press_axis_state_parse(r->fields[col]);
}
