/* cmd_render.c: bhlsim render (placeholder until the verb lands) */
#include "app/app.h"

#include <stdio.h>

int cmd_render(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "bhlsim render: not available in this build yet\n");
    return APP_IO;
}
