/* recording.c -- see recording.h. */
#include "recording.h"

#include <stdint.h>
#include <stdlib.h>

void recording_init(recording *r) {
    r->robot = r->camera = NULL;
    r->n = r->cap = 0;
}

int recording_add(recording *r, const axxb_tf *robot, const axxb_tf *camera) {
    if (r->n == r->cap) {
        /* doubling: amortised O(1) a sample; the size check keeps cap * 2 *
         * sizeof(axxb_tf) from wrapping */
        size_t cap = r->cap ? 2 * r->cap : 1024;
        axxb_tf *a, *b;
        if (cap > SIZE_MAX / 2 / sizeof(axxb_tf)) return 0;
        a = realloc(r->robot, cap * sizeof *a);
        if (a == NULL) return 0;
        r->robot = a;
        b = realloc(r->camera, cap * sizeof *b);
        if (b == NULL) return 0; /* robot grew alone: harmless, cap stays */
        r->camera = b;
        r->cap = cap;
    }
    r->robot[r->n] = *robot;
    r->camera[r->n] = *camera;
    r->n++;
    return 1;
}

void recording_free(recording *r) {
    free(r->robot);
    free(r->camera);
    recording_init(r);
}
