/* out.h: what bhlsim may create, replace or remove at a user's path, decided in one place.
 *
 * bhlsim removes or replaces only what it wrote itself.
 *
 * An output directory DIR is built under DIR.tmp-PID beside it (carrying an in-progress marker
 * from its first moment) and swapped into place only when it is complete; the completion
 * marker, DIR/.bhlsim-output, is written last: it names what wrote the output (verb, version,
 * pid, time) and lists every file and directory in it.  DIR may be created or replaced only
 * when it is absent, an empty directory, or a directory carrying that marker and holding
 * nothing the marker does not list.  Never when DIR is "." or "..", the root, the home
 * directory, the working directory or one of its parents, a symbolic link, or not a
 * directory.  Every operation on DIR and its temporaries is made relative to its parent
 * directory, opened once; the parents bhlsim creates are created and entered without
 * following links, and what a link points to is never removed.
 *
 * A file bhlsim writes at a user's path (a checkpoint, a recording) is written as a new
 * temporary (PATH.tmp-PID, O_EXCL | O_NOFOLLOW) and renamed into place, and only over a
 * regular file of its own format (its signature at the start), never over a directory, a
 * device, a FIFO, a socket or a link.
 *
 * Temporaries carry the pid of their writer; a later writer of the same DIR or PATH removes
 * those whose process is gone and which hold bhlsim's marker (a directory) or signature (a
 * file), and nothing else.
 */
#ifndef BHL_COMMON_OUT_H
#define BHL_COMMON_OUT_H

#include "common/util.h"

#include <limits.h>
#include <signal.h>
#include <stddef.h>

/* the marker in every output directory bhlsim wrote */
#define BHL_OUT_MARKER ".bhlsim-output"

typedef struct bhl_out {
    char dir[BHL_PATH_MAX];      /* as given, trailing slashes removed */
    char tmp[BHL_PATH_MAX + 32]; /* DIR.tmp-PID: where the new output is built */
    char base[NAME_MAX + 1];     /* DIR's last component */
    char tmp_base[NAME_MAX + 1]; /* and its temporary's */
    char verb[32];
    int parent_fd; /* DIR's parent, open from begin to abort */
    int begun, committed;
    bhl_afile *with; /* a file put in place in the same moment (a run's
                      * checkpoint), or NULL */
} bhl_out;

/* may DIR be written (created, or replaced whole)?  BHL_OK, or BHL_EINVAL with "DIR: reason"
 * (not bhlsim's to replace: nothing is touched), or BHL_EIO ("DIR: cannot read it: ...") */
int bhl_out_check(const char *dir, char *err, size_t errlen);

/* the same check, then: DIR's missing parents created, stale temporaries of DIR removed, and
 * DIR.tmp-PID created with an in-progress marker (o->tmp names it).  BHL_OK, BHL_EINVAL
 * (refused) or BHL_EIO (with "DIR: cannot create ...: reason"); after any of them
 * bhl_out_abort(o) is safe */
int bhl_out_begin(bhl_out *o, const char *dir, const char *verb, char *err, size_t errlen);

/* the new output is complete: its marker written, DIR checked again and the new output swapped
 * into place (SIGINT, SIGTERM and SIGHUP held off while it is).  A stop requested before the
 * swap (*stop set) gives BHL_EINTR and leaves DIR as it was; once swapped, the output is
 * committed and a later signal changes nothing (BHL_OK).  o->with, when set, is committed right
 * after the swap; if it cannot be, the swap is undone. */
int bhl_out_commit(bhl_out *o, volatile sig_atomic_t *stop, char *err, size_t errlen);

/* the new output discarded (after a failure or an interrupt) and the parent closed; a no-op
 * for what was committed or never begun */
void bhl_out_abort(bhl_out *o);

/* a resumable output (bhlsim sweep): DIR is created like any other (bhl_out_begin, commit) and
 * grows afterwards by what its verb adds.  When DIR holds a complete output written by `verb`,
 * *resumable is set and the result says whether it may be continued: BHL_OK when every entry
 * the marker does not list is one `grows` accepts (rel relative to DIR, type 'f' or 'd'), else
 * BHL_EINVAL ("DIR: ... holds X, which bhlsim did not write") or BHL_EIO.  Otherwise
 * (*resumable 0, BHL_OK) DIR is a new output for bhl_out_begin to decide about; BHL_EINVAL only
 * for a path no output may have */
int bhl_out_check_continue(const char *dir, const char *verb,
                           int (*grows)(const char *rel, char type, void *ctx), void *ctx,
                           int *resumable, char *err, size_t errlen);

/* may a file of the given format be written at PATH: BHL_OK when nothing is there or a
 * regular file that begins with `magic` (a file of that format, bhlsim's own), BHL_EINVAL with
 * "PATH: reason" otherwise; `what` names the format in the message ("state file") */
int bhl_out_file_check(const char *path, const void *magic, size_t magic_len, const char *what,
                       char *err, size_t errlen);

/* remove PATH.tmp-PID files left by writers of PATH that are gone (beginning with `magic`) */
void bhl_out_file_clean(const char *path, const void *magic, size_t magic_len);

/* open a file of that format at PATH through bhl_afile: stale temporaries cleaned, the commit
 * replacing only a file of the same format; 0 or -1 (errno set) */
int bhl_out_file_open(bhl_afile *a, const char *path, const void *magic, size_t magic_len);

#endif
