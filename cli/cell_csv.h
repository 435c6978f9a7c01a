/* cell_csv: a reader for the cell's recordings (cycles.csv): a header line naming the columns,
 * then rows of numbers. Columns are found by name, so the reader does not depend on their order
 * or on extra columns. Fields may be numbers, true/false, or axis state names. set-up only. */
#ifndef PRESS_CELL_CSV_H
#define PRESS_CELL_CSV_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#define CSV_MAX_COLS 64

typedef struct csv_reader {
    FILE *f;
    char *line;
    size_t cap;
    int n_cols;
    char *names[CSV_MAX_COLS];
    char *fields[CSV_MAX_COLS]; /* of the current row */
    int n_fields;
    int line_no;
    int bad_line; /* first line that was not a full row, 0 = none */
} csv_reader_t;

/* Opens the file and reads its header. Returns 0, or -1 with the reason in err. */
int csv_open(csv_reader_t *r, const char *path, char *err, size_t errlen);
void csv_close(csv_reader_t *r);
/* csv_open, then finds the n named columns (cols[i] for names[i]); a missing one is an error
 * naming it (the file is closed then). Returns 0 or -1. */
int csv_open_columns(csv_reader_t *r, const char *path, const char *const names[], int n,
                     int cols[], char *err, size_t errlen);
/* The index of a column by name, or -1. */
int csv_column(const csv_reader_t *r, const char *name);
/* Reads the next row: 1 row, 0 end of file. A line with fewer fields than the header (a torn last
 * line) ends the file and sets bad_line unless it is the very last line. */
int csv_next(csv_reader_t *r);
/* The current row's field as a number (NAN when missing or not a number), as a boolean
 * (1/true), and as an axis state (its number or its name; -1 when neither). */
double csv_num(const csv_reader_t *r, int col);
bool csv_bool(const csv_reader_t *r, int col);
int csv_axis_state(const csv_reader_t *r, int col);

#endif
