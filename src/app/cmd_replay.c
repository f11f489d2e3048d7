/* cmd_replay.c: bhlsim replay (placeholder until the verb lands) */
#include "app/app.h"

#include <stdio.h>

int cmd_replay(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "bhlsim replay: not available in this build yet\n");
    return APP_IO;
}
