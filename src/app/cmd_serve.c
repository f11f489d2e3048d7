/* cmd_serve.c: bhlsim serve (placeholder until the verb lands) */
#include "app/app.h"

#include <stdio.h>

int cmd_serve(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "bhlsim serve: not available in this build yet\n");
    return APP_IO;
}
