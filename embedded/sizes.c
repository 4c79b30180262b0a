/*
 * sizes.c -- sizeof of the public structs as a cross compiler lays them out, for a
 * target this build cannot run. Each array below is as long as one struct, so the
 * object's symbol sizes (nm -S) are the sizeof values; embedded/budget.sh reads them.
 */
#include "axxb.h"

char axxb_sizes_ring_cap[AXXB_RING_CAP];

char axxb_sizeof_calib[sizeof(axxb_calib)];
char axxb_sizeof_config[sizeof(axxb_config)];
char axxb_sizeof_result[sizeof(axxb_result)];
char axxb_sizeof_estimate[sizeof(axxb_estimate)];
char axxb_sizeof_tf[sizeof(axxb_tf)];
char axxb_sizeof_ring[sizeof(axxb_ring)];
char axxb_sizeof_lsq_ws[sizeof(axxb_lsq_ws)];
