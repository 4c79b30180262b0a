/*
 * image.c -- the smallest firmware that calibrates: init, then push one sample. Linked
 * with newlib-nano and --gc-sections against libaxxb.a, and again with AXXB_EMPTY
 * (main returning at once), its size minus the empty one's is what the library costs
 * a firmware in flash, with the libm and soft-float routines it pulls in. It is never
 * run: make embedded only links it (embedded/budget.sh reads the sizes).
 */
#include "axxb.h"

#ifdef AXXB_EMPTY
int main(void) { return 0; }
#else
static axxb_calib calib;

int main(void) {
    axxb_config cfg;
    axxb_tf T_base_gripper, T_camera_target;
    axxb_result r;
    axxb_config_default(&cfg);
    if (axxb_init(&calib, &cfg) != AXXB_OK) return 1;
    axxb_tf_identity(&T_base_gripper);
    axxb_tf_identity(&T_camera_target);
    return (int)axxb_push(&calib, &T_base_gripper, &T_camera_target, &r);
}
#endif
