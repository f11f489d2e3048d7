/* cmd_drive.c: bhlsim drive (placeholder until the verb lands) */
#include "app/app.h"

#include <stdio.h>

int cmd_drive(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "bhlsim drive: not available in this build yet\n");
    return APP_IO;
}
