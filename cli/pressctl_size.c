#include <stdio.h>

#include "pressctl.h"

/* Placeholder until this area lands. */
int pressctl_size_main(int argc, char **argv)
{
    (void)argc;
    fprintf(stderr, "pressctl %s: not built yet\n", argv[0]);
    return 2;
}
