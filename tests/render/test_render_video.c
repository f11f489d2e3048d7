/* test_render_video.c: frames -> DIR/video.mp4 through ffmpeg: an odd-sized sequence becomes
 * a browser-playable MP4 (ftyp first, moov before mdat: +faststart; H.264 'avc1' in yuv420p
 * needs even sizes, so the odd frame must have been padded for ffmpeg to succeed); nothing
 * is left under a temporary name; a missing ffmpeg, a directory without frames and a corrupt
 * frame (ffmpeg stops at it: -xerror) each give their message. */
#include "bhl/bhl.h"
#include "bhl/render.h"
#include "check.h"
#include "common/util.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define OUT    RENDER_OUT "/video"
#define W      65
#define H      49
#define FRAMES 12

static uint8_t *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *b = malloc((size_t)len + 1);
    *n = fread(b, 1, (size_t)len, f);
    fclose(f);
    return b;
}

/* offset of a top-level MP4 box of this type, -1 when absent */
static long box_at(const uint8_t *b, size_t n, const char *type)
{
    size_t off = 0;
    while (off + 8 <= n) {
        unsigned long size =
            (unsigned long)b[off] << 24 | b[off + 1] << 16 | b[off + 2] << 8 | b[off + 3];
        if (!memcmp(b + off + 4, type, 4)) return (long)off;
        if (size < 8) return -1;
        off += size;
    }
    return -1;
}

static int tmp_files(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d))) n += strstr(e->d_name, ".tmp") != NULL;
    if (d) closedir(d);
    return n;
}

static void write_frames(const char *dir)
{
    bhl_mkdirs(dir);
    uint8_t *px = malloc((size_t)W * H * 4);
    char err[BHL_ERRLEN];
    for (int i = 0; i < FRAMES; i++) {
        for (int k = 0; k < W * H; k++) {
            px[4 * k] = (uint8_t)(20 * i);
            px[4 * k + 1] = (uint8_t)(k % W * 3);
            px[4 * k + 2] = (uint8_t)(k / W * 5);
            px[4 * k + 3] = 255;
        }
        bhl_frame f = {px, W, H, 4 * W, 4, 0};
        char path[512];
        bhl_frame_path(dir, i, path, sizeof path);
        CHECK(bhl_png_write(path, &f, NULL, err, sizeof err) == BHL_OK);
    }
    free(px);
}

int main(void)
{
    char err[BHL_ERRLEN];
    bhl_rmtree(OUT);
    write_frames(OUT "/ok");
    bhl_video_opts o = bhl_video_default_opts();
    o.fps = 24;
    o.preset = "ultrafast";
    int rc = bhl_video_encode(OUT "/ok", &o, err, sizeof err);
    if (rc) fprintf(stderr, "%s\n", err);
    CHECK(rc == BHL_OK);
    size_t n = 0;
    uint8_t *mp4 = slurp(OUT "/ok/video.mp4", &n);
    CHECK(mp4 != NULL && n > 200);
    if (mp4) {
        CHECK(box_at(mp4, n, "ftyp") == 0);
        long moov = box_at(mp4, n, "moov"), mdat = box_at(mp4, n, "mdat");
        CHECK(moov > 0 && mdat > 0 && moov < mdat);
        /* an H.264 track */
        int avc1 = 0;
        for (size_t i = 0; i + 4 <= n && !avc1; i++) avc1 = !memcmp(mp4 + i, "avc1", 4);
        CHECK(avc1);
        free(mp4);
    }
    CHECK(tmp_files(OUT "/ok") == 0);
    struct stat st;
    CHECK(stat(OUT "/ok/video.log", &st) != 0); /* an empty log is removed */

    /* ffmpeg missing */
    o.ffmpeg = OUT "/no-such-ffmpeg";
    CHECK(bhl_video_encode(OUT "/ok", &o, err, sizeof err) == BHL_EUNAVAIL);
    CHECK_STREQ(err, OUT "/no-such-ffmpeg: cannot run: No such file or directory (install "
                         "ffmpeg, or render without video)");
    o.ffmpeg = "no-such-ffmpeg-on-path";
    CHECK(bhl_video_encode(OUT "/ok", &o, err, sizeof err) == BHL_EUNAVAIL);
    o.ffmpeg = NULL;

    /* no frames */
    bhl_mkdirs(OUT "/empty");
    CHECK(bhl_video_encode(OUT "/empty", &o, err, sizeof err) == BHL_EINVAL);
    CHECK_STREQ(err, OUT "/empty: no frames to encode (" OUT
                         "/empty/frame_000000.png: No such file or directory)");

    /* a corrupt frame: ffmpeg fails, its last message is reported, no video is left */
    write_frames(OUT "/corrupt");
    FILE *f = fopen(OUT "/corrupt/frame_000003.png", "wb");
    if (f) {
        fputs("not a png", f);
        fclose(f);
    }
    err[0] = '\0';
    rc = bhl_video_encode(OUT "/corrupt", &o, err, sizeof err);
    fprintf(stderr, "corrupt frame: %s\n", err);
    CHECK(rc == BHL_EIO);
    CHECK(strstr(err, "ffmpeg failed (exit 1): ") == err);
    CHECK(strstr(err, "(log: " OUT "/corrupt/video.log)") != NULL);
    CHECK(stat(OUT "/corrupt/video.mp4", &st) != 0);
    CHECK(tmp_files(OUT "/corrupt") == 0);

    /* bad options */
    o.fps = 0;
    CHECK(bhl_video_encode(OUT "/ok", &o, err, sizeof err) == BHL_EINVAL);
    o = bhl_video_default_opts();
    CHECK(bhl_video_encode(OUT "/100%", &o, err, sizeof err) == BHL_EINVAL);
    return CHECK_DONE();
}
