/* The Algorithm I state machine, sample by sample on hand-built motions. */
#include <math.h>

#include "internal.h"
#include "testutil.h"

#define DEG (AXXB_PI / 180.0)

static const double X_AXIS[3] = {1, 0, 0}, Y_AXIS[3] = {0, 1, 0}, Z_AXIS[3] = {0, 0, 1};

typedef struct {
    axxb_selector sel;
    axxb__rules rules;
    axxb_rt Q; /* the robot's current pose */
    axxb__selection out;
} fixture;

static void start(fixture *f) {
    axxb__select_reset(&f->sel);
    f->rules.min_axis_angle_rad = 30 * DEG;
    f->rules.min_rotation_rad = 30 * DEG;
    f->rules.max_translation_m = 0.5;
    f->rules.search_cap = 100;
    axxb_tf I;
    axxb_tf_identity(&I);
    axxb__rt_from_tf(&f->Q, &I);
}

/* Move the robot by a rotation about an axis (in the gripper frame) and a
 * translation, and feed the sample; the camera pose is irrelevant to selection. */
static axxb_outcome move(fixture *f, const double axis[3], double angle_deg, double dx) {
    axxb_tf M;
    axxb_rt m;
    double t[3] = {dx, 0, 0};
    tu_tf_axis_angle(&M, axis, angle_deg * DEG, t);
    axxb__rt_from_tf(&m, &M);
    axxb__rt_mul(&f->Q, &f->Q, &m);
    axxb__select_step(&f->sel, &f->rules, &f->Q, &f->Q, &f->out);
    return f->out.outcome;
}

START_TEST(test_algorithm_one_sequence) {
    fixture f;
    start(&f);
    ck_assert_int_eq(move(&f, Z_AXIS, 0, 0), AXXB_OUTCOME_REFERENCE);
    ck_assert_int_eq(move(&f, Z_AXIS, 10, 0), AXXB_OUTCOME_REJECT_ROTATION);
    /* the motion grows from the reference: 10 + 25 = 35 deg passes rule 2 */
    ck_assert_int_eq(move(&f, Z_AXIS, 25, 0), AXXB_OUTCOME_FIRST_MOTION);
    ck_assert_double_eq_tol(f.out.rotation_rad, 35 * DEG, 1e-12);
    /* same axis: rule 1 */
    ck_assert_int_eq(move(&f, Z_AXIS, 40, 0), AXXB_OUTCOME_REJECT_AXIS);
    ck_assert_double_eq_tol(f.out.axis_angle_rad, 0.0, 1e-12);
    /* from the reference (sample 3) the motion is now 40 deg about z then 40 about x:
     * its axis is far from z, so it is the second motion */
    ck_assert_int_eq(move(&f, X_AXIS, 40, 0), AXXB_OUTCOME_CALIBRATED);
    ck_assert_double_eq_tol(f.out.A1.R[2][2], 1.0, 1e-12); /* A' is the z rotation */
    ck_assert_double_eq_tol(f.out.A1.R[0][0], cos(35 * DEG), 1e-12);
    /* and A'' became A' */
    ck_assert_int_eq(move(&f, Y_AXIS, 45, 0), AXXB_OUTCOME_CALIBRATED);
}
END_TEST

/* Rule 2 applies to A'' too (the printed step 9 omits it; the text does not). */
START_TEST(test_rule_two_applies_to_second_motion) {
    fixture f;
    start(&f);
    move(&f, Z_AXIS, 0, 0);
    ck_assert_int_eq(move(&f, Z_AXIS, 40, 0), AXXB_OUTCOME_FIRST_MOTION);
    ck_assert_int_eq(move(&f, X_AXIS, 20, 0), AXXB_OUTCOME_REJECT_ROTATION);
    ck_assert_double_eq_tol(f.out.rotation_rad, 20 * DEG, 1e-12);
}
END_TEST

START_TEST(test_rule_three_translation) {
    fixture f;
    start(&f);
    move(&f, Z_AXIS, 0, 0);
    ck_assert_int_eq(move(&f, Z_AXIS, 40, 0.6), AXXB_OUTCOME_REJECT_TRANSLATION);
    ck_assert_double_eq_tol(f.out.translation_m, 0.6, 1e-12);
    /* coming back within d of the reference, with the rotation still there */
    ck_assert_int_eq(move(&f, Z_AXIS, 0, -0.3), AXXB_OUTCOME_FIRST_MOTION);
}
END_TEST

/* Axes are lines: a rotation about -z is as degenerate against z as one about z. */
START_TEST(test_antiparallel_axis_is_rejected) {
    fixture f;
    const double minus_z[3] = {0, 0, -1};
    start(&f);
    move(&f, Z_AXIS, 0, 0);
    move(&f, Z_AXIS, 40, 0);
    ck_assert_int_eq(move(&f, minus_z, 50, 0), AXXB_OUTCOME_REJECT_AXIS);
}
END_TEST

START_TEST(test_search_cap_restarts_from_the_rejected_sample) {
    fixture f;
    start(&f);
    f.rules.search_cap = 3;
    move(&f, Z_AXIS, 0, 0);
    ck_assert_int_eq(move(&f, Z_AXIS, 10, 0), AXXB_OUTCOME_REJECT_ROTATION);
    ck_assert_int_eq(f.out.search_restarted, 0);
    move(&f, Z_AXIS, 10, 0);
    ck_assert_int_eq(move(&f, Z_AXIS, 5, 0), AXXB_OUTCOME_REJECT_ROTATION);
    ck_assert_int_eq(f.out.search_restarted, 1); /* third rejection: new reference */
    /* 25 deg more is 25 deg from the new reference, not 50 from the first */
    ck_assert_int_eq(move(&f, Z_AXIS, 25, 0), AXXB_OUTCOME_REJECT_ROTATION);
    ck_assert_double_eq_tol(f.out.rotation_rad, 25 * DEG, 1e-12);
    ck_assert_int_eq(f.out.search_restarted, 0);
    ck_assert_int_eq(move(&f, Z_AXIS, 10, 0), AXXB_OUTCOME_FIRST_MOTION);
}
END_TEST

/* After a restart in the search for A'', rule 1 is still against the last A'. */
START_TEST(test_restart_keeps_previous_motion) {
    fixture f;
    start(&f);
    f.rules.search_cap = 1;
    move(&f, Z_AXIS, 0, 0);
    move(&f, Z_AXIS, 40, 0);
    ck_assert_int_eq(move(&f, Z_AXIS, 40, 0), AXXB_OUTCOME_REJECT_AXIS);
    ck_assert_int_eq(f.out.search_restarted, 1);
    ck_assert_int_eq(move(&f, Z_AXIS, 40, 0), AXXB_OUTCOME_REJECT_AXIS);
    ck_assert_int_eq(move(&f, X_AXIS, 40, 0), AXXB_OUTCOME_CALIBRATED);
}
END_TEST

START_TEST(test_reset_forgets_reference) {
    fixture f;
    start(&f);
    move(&f, Z_AXIS, 0, 0);
    move(&f, Z_AXIS, 40, 0);
    axxb__select_reset(&f.sel);
    ck_assert_int_eq(move(&f, X_AXIS, 40, 0), AXXB_OUTCOME_REFERENCE);
    ck_assert_int_eq(move(&f, X_AXIS, 40, 0), AXXB_OUTCOME_FIRST_MOTION);
}
END_TEST

Suite *select_suite(void) {
    Suite *s = suite_create("select");
    TCase *tc = tcase_create("algorithm I");
    tcase_add_test(tc, test_algorithm_one_sequence);
    tcase_add_test(tc, test_rule_two_applies_to_second_motion);
    tcase_add_test(tc, test_rule_three_translation);
    tcase_add_test(tc, test_antiparallel_axis_is_rejected);
    tcase_add_test(tc, test_search_cap_restarts_from_the_rejected_sample);
    tcase_add_test(tc, test_restart_keeps_previous_motion);
    tcase_add_test(tc, test_reset_forgets_reference);
    suite_add_tcase(s, tc);
    return s;
}
