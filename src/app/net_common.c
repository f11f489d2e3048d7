/* net_common.c: what the verbs of a session share (serve, drive, joystick): the key file */
#include "app/app.h"

#include "net/auth.h"

#include <stdio.h>

int app_load_key(const char *verb, const char *path, unsigned char key[32], int *code)
{
    char err[1200];
    int rc = bhl_key_load(path, key, err, sizeof err);
    if (rc == BHL_OK) return 0;
    fprintf(stderr, "bhlsim %s: --key %s\n", verb, err);
    *code = app_exit_code(rc);
    return -1;
}
