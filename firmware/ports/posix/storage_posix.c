/*
 * hal.h's storage on a Linux process: two copies of the image in two files,
 * FILE and FILE.copy2, each a header (sequence number, length, CRC-32) and
 * the image (store_copies.h). A save writes both, one after the other, each
 * in place (write, truncate to its length, fsync) and the second only once
 * the first is on disk; a load takes the newest valid copy. So a kill, a
 * power cut, a flipped bit or a truncated file (one file) never loses the
 * image: at least one copy is whole.
 *
 * In place, not write-and-rename: a symlink is written through to its
 * target (never replaced by a file), no temporary file exists at any time.
 * A path that is not a regular file (a directory, a device node, a FIFO,
 * "") is refused with a message; nothing there is opened for writing.
 * A FILE.tmp left by a former version's save (killed between its write and
 * its rename) is removed at start when it is a regular file.
 *
 * Every failure is printed on stderr with the path and the reason and kept
 * for auvmpc_hal_storage_info(), which the application reports on MAVLink.
 */
#define _POSIX_C_SOURCE 200809L

#include "posix_port.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "hal.h"
#include "store_copies.h"

#define STORE_PATH_MAX 4096
#define STORE_SUFFIX2 ".copy2"

static char paths[AUVMPC_HAL_STORAGE_COPIES][STORE_PATH_MAX + 16];
static uint8_t file_buf[AUVMPC_HAL_STORAGE_COPIES][STORE_COPY_MAX + 1u];
static uint8_t copy_buf[STORE_COPY_MAX];
static char reason[640];
static auvmpc_hal_storage_info_t info = {0u, 0u, true, true, ""};
static int newest = -1; /* the copy loaded or saved last; the other is written first */
static uint32_t seq_last = 0u;

static const char *kind_of(mode_t m)
{
    if (S_ISDIR(m)) {
        return "a directory";
    }
    if (S_ISCHR(m)) {
        return "a character device";
    }
    if (S_ISBLK(m)) {
        return "a block device";
    }
    if (S_ISFIFO(m)) {
        return "a FIFO";
    }
    if (S_ISSOCK(m)) {
        return "a socket";
    }
    return "not a regular file";
}

/* Keep and print one line: "storage PATH: WHAT: WHY". */
static void fail(const char *path, const char *what, const char *why)
{
    snprintf(reason, sizeof reason, "%s: %s: %s", path[0] != '\0' ? path : "\"\"", what, why);
    info.reason = reason;
    fprintf(stderr, "auvmpc-fw: storage %s\n", reason);
    fflush(stderr);
}

/* Whether path may be written: a regular file (or a symlink to one), or an
 * absent file in a folder that exists; else false with the reason kept. */
static bool writable_target(const char *path, bool probe_open)
{
    struct stat st;
    if (path[0] == '\0') {
        fail(path, "refused", "empty storage path");
        return false;
    }
    if (stat(path, &st) == 0) {
        if (!S_ISREG(st.st_mode)) {
            fail(path, "refused, not replaced", kind_of(st.st_mode));
            return false;
        }
        if (probe_open) {
            int fd = open(path, O_WRONLY | O_NOCTTY);
            if (fd < 0) {
                fail(path, "cannot write", strerror(errno));
                return false;
            }
            close(fd);
        }
        return true;
    }
    if (errno != ENOENT) {
        fail(path, "cannot reach", strerror(errno));
        return false;
    }
    {
        /* Absent: its folder must exist and take a new file. */
        char dir[STORE_PATH_MAX + 16];
        const char *slash = strrchr(path, '/');
        struct stat ds;
        if (slash == NULL) {
            strcpy(dir, ".");
        } else if (slash == path) {
            strcpy(dir, "/");
        } else {
            memcpy(dir, path, (size_t)(slash - path));
            dir[slash - path] = '\0';
        }
        if (stat(dir, &ds) != 0) {
            fail(path, "folder missing", strerror(errno));
            return false;
        }
        if (!S_ISDIR(ds.st_mode)) {
            fail(path, "folder is not a directory", dir);
            return false;
        }
        if (access(dir, W_OK | X_OK) != 0) {
            fail(path, "cannot create in folder", strerror(errno));
            return false;
        }
        if (probe_open && lstat(path, &ds) != 0) { /* (a dangling symlink: created through at the save) */
            /* Permissions do not tell everything (root, a read-only or special file system): try. */
            int fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_NOCTTY, 0666);
            if (fd < 0) {
                fail(path, "cannot create", strerror(errno));
                return false;
            }
            close(fd);
            (void)unlink(path);
        }
    }
    return true;
}

bool auvmpc_posix_storage_init(const char *path)
{
    char tmp[STORE_PATH_MAX + 16];
    struct stat st;
    if (strlen(path) >= STORE_PATH_MAX) {
        fprintf(stderr, "auvmpc-fw: storage path too long (at most %d bytes)\n", STORE_PATH_MAX - 1);
        return false;
    }
    strcpy(paths[0], path);
    snprintf(paths[1], sizeof paths[1], "%s%s", path, STORE_SUFFIX2);
    info.reason = "";
    /* A save of a former version was killed between its write and its rename. */
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    if (path[0] != '\0' && lstat(tmp, &st) == 0 && S_ISREG(st.st_mode)) {
        if (unlink(tmp) == 0) {
            fprintf(stderr, "auvmpc-fw: storage %s: removed, a stale temporary file of an interrupted save\n", tmp);
        } else {
            fprintf(stderr, "auvmpc-fw: storage %s: stale temporary file not removed: %s\n", tmp, strerror(errno));
        }
    }
    return true;
}

/* Read one copy's file into file_buf[k]. */
static void read_copy(unsigned k, store_file_t *f)
{
    const char *path = paths[k];
    struct stat st;
    int fd;
    size_t got = 0;
    f->bytes = file_buf[k];
    f->n = 0;
    f->present = false;
    f->unreadable = false;
    if (path[0] == '\0') {
        return;
    }
    if (stat(path, &st) != 0) {
        if (errno != ENOENT) {
            f->unreadable = true;
            fail(path, "cannot read", strerror(errno));
        }
        return;
    }
    if (!S_ISREG(st.st_mode)) {
        /* Never written by this port (it refuses such a path): holds no image, no key. */
        fail(path, "refused, not read", kind_of(st.st_mode));
        return;
    }
    fd = open(path, O_RDONLY | O_NOCTTY);
    if (fd < 0) {
        f->unreadable = true;
        fail(path, "cannot read", strerror(errno));
        return;
    }
    while (got < sizeof file_buf[k]) {
        const ssize_t n = read(fd, file_buf[k] + got, sizeof file_buf[k] - got);
        if (n < 0 && errno == EINTR) {
            continue;
        }
        if (n < 0) {
            f->unreadable = true;
            fail(path, "cannot read", strerror(errno));
            close(fd);
            return;
        }
        if (n == 0) {
            break;
        }
        got += (size_t)n;
    }
    close(fd);
    f->present = true;
    f->n = got; /* one byte more than a copy can be: invalid */
}

bool auvmpc_hal_storage_load(uint8_t *buf, size_t cap, size_t *len)
{
    store_file_t files[AUVMPC_HAL_STORAGE_COPIES];
    store_pick_t pick;
    unsigned k;
    info.reason = "";
    for (k = 0; k < AUVMPC_HAL_STORAGE_COPIES; ++k) {
        read_copy(k, &files[k]);
    }
    store_copies_pick(files, &pick);
    info.copies_valid = pick.valid;
    info.copies_bad = pick.bad;
    info.readable = !files[0].unreadable && !files[1].unreadable;
    info.writable = writable_target(paths[0], true) && writable_target(paths[1], true);
    if (pick.bad > 0u && info.reason[0] == '\0') {
        for (k = 0; k < AUVMPC_HAL_STORAGE_COPIES; ++k) {
            uint32_t s;
            size_t l;
            if (!files[k].present) {
                fail(paths[k], "copy missing", pick.valid > 0u ? "the other copy is used" : "no valid copy");
            } else if (!store_copy_check(files[k].bytes, files[k].n, &s, &l)) {
                fail(paths[k], "copy corrupt (CRC, length or magic)",
                     pick.valid > 0u ? "the other copy is used" : "no valid copy");
            }
        }
    }
    if (pick.copy < 0 || pick.len > cap) {
        newest = -1;
        return false;
    }
    memcpy(buf, files[pick.copy].bytes + pick.off, pick.len);
    *len = pick.len;
    newest = pick.copy;
    seq_last = pick.seq;
    return true;
}

static bool write_copy(unsigned k, const uint8_t *img, size_t len, uint32_t seq)
{
    const char *path = paths[k];
    const size_t n = store_copy_encode(copy_buf, seq, img, len);
    size_t done = 0;
    int fd;
    if (!writable_target(path, false)) {
        return false;
    }
    fd = open(path, O_WRONLY | O_CREAT | O_NOCTTY, 0666);
    if (fd < 0) {
        fail(path, "cannot write", strerror(errno));
        return false;
    }
    while (done < n) {
        const ssize_t w = pwrite(fd, copy_buf + done, n - done, (off_t)done);
        if (w < 0 && errno == EINTR) {
            continue;
        }
        if (w <= 0) {
            fail(path, "write failed", w < 0 ? strerror(errno) : "nothing written");
            close(fd);
            return false;
        }
        done += (size_t)w;
    }
    if (ftruncate(fd, (off_t)n) != 0 || fsync(fd) != 0) {
        fail(path, "write failed", strerror(errno));
        close(fd);
        return false;
    }
    if (close(fd) != 0) {
        fail(path, "write failed", strerror(errno));
        return false;
    }
    return true;
}

bool auvmpc_hal_storage_save(const uint8_t *buf, size_t len)
{
    const unsigned first = newest == 0 ? 1u : 0u; /* the newest copy is overwritten last */
    const uint32_t seq = seq_last + 1u;
    bool ok;
    if (len > AUVMPC_HAL_STORAGE_MAX || (buf == NULL && len > 0u)) {
        return false;
    }
    info.reason = "";
    ok = write_copy(first, buf, len, seq);
    /* The second copy only once the first is whole on disk: one of them always is. */
    ok = ok && write_copy(1u - first, buf, len, seq);
    info.writable = ok;
    if (ok) {
        seq_last = seq;
        newest = (int)(1u - first);
        info.copies_valid = (uint8_t)AUVMPC_HAL_STORAGE_COPIES;
        info.copies_bad = 0u;
    }
    return ok;
}

void auvmpc_hal_storage_info(auvmpc_hal_storage_info_t *out)
{
    *out = info;
}
