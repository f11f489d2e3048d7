/* cmd_joystick.c: bhlsim joystick (placeholder until the verb lands) */
#include "app/app.h"

#include <stdio.h>

int cmd_joystick(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "bhlsim joystick: not available in this build yet\n");
    return APP_IO;
}
