/* common.c: pieces several verbs share */
#include "app/app.h"

#include "bhl/bhl.h"
#include "bhl/model.h"
#include "bhl/scenario.h"
#include "common/out.h"

#include <stdio.h>
#include <string.h>
#include <unistd.h>

const char *app_default_machine(void)
{
    /* from the repository root (where the README's commands run), else the source tree */
    static const char rel[] = "assets/machines/hmk102b.json";
    if (access(rel, R_OK) == 0) return rel;
    return BHL_SOURCE_DIR "/assets/machines/hmk102b.json";
}

int app_load_scenario(const char *path, bhl_scenario **sc, bhl_model **m)
{
    char err[BHL_ERRLEN];
    *m = NULL;
    *sc = bhl_scenario_load(path, err, sizeof err);
    if (*sc) *m = bhl_model_load((*sc)->machine_path, err, sizeof err);
    if (*m) return 0;
    fprintf(stderr, "%s\n", err);
    bhl_scenario_free(*sc);
    *sc = NULL;
    return -1;
}

int app_interrupted(const char *verb)
{
    if (!app_stop) return 0;
    fprintf(stderr, "bhlsim %s: interrupted; nothing written\n", verb);
    return 1;
}

int app_check_out_dir(const char *verb, const char *opt, const char *dir)
{
    char err[BHL_ERRLEN + 64];
    int rc = bhl_out_check(dir, err, sizeof err);
    if (rc == BHL_OK) return 0;
    fprintf(stderr, "bhlsim %s: %s %s\n", verb, opt, err);
    return rc == BHL_EINVAL ? APP_USAGE : APP_IO;
}

int app_check_out_file(const char *verb, const char *opt, const char *path,
                       int (*check)(const char *path, char *err, size_t errlen))
{
    char err[BHL_ERRLEN + 64];
    int rc = check(path, err, sizeof err);
    if (rc == BHL_OK) return 0;
    fprintf(stderr, "bhlsim %s: %s %s\n", verb, opt, err);
    return rc == BHL_EINVAL ? APP_USAGE : APP_IO;
}
