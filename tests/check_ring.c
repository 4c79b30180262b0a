/* The pose ring: capacity, ages, overwrite of the oldest. */
#include "internal.h"
#include "testutil.h"

static axxb_rt numbered(double k) {
    axxb_rt r;
    int i, j;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) r.R[i][j] = i == j ? 1.0 : 0.0;
        r.t[i] = k + 0.25 * i;
    }
    return r;
}

START_TEST(test_ring_fills_then_overwrites_oldest) {
    axxb_ring ring;
    int n, age;
    axxb__ring_clear(&ring);
    ck_assert_uint_eq(axxb__ring_size(&ring), 0);
    for (n = 1; n <= 3 * AXXB_RING_CAP + 1; n++) {
        axxb_rt Q = numbered(n), P = numbered(-n);
        axxb__ring_push(&ring, &Q, &P);
        ck_assert_int_eq((int)axxb__ring_size(&ring), n < AXXB_RING_CAP ? n : AXXB_RING_CAP);
        /* age a holds sample n - a, for every a the ring still holds */
        for (age = 0; age < (int)axxb__ring_size(&ring); age++) {
            ck_assert_double_eq(axxb__ring_Q(&ring, (uint32_t)age)->t[0], n - age);
            ck_assert_double_eq(axxb__ring_P(&ring, (uint32_t)age)->t[0], -(n - age));
        }
    }
    ck_assert_uint_eq(ring.count, 3 * AXXB_RING_CAP + 1);
}
END_TEST

START_TEST(test_ring_clear_forgets) {
    axxb_ring ring;
    axxb_rt Q = numbered(1), P = numbered(2);
    axxb__ring_clear(&ring);
    axxb__ring_push(&ring, &Q, &P);
    axxb__ring_clear(&ring);
    ck_assert_uint_eq(axxb__ring_size(&ring), 0);
    axxb__ring_push(&ring, &P, &Q);
    ck_assert_double_eq(axxb__ring_Q(&ring, 0)->t[0], 2.0);
}
END_TEST

START_TEST(test_ring_age_out_of_range_asserts) {
    tu_quiet_stderr();
    axxb_ring ring;
    axxb_rt Q = numbered(1);
    axxb__ring_clear(&ring);
    axxb__ring_push(&ring, &Q, &Q);
    (void)axxb__ring_Q(&ring, 1);
}
END_TEST

Suite *ring_suite(void) {
    Suite *s = suite_create("ring");
    TCase *tc = tcase_create("ring");
    tcase_add_test(tc, test_ring_fills_then_overwrites_oldest);
    tcase_add_test(tc, test_ring_clear_forgets);
    tcase_add_test_raise_signal(tc, test_ring_age_out_of_range_asserts, SIGABRT);
    suite_add_tcase(s, tc);
    return s;
}
