/*
 * ring.c -- the fixed-capacity ring of the newest valid samples.
 *
 * Indexing: sample number k (0-based, in push order) lives in slot k % AXXB_RING_CAP.
 * The newest is k = count - 1; "age" counts back from it, so age a is sample
 * count - 1 - a. Pushing onto a full ring overwrites the oldest sample.
 */
#include "internal.h"

#if AXXB_RING_CAP < 2
#error "AXXB_RING_CAP must be at least 2"
#endif

void axxb__ring_clear(axxb_ring *ring) { ring->count = 0; }

void axxb__ring_push(axxb_ring *ring, const axxb_rt *Q, const axxb_rt *P) {
    uint32_t slot = (uint32_t)(ring->count % AXXB_RING_CAP);
    ring->Q[slot] = *Q;
    ring->P[slot] = *P;
    ring->count++;
}

uint32_t axxb__ring_size(const axxb_ring *ring) {
    return ring->count < AXXB_RING_CAP ? (uint32_t)ring->count : (uint32_t)AXXB_RING_CAP;
}

static uint32_t slot_of_age(const axxb_ring *ring, uint32_t age) {
    AXXB_ASSERT(age < axxb__ring_size(ring));
    return (uint32_t)((ring->count - 1u - age) % AXXB_RING_CAP);
}

const axxb_rt *axxb__ring_Q(const axxb_ring *ring, uint32_t age) {
    return &ring->Q[slot_of_age(ring, age)];
}

const axxb_rt *axxb__ring_P(const axxb_ring *ring, uint32_t age) {
    return &ring->P[slot_of_age(ring, age)];
}
