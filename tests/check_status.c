/* Status and outcome texts: one for every value, distinct, never NULL. */
#include <stdio.h>
#include <string.h>

#include "internal.h"
#include "testutil.h"

#define FIRST_STATUS AXXB_ERR_LONG_ROTATION_VECTOR /* the most negative */

START_TEST(test_every_status_has_distinct_texts) {
    int a, b;
    for (a = FIRST_STATUS; a <= 0; a++) {
        const char *name = axxb_status_name((axxb_status)a);
        const char *msg = axxb_strerror((axxb_status)a);
        ck_assert_ptr_nonnull(name);
        ck_assert_ptr_nonnull(msg);
        ck_assert_str_ne(name, "unknown");
#ifdef AXXB_NO_STATUS_SENTENCES
        ck_assert_str_eq(msg, name);
#else
        ck_assert_str_ne(msg, "unknown status");
#endif
        for (b = FIRST_STATUS; b < a; b++) {
            ck_assert_str_ne(name, axxb_status_name((axxb_status)b));
            ck_assert_str_ne(msg, axxb_strerror((axxb_status)b));
        }
    }
    ck_assert_str_eq(axxb_status_name(AXXB_OK), "ok");
}
END_TEST

#ifdef AXXB_NO_STATUS_SENTENCES
#define UNKNOWN_SENTENCE "unknown"
#else
#define UNKNOWN_SENTENCE "unknown status"
#endif

START_TEST(test_unknown_status_is_said_so) {
    ck_assert_str_eq(axxb_strerror((axxb_status)(FIRST_STATUS - 1)), UNKNOWN_SENTENCE);
    ck_assert_str_eq(axxb_strerror((axxb_status)1), UNKNOWN_SENTENCE);
    ck_assert_str_eq(axxb_status_name((axxb_status)(FIRST_STATUS - 1)), "unknown");
    ck_assert_str_eq(axxb_outcome_name((axxb_outcome)AXXB_OUTCOME_COUNT), "unknown");
}
END_TEST

START_TEST(test_every_outcome_has_a_distinct_name) {
    int a, b;
    for (a = 0; a < AXXB_OUTCOME_COUNT; a++) {
        ck_assert_str_ne(axxb_outcome_name((axxb_outcome)a), "unknown");
        for (b = 0; b < a; b++)
            ck_assert_str_ne(axxb_outcome_name((axxb_outcome)a),
                             axxb_outcome_name((axxb_outcome)b));
    }
}
END_TEST

/* The version's numbers and its string say the same (0.4.0 bumped the string alone, and
 * Python's axxb.__version__, made of the numbers, said 0.3.0). */
START_TEST(test_version_numbers_match_the_string) {
    char v[32];
    snprintf(v, sizeof v, "%d.%d.%d", AXXB_VERSION_MAJOR, AXXB_VERSION_MINOR,
             AXXB_VERSION_PATCH);
    ck_assert_str_eq(v, AXXB_VERSION_STRING);
}
END_TEST

Suite *status_suite(void) {
    Suite *s = suite_create("status");
    TCase *tc = tcase_create("names");
    tcase_add_test(tc, test_every_status_has_distinct_texts);
    tcase_add_test(tc, test_version_numbers_match_the_string);
    tcase_add_test(tc, test_unknown_status_is_said_so);
    tcase_add_test(tc, test_every_outcome_has_a_distinct_name);
    suite_add_tcase(s, tc);
    return s;
}
