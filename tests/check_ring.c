/* The keyframe ring: append, drop of the oldest when full, removal from the middle. */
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

START_TEST(test_ring_fills_then_drops_oldest) {
    axxb_ring ring;
    int n, i;
    axxb__ring_clear(&ring);
    ck_assert_uint_eq(ring.size, 0);
    for (n = 1; n <= 3 * AXXB_RING_CAP + 1; n++) {
        axxb_rt Q = numbered(n), P = numbered(-n);
        /* keyframes 1, 3, 5, ... are pending (not in the statistics) */
        int dropped = axxb__ring_append(&ring, &Q, &P, n % 2 == 0);
        ck_assert_int_eq(dropped, n > AXXB_RING_CAP && (n - AXXB_RING_CAP) % 2 == 1);
        ck_assert_int_eq((int)ring.size, n < AXXB_RING_CAP ? n : AXXB_RING_CAP);
        /* oldest first: slot i holds keyframe n - size + 1 + i, with no votes */
        for (i = 0; i < (int)ring.size; i++) {
            ck_assert_double_eq(ring.kf[i].Q.t[0], n - (int)ring.size + 1 + i);
            ck_assert_double_eq(ring.kf[i].P.t[0], -(n - (int)ring.size + 1 + i));
        }
        ck_assert_uint_eq(ring.kf[ring.size - 1].tests, 0);
        ck_assert_uint_eq(ring.kf[ring.size - 1].passes, 0);
        ck_assert_uint_eq(ring.kf[ring.size - 1].in_stats, n % 2 == 0);
    }
}
END_TEST

START_TEST(test_ring_remove_keeps_order) {
    axxb_ring ring;
    int n;
    axxb__ring_clear(&ring);
    for (n = 1; n <= AXXB_RING_CAP; n++) {
        axxb_rt Q = numbered(n);
        axxb__ring_append(&ring, &Q, &Q, 1);
    }
    axxb__ring_remove(&ring, 1);                  /* from the middle (or the end, at 2) */
    ck_assert_uint_eq(ring.size, AXXB_RING_CAP - 1);
    ck_assert_double_eq(ring.kf[0].Q.t[0], 1.0);
    if (ring.size > 1) ck_assert_double_eq(ring.kf[1].Q.t[0], 3.0);
    axxb__ring_remove(&ring, ring.size - 1);      /* the newest */
    axxb__ring_remove(&ring, 0);                  /* the oldest */
    ck_assert_uint_eq(ring.size, AXXB_RING_CAP - 3);
    if (ring.size > 0) {
        ck_assert_double_eq(ring.kf[0].Q.t[0], 3.0);
        ck_assert_double_eq(ring.kf[ring.size - 1].Q.t[0], AXXB_RING_CAP - 1);
    }
}
END_TEST

START_TEST(test_ring_clear_forgets) {
    axxb_ring ring;
    axxb_rt Q = numbered(1), P = numbered(2);
    axxb__ring_clear(&ring);
    axxb__ring_append(&ring, &Q, &P, 1);
    axxb__ring_clear(&ring);
    ck_assert_uint_eq(ring.size, 0);
    axxb__ring_append(&ring, &P, &Q, 0);
    ck_assert_double_eq(ring.kf[0].Q.t[0], 2.0);
}
END_TEST

START_TEST(test_ring_remove_out_of_range_asserts) {
    axxb_ring ring;
    axxb_rt Q = numbered(1);
    tu_quiet_stderr();
    axxb__ring_clear(&ring);
    axxb__ring_append(&ring, &Q, &Q, 1);
    axxb__ring_remove(&ring, 1);
}
END_TEST

Suite *ring_suite(void) {
    Suite *s = suite_create("ring");
    TCase *tc = tcase_create("ring");
    tcase_add_test(tc, test_ring_fills_then_drops_oldest);
    tcase_add_test(tc, test_ring_remove_keeps_order);
    tcase_add_test(tc, test_ring_clear_forgets);
    tcase_add_test_raise_signal(tc, test_ring_remove_out_of_range_asserts, SIGABRT);
    suite_add_tcase(s, tc);
    return s;
}
