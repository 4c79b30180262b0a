/* footprint.c -- prints sizeof of every public struct, for the README's memory table. */
#include <stdio.h>

#include "axxb.h"

int main(void) {
    printf("ring capacity        %d samples\n", AXXB_RING_CAP);
    printf("sizeof(axxb_calib)   %zu bytes\n", sizeof(axxb_calib));
    printf("sizeof(axxb_config)  %zu bytes\n", sizeof(axxb_config));
    printf("sizeof(axxb_result)  %zu bytes\n", sizeof(axxb_result));
    printf("sizeof(axxb_estimate) %zu bytes\n", sizeof(axxb_estimate));
    printf("sizeof(axxb_tf)      %zu bytes\n", sizeof(axxb_tf));
    return 0;
}
