/* cmd_keygen.c: bhlsim keygen FILE, a new pre-shared key for serve, drive and joystick */
#include "app/app.h"
#include "app/opts.h"

#include "net/auth.h"

#include <stdio.h>
#include <string.h>

static const char ABOUT[] =
    "Writes a new pre-shared key (256 bits from getrandom(2)) to FILE, a new file of mode\n"
    "0600: give it to `bhlsim serve --key FILE` and to every client (`bhlsim drive`,\n"
    "`bhlsim joystick`, --key FILE), copied over a channel you trust.  Every datagram is\n"
    "then authenticated (HMAC-SHA256) and replays are refused; without a key the server\n"
    "listens on loopback only.  Prints the key's fingerprint (not the key).\n";

static const char NOTES[] = "exit codes: 0 written, 2 bad input or refused, 4 I/O error\n";

int cmd_keygen(int argc, char **argv)
{
    const char *path = NULL;
    int force = 0;
    const app_opt options[] = {
        APP_OPT(
            "--force", APP_FLAG, &force, NULL,
            "replace FILE if it is a bhlsim key file (anything else is never replaced; a symbolic "
            "link, device, FIFO or directory is never written)"),
    };
    const app_cli cli = {.verb = "keygen",
                         .args = "FILE",
                         .noun = "key file",
                         .arg = &path,
                         .arg_required = 1,
                         .about = ABOUT,
                         .notes = NOTES,
                         APP_OPTS(options)};
    int code;
    if (!app_parse(&cli, argc, argv, &code)) return code;
    uint8_t key[BHL_NET_KEY_SIZE];
    char err[1200], fp[9];
    int rc = bhl_key_generate(path, force, key, err, sizeof err);
    if (rc != BHL_OK) {
        memset(key, 0, sizeof key);
        fprintf(stderr, "bhlsim keygen: %s\n", err);
        return app_exit_code(rc);
    }
    bhl_key_fingerprint(key, fp);
    memset(key, 0, sizeof key);
    fprintf(stderr, "bhlsim keygen: %s: a new key, fingerprint %s (mode 0600)\n", path, fp);
    return APP_OK;
}
