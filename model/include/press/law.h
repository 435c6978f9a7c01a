/* law: the VDI 2143 motion laws, normalised: position f(u), u in [0, 1], f(0) = 0, f(1) = 1, and
 * its first three derivatives with respect to u. Rest-to-rest laws have f'(0) = f'(1) = 0 and
 * f''(0) = f''(1) = 0 (except where the law says otherwise).
 * realtime-safe: no allocation, no locks, no I/O. */
#ifndef PRESS_LAW_H
#define PRESS_LAW_H

typedef enum law_kind {
    LAW_DWELL,          /* f = 0: hold (the segment's end position equals its start) */
    LAW_CONST_VELOCITY, /* f = u */
    LAW_CYCLOIDAL,
    LAW_MODIFIED_SINE,
    LAW_MODIFIED_TRAPEZOID,
    LAW_POLY_345,
    LAW_POLY_4567,
    LAW_COUNT
} law_kind_t;

typedef struct law_value {
    double f, f1, f2, f3; /* f and d/du, d2/du2, d3/du3 */
} law_value_t;

/* The law's file name ("cycloidal", "modified_sine", ...) and back; -1 when unknown. */
const char *law_name(law_kind_t k);
int law_from_name(const char *name);

law_value_t law_eval(law_kind_t k, double u);

/* Characteristic values: peaks of |f'|, |f''|, |f'''| over [0, 1] (VDI 2143 Cv, Ca, Cj). */
void law_characteristics(law_kind_t k, double *cv, double *ca, double *cj);

#endif
