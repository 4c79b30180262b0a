/* The one runner of every Check suite. Exit status 0 exactly when all tests pass. */
#include <stdio.h>
#include <stdlib.h>

#include "testutil.h"

int main(void) {
    SRunner *sr;
    int failed;
    printf("axxb %s Check suites, ring capacity %d\n", AXXB_VERSION_STRING, AXXB_RING_CAP);
    sr = srunner_create(status_suite());
    srunner_add_suite(sr, se3_suite());
    srunner_add_suite(sr, rodrigues_suite());
    srunner_add_suite(sr, quat_suite());
    srunner_add_suite(sr, ring_suite());
    srunner_add_suite(sr, select_suite());
    srunner_add_suite(sr, solve_suite());
    srunner_add_suite(sr, pair_suite());
    srunner_add_suite(sr, fuse_suite());
    srunner_add_suite(sr, gate_suite());
    srunner_add_suite(sr, calib_suite());
    srunner_add_suite(sr, scale_suite());
    srunner_add_suite(sr, batch_suite());
    srunner_add_suite(sr, change_suite());
    srunner_run_all(sr, CK_NORMAL);
    failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
