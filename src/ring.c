/*
 * ring.c -- the fused mode's keyframe ring: up to AXXB_RING_CAP keyframes, oldest
 * first. The gate appends at the newest end and may remove any keyframe (eviction);
 * a full ring drops its oldest. Removal shifts the newer keyframes down: at most
 * AXXB_RING_CAP small structs, a few times a second, cheaper than the bookkeeping of
 * holes in a circular buffer.
 */
#include <string.h>

#include "internal.h"

uint32_t axxb_ring_capacity(void) { return AXXB_RING_CAP; }

void axxb__ring_clear(axxb_ring *ring) { ring->size = 0; }

void axxb__ring_remove(axxb_ring *ring, uint32_t i) {
    AXXB_ASSERT(i < ring->size);
    memmove(&ring->kf[i], &ring->kf[i + 1], (ring->size - 1u - i) * sizeof ring->kf[0]);
    ring->size--;
}

int axxb__ring_append(axxb_ring *ring, const axxb_rt *Q, const axxb_rt *P, int in_stats) {
    axxb_keyframe *k;
    int dropped_pending = 0;
    if (ring->size == AXXB_RING_CAP) {
        dropped_pending = !ring->kf[0].in_stats;
        axxb__ring_remove(ring, 0);
    }
    k = &ring->kf[ring->size++];
    k->Q = *Q;
    k->P = *P;
    k->tests = k->passes = 0;
    k->in_stats = in_stats ? 1u : 0u;
    k->failed_in_row = 0;
    return dropped_pending;
}
