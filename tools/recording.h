/*
 * recording.h -- the samples of a run, kept for axxb --batch: a growing pair of arrays
 * of the poses pushed, in order, as axxb_refine_batch takes them. The library keeps
 * constant memory; this is the tool's, 256 bytes a sample.
 */
#ifndef AXXB_TOOLS_RECORDING_H
#define AXXB_TOOLS_RECORDING_H

#include <stddef.h>

#include "axxb.h"

typedef struct {
    axxb_tf *robot;  /* T_base_gripper of each sample */
    axxb_tf *camera; /* T_camera_target */
    size_t n, cap;
} recording;

void recording_init(recording *r);
/* Appends a sample; 0 when memory ran out (the recording is as it was). */
int recording_add(recording *r, const axxb_tf *robot, const axxb_tf *camera);
void recording_free(recording *r);

#endif
