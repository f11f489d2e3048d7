/* video.c: a frames directory -> H.264 MP4 through an ffmpeg subprocess (posix_spawn, no
 * shell).  The video is written under a temporary name and renamed into place; ffmpeg's
 * messages go to DIR/video.log (removed when empty). */
#include "bhl/bhl.h"
#include "bhl/render.h"
#include "common/util.h"
#include "common/bhl_assert.h"

#include <errno.h>
#include <fcntl.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

extern char **environ;

/* x264 settings: visually transparent for rendered frames at a sane size; browsers need
 * yuv420p and the index (moov atom) in front */
#define VIDEO_CRF     20
#define VIDEO_PRESET  "medium"
#define VIDEO_NAME    "video.mp4"
#define VIDEO_LOG     "video.log"
#define FRAME_PATTERN "frame_%06d.png"

bhl_video_opts bhl_video_default_opts(void)
{
    bhl_video_opts o = {30.0, VIDEO_CRF, VIDEO_PRESET, NULL, NULL, NULL};
    return o;
}

void bhl_frame_path(const char *dir, long index, char *out, size_t n)
{
    BHL_ASSERT(dir && out);
    snprintf(out, n, "%s/frame_%06ld.png", dir, index);
}

/* the last non-empty line of a small log file, for the error message */
static void last_line(const char *path, char *out, size_t n)
{
    out[0] = '\0';
    FILE *f = fopen(path, "rb");
    if (!f) return;
    char line[512];
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = '\0';
        if (line[0]) snprintf(out, n, "%s", line);
    }
    fclose(f);
}

/* ffmpeg (argv) run to its end, stdin and stdout from/to /dev/null, stderr into log; BHL_OK,
 * or BHL_EUNAVAIL (cannot run), BHL_EINTR (stop set), BHL_EIO (it failed: its last message) with
 * tmp, its output, removed */
static int run_ffmpeg(char *const argv[], const char *log, const char *tmp,
                      volatile sig_atomic_t *stop, char *err, size_t errlen)
{
    const char *prog = argv[0];
    /* stdin and stdout from/to /dev/null, stderr to the log */
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, log, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid;
    int rc = strchr(prog, '/') ? posix_spawn(&pid, prog, &fa, NULL, argv, environ)
                               : posix_spawnp(&pid, prog, &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
        unlink(log);
        snprintf(err, errlen, "%s: cannot run: %s (install ffmpeg, or render without video)", prog,
                 strerror(rc));
        return BHL_EUNAVAIL;
    }
    int status = 0;
    int w = bhl_wait_child(pid, &status, stop);
    if (w != 0) {
        if (w > 0)
            snprintf(err, errlen, "%s: interrupted", prog);
        else
            snprintf(err, errlen, "%s: lost the ffmpeg process: %s", prog, strerror(errno));
        unlink(tmp);
        unlink(log);
        return w > 0 ? BHL_EINTR : BHL_EIO;
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        char msg[300];
        last_line(log, msg, sizeof msg);
        unlink(tmp);
        if (WIFSIGNALED(status))
            snprintf(err, errlen, "%s: killed by signal %d (log: %s)", prog, WTERMSIG(status), log);
        else
            snprintf(err, errlen, "%s failed (exit %d): %s (log: %s)", prog, WEXITSTATUS(status),
                     msg[0] ? msg : "no message", log);
        return BHL_EIO;
    }
    return BHL_OK;
}

int bhl_video_encode(const char *dir, const bhl_video_opts *o, char *err, size_t errlen)
{
    BHL_ASSERT(dir);
    bhl_video_opts def = bhl_video_default_opts();
    if (!o) o = &def;
    if (!(o->fps > 0 && o->fps <= 1000) || o->crf < 0 || o->crf > 51 || !o->preset) {
        snprintf(err, errlen, "video: bad options (fps %g, crf %d)", o->fps, o->crf);
        return BHL_EINVAL;
    }
    /* ffmpeg's image-sequence pattern would read a '%' in the directory */
    if (strchr(dir, '%')) {
        snprintf(err, errlen, "%s: a '%%' in the directory name cannot be used with ffmpeg", dir);
        return BHL_EINVAL;
    }
    /* every path whole, or refused: never cut to another file's name */
    char first[BHL_PATH_MAX], pattern[BHL_PATH_MAX], out[BHL_PATH_MAX], tmp[BHL_PATH_MAX + 32],
        log[BHL_PATH_MAX], out_dir[BHL_PATH_MAX];
    if (strlen(dir) + 32 >= sizeof first ||
        (o->out_path ? bhl_path_fmt(out, sizeof out, "%s", o->out_path)
                     : bhl_path_fmt(out, sizeof out, "%s/%s", dir, VIDEO_NAME))) {
        snprintf(err, errlen, "%.64s...: path too long", o->out_path ? o->out_path : dir);
        return BHL_EINVAL;
    }
    bhl_frame_path(dir, 0, first, sizeof first);
    struct stat st;
    if (stat(first, &st) != 0) {
        snprintf(err, errlen, "%s: no frames to encode (%s: %s)", dir, first, strerror(errno));
        return BHL_EINVAL;
    }
    snprintf(pattern, sizeof pattern, "%s/%s", dir, FRAME_PATTERN);
    bhl_path_dir(out, out_dir, sizeof out_dir);
    if (bhl_path_fmt(tmp, sizeof tmp, "%s.tmp-%ld", out, (long)getpid()) ||
        bhl_path_fmt(log, sizeof log, "%s/" VIDEO_LOG, out_dir)) {
        snprintf(err, errlen, "%.64s...: path too long", out);
        return BHL_EINVAL;
    }
    char fps[32], crf[16];
    snprintf(fps, sizeof fps, "%.6g", o->fps);
    snprintf(crf, sizeof crf, "%d", o->crf);
    const char *prog = o->ffmpeg ? o->ffmpeg : "ffmpeg";

    /* stop at the first bad frame (-xerror); odd sizes are padded to even ones (yuv420p halves
     * the chroma) */
    char *argv[] = {(char *)prog,
                    "-hide_banner",
                    "-nostdin",
                    "-loglevel",
                    "error",
                    "-xerror",
                    "-y",
                    "-framerate",
                    fps,
                    "-start_number",
                    "0",
                    "-i",
                    pattern,
                    "-vf",
                    "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                    "-c:v",
                    "libx264",
                    "-preset",
                    (char *)o->preset,
                    "-crf",
                    crf,
                    "-pix_fmt",
                    "yuv420p",
                    "-movflags",
                    "+faststart",
                    "-f",
                    "mp4",
                    tmp,
                    NULL};

    int rc = run_ffmpeg(argv, log, tmp, o->stop, err, errlen);
    if (rc != BHL_OK) return rc;
    if (rename(tmp, out) != 0) {
        snprintf(err, errlen, "%s: cannot rename into place: %s", out, strerror(errno));
        unlink(tmp);
        return BHL_EIO;
    }
    if (stat(log, &st) == 0 && st.st_size == 0) unlink(log);
    return BHL_OK;
}

/* run prog with args; does its stdout have a line containing `needle`?  The exit status, or
 * -1 with an errno-style code in *e (a pipe: no file at a guessable /tmp name) */
static int run_find(const char *prog, char *const argv[], const char *needle, int *found, int *e)
{
    *found = 0;
    int out[2];
    if (pipe(out) != 0) {
        *e = errno;
        return -1;
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, out[1], 1);
    posix_spawn_file_actions_addclose(&fa, out[0]);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    pid_t pid;
    int rc = strchr(prog, '/') ? posix_spawn(&pid, prog, &fa, NULL, argv, environ)
                               : posix_spawnp(&pid, prog, &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(out[1]);
    if (rc != 0) {
        close(out[0]);
        *e = rc;
        return -1;
    }
    /* all of it, through any signal that interrupts a read (a short read would close the
     * pipe under ffmpeg and make it fail); lines may straddle reads, so a window is kept */
    char buf[4096 + 512];
    size_t keep = 0, nl = strlen(needle);
    for (;;) {
        ssize_t k = read(out[0], buf + keep, sizeof buf - 1 - keep);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) break;
        keep += (size_t)k;
        buf[keep] = '\0';
        if (strstr(buf, needle)) *found = 1;
        if (keep > nl) {
            memmove(buf, buf + keep - nl, nl);
            keep = nl;
        }
    }
    close(out[0]);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) {
            *e = errno;
            return -1;
        }
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

int bhl_video_check(const char *ffmpeg, char *err, size_t errlen)
{
    const char *prog = ffmpeg ? ffmpeg : "ffmpeg";
    char *argv[] = {(char *)prog, "-hide_banner", "-encoders", NULL};
    /* the encoder list names libx264 */
    int e = 0, found = 0, rc = run_find(prog, argv, " libx264 ", &found, &e);
    if (rc < 0) {
        snprintf(err, errlen, "%s: cannot run: %s (install ffmpeg, or render without video)", prog,
                 strerror(e));
        return BHL_EUNAVAIL;
    }
    if (rc != 0 || !found) {
        snprintf(err, errlen,
                 "%s: %s (a build with libx264 is needed for H.264 video; or render without "
                 "video)",
                 prog, rc != 0 ? "does not list its encoders" : "has no libx264 encoder");
        return BHL_EUNAVAIL;
    }
    return BHL_OK;
}
