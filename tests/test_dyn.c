/* Dynamics, Eq. (7)-(8) derived from the energies Eq. (22)-(29): energy conservation of the free
 * mechanism, the power balance along random motions, the printed Eq. (7) (with its damaged
 * symbols read as (l - l') and m1 r'^2), and the reference press's inertia figures. */
#include "press_test.h"

#include <stdlib.h>

#include "press/cfg.h"
#include "press/dyn.h"

static cfg_press_t ref;

static int load_ref(void **state)
{
    (void)state;
    diag_t d;
    diag_init(&d);
    int n = cfg_load(PRESS_SOURCE_DIR "/config/press-50t.ini", &ref, &d);
    diag_fini(&d);
    return n == 0 ? 0 : -1;
}

/* Classic RK4 on (theta, w) with tau = 0 and F = 0. */
static void rk4_free(const dyn_params_t *p, double *th, double *w, double dt)
{
    double k1t = *w, k1w = dyn_forward(p, *th, *w, 0, 0);
    double k2t = *w + 0.5 * dt * k1w, k2w = dyn_forward(p, *th + 0.5 * dt * k1t, k2t, 0, 0);
    double k3t = *w + 0.5 * dt * k2w, k3w = dyn_forward(p, *th + 0.5 * dt * k2t, k3t, 0, 0);
    double k4t = *w + dt * k3w, k4w = dyn_forward(p, *th + dt * k3t, k4t, 0, 0);
    *th += dt / 6.0 * (k1t + 2 * k2t + 2 * k3t + k4t);
    *w += dt / 6.0 * (k1w + 2 * k2w + 2 * k3w + k4w);
}

/* 10 s of free motion at 0.1 ms steps, once swinging under gravity about BDC and once rotating
 * through TDC: RK4's global error (dt^4 ~ 1e-16 per unit time scale) is far below the 1e-6
 * relative drift the model must hold; a wrong dM/dtheta or G breaks it by orders of magnitude. */
static void test_dyn_free_mechanism_conserves_energy_over_10_s(void **state)
{
    (void)state;
    const double starts[][2] = {{-1.2, 0.0}, {-M_PI + 0.2, 6.0}};
    for (int c = 0; c < 2; c++) {
        double th = starts[c][0], w = starts[c][1];
        /* Energy relative to the lowest potential energy, so the ratio is meaningful. */
        double v0 = dyn_potential(&ref.mech, 0.0);
        double e0 = dyn_energy(&ref.mech, th, w) - v0;
        double worst = 0.0;
        for (int i = 0; i < 100000; i++) {
            rk4_free(&ref.mech, &th, &w, 1e-4);
            double e = dyn_energy(&ref.mech, th, w) - v0;
            double rel = fabs(e - e0) / e0;
            if (rel > worst)
                worst = rel;
        }
        print_message("case %d: relative energy drift over 10 s %.3g\n", c, worst);
        assert_true(worst < 1e-6);
    }
}

/* Along random smooth crank motions with a forming force, drive power equals the rate of change
 * of mechanical energy plus the power into the workpiece: tau w = dE/dt - F ds/dt. dE/dt is a
 * central difference (h = 1e-6 s: truncation ~1e-12 relative, rounding eps E/h ~ 1e-7 W), so the
 * 1e-6 relative tolerance (of the larger of the two powers, plus 1e-6 W) is met with margin. */
static void test_dyn_power_balance_along_random_motions(void **state)
{
    (void)state;
    srand(12345);
    for (int trial = 0; trial < 200; trial++) {
        double a[3], f[3], ph[3];
        for (int k = 0; k < 3; k++) {
            a[k] = ((double)rand() / RAND_MAX) * 1.5;
            f[k] = 0.5 + ((double)rand() / RAND_MAX) * 3.0;
            ph[k] = ((double)rand() / RAND_MAX) * 6.28;
        }
        double th0 = -M_PI + ((double)rand() / RAND_MAX) * 2 * M_PI;
        double w0 = ((double)rand() / RAND_MAX) * 8.0 - 4.0;
        double force = ((double)rand() / RAND_MAX) * 3e5;
        double t = ((double)rand() / RAND_MAX) * 3.0;
#define THETA(tt)                                                                                  \
    (th0 + w0 * (tt) + a[0] * sin(f[0] * (tt) + ph[0]) + a[1] * sin(f[1] * (tt) + ph[1]) +         \
     a[2] * sin(f[2] * (tt) + ph[2]))
        double th = THETA(t), w = w0, al = 0.0;
        for (int k = 0; k < 3; k++) {
            w += a[k] * f[k] * cos(f[k] * t + ph[k]);
            al -= a[k] * f[k] * f[k] * sin(f[k] * t + ph[k]);
        }
        const double h = 1e-6;
        double wp = w0, wm = w0;
        for (int k = 0; k < 3; k++) {
            wp += a[k] * f[k] * cos(f[k] * (t + h) + ph[k]);
            wm += a[k] * f[k] * cos(f[k] * (t - h) + ph[k]);
        }
        double dE =
            (dyn_energy(&ref.mech, THETA(t + h), wp) - dyn_energy(&ref.mech, THETA(t - h), wm)) /
            (2 * h);
#undef THETA
        double tau = dyn_inverse(&ref.mech, th, w, al, force);
        double sdot = kin_ds(&ref.mech.kin, th) * w;
        double lhs = tau * w, rhs = dE - force * sdot;
        double scale = fmax(fabs(lhs), fabs(dE)) + 1.0;
        assert_near(lhs, rhs, 1e-6 * scale);
    }
}

/* The paper's Eq. (7) as printed, with (l - l') and m1 r'^2 read for the damaged symbols,
 * evaluated independently: it must equal dyn_inverse to rounding (1e-9 relative). theta near
 * +-pi/2 is avoided because the printed form divides by cos(theta) (the limit is finite). */
static double eq7_printed(const dyn_params_t *p, double th, double thd, double thdd, double F)
{
    double r = p->kin.r_m, l = p->kin.l_m, l1 = p->l1_m, r1 = p->r1_m;
    double m1 = p->m1_kg, m2 = p->m2_kg, m3 = p->m3_kg, I1 = p->I1_kgm2, I2 = p->I2_kgm2;
    double sn = sin(th), cs = cos(th);
    double c = kin_c(&p->kin, th);
    double t1 =
        thdd * r * r *
        ((I1 + I2 * c * c + m1 * r1 * r1) / (r * r) + (l - l1) * (l - l1) / (l * l) * m2 * cs * cs +
         sn * sn * (c * c * (l1 * l1 / (l * l) * m2 + m3) + 2 * c * (l1 / l * m2 + m3) + m2 + m3));
    double t2 = thd * thd * r * r * sn * sn * sn * (c * c * c - c) / cs *
                (c * (I2 / (r * r * sn * sn) + l1 * l1 / (l * l) * m2 + m3) + l1 / l * m2 + m3);
    double t3 = thd * thd * r * r * sn * cs *
                (-(l - l1) * (l - l1) / (l * l) * m2 + c * c * (l1 * l1 / (l * l) * m2 + m3) +
                 2 * c * (l1 / l * m2 + m3) + m2 + m3);
    double t4 = p->g_m_s2 * r * sn * (r1 / r * m1 + l1 / l * m2 * c + m3 * c + m2 + m3);
    return t1 + t2 + t3 + t4 - F * r * sn * (1 + c);
}

static void test_dyn_inverse_equals_printed_eq7_corrected(void **state)
{
    (void)state;
    for (int i = 0; i < 1000; i++) {
        double th = -M_PI + 2 * M_PI * (i + 0.5) / 1000.0;
        if (fabs(fabs(th) - M_PI / 2) < 1e-3 || fabs(sin(th)) < 1e-3)
            continue;
        double thd = 7.0 * sin(3.1 * i), thdd = 40.0 * cos(1.7 * i), F = 2.5e5 * fabs(sin(0.3 * i));
        double a = dyn_inverse(&ref.mech, th, thd, thdd, F);
        double b = eq7_printed(&ref.mech, th, thd, thdd, F);
        assert_near(a, b, 1e-9 * (fabs(b) + 1.0));
    }
}

/* dM/dtheta and G = dV/dtheta against central differences (h = 1e-6: error ~1e-10). */
static void test_dyn_inertia_derivative_and_gravity_match_numerical(void **state)
{
    (void)state;
    for (int i = 0; i <= 2000; i++) {
        double th = -M_PI + 2 * M_PI * i / 2000.0;
        const double h = 1e-6;
        double dm = (dyn_inertia(&ref.mech, th + h) - dyn_inertia(&ref.mech, th - h)) / (2 * h);
        double dv = (dyn_potential(&ref.mech, th + h) - dyn_potential(&ref.mech, th - h)) / (2 * h);
        assert_near(dyn_inertia_deriv(&ref.mech, th), dm, 1e-6);
        assert_near(dyn_gravity(&ref.mech, th), dv, 1e-5);
    }
}

/* Reference press: I_sys by Eq. (8) is the paper's 10.55 kg m^2 (to its 2 decimals); the exact
 * M(theta) spans about 8.74 .. 12.29 kg m^2 (reference notes), equal to I1 + m1 r'^2 + I2 (r/l)^2
 * + m2 r^2 ((l-l')/l)^2 at BDC exactly. */
static void test_dyn_reference_inertia_figures(void **state)
{
    (void)state;
    assert_near(dyn_isys_eq8(&ref.mech), 10.55, 0.005);
    double mn = 1e9, mx = 0;
    for (int i = 0; i < 100000; i++) {
        double m = dyn_inertia(&ref.mech, -M_PI + 2 * M_PI * i / 100000.0);
        mn = fmin(mn, m);
        mx = fmax(mx, m);
    }
    assert_near(mn, 8.74, 0.005);
    assert_near(mx, 12.29, 0.005);
    double bdc = 8.403 + 180 * 0.01 * 0.01 + 3.0 / 49.0 + 80 * 0.01 * (0.4 / 0.7) * (0.4 / 0.7);
    assert_near(dyn_inertia(&ref.mech, 0.0), bdc, 1e-12);
}

/* The forming force's generalised force is F r sin(theta)(1 + c), Eq. (27), and the
 * quasi-static crank torque of the reference deep-drawing force peaks near 12.13 kNm at 16.4 mm
 * (reference notes; 0.5 % and 0.2 mm). */
static void test_dyn_forming_torque_peak_of_reference_force(void **state)
{
    (void)state;
    double pk = 0, ph = 0;
    for (int i = 0; i <= 40000; i++) {
        double h = 0.040 * i / 40000.0, th;
        assert_int_equal(kin_theta_from_s(&ref.mech.kin, h, -1, &th), KIN_OK);
        double tq = -dyn_force_torque(&ref.mech, th, cfg_workpiece_force(&ref.workpiece, h));
        if (tq > pk) {
            pk = tq;
            ph = h;
        }
    }
    assert_rel(pk, 12130.0, 0.005);
    assert_near(ph, 0.0164, 0.0002);
}

/* dyn_terms() gives from one sin/cos pair what the separate functions give, over a sweep of
 * unwrapped angles through both dead centres and for a second, heavier mechanism without gravity.
 * The two share their expressions, so they agree to rounding: 1e-12 relative, with a floor of
 * 1e-15 of each term's size for the zero crossings of s, ds/dtheta, M' and G at the dead centres,
 * where a relative bound means nothing. */
static void assert_term(double combined, double separate, double size)
{
    assert_near(combined, separate, 1e-12 * fabs(separate) + 1e-15 * size);
}

static void test_dyn_terms_equal_the_separate_functions(void **state)
{
    (void)state;
    dyn_params_t heavy = ref.mech;
    heavy.m2_kg *= 1.7;
    heavy.m3_kg *= 2.3;
    heavy.I2_kgm2 *= 1.4;
    heavy.g_m_s2 = 0.0;
    const dyn_params_t *mechs[] = {&ref.mech, &heavy};
    for (int m = 0; m < 2; m++) {
        const dyn_params_t *p = mechs[m];
        double r = p->kin.r_m, M0 = dyn_isys_eq8(p),
               G0 = (p->m1_kg + p->m2_kg + p->m3_kg) * 9.81 * r;
        for (int i = -3000; i <= 3000; i++) {
            double th = 3.0 * M_PI * i / 3000.0; /* -3 pi .. 3 pi: TDC and BDC hit exactly */
            dyn_terms_t t;
            dyn_terms(p, th, &t);
            assert_term(t.s_m, kin_s(&p->kin, th), r);
            assert_term(t.ds_m_rad, kin_ds(&p->kin, th), r);
            assert_term(t.M_kgm2, dyn_inertia(p, th), M0);
            assert_term(t.dM_kgm2_rad, dyn_inertia_deriv(p, th), M0);
            assert_term(t.G_Nm, dyn_gravity(p, th), G0);
            assert_term(t.ds_m_rad * 1e5, dyn_force_torque(p, th, 1e5), 1e5 * r);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dyn_free_mechanism_conserves_energy_over_10_s),
        cmocka_unit_test(test_dyn_power_balance_along_random_motions),
        cmocka_unit_test(test_dyn_inverse_equals_printed_eq7_corrected),
        cmocka_unit_test(test_dyn_inertia_derivative_and_gravity_match_numerical),
        cmocka_unit_test(test_dyn_reference_inertia_figures),
        cmocka_unit_test(test_dyn_forming_torque_peak_of_reference_force),
        cmocka_unit_test(test_dyn_terms_equal_the_separate_functions),
    };
    return cmocka_run_group_tests(tests, load_ref, NULL);
}
