/* test_keyboard_tty.c BHLSIM: `bhlsim joystick --keyboard` puts its terminal back on every way
 * out.  Each case runs it on a pseudo-terminal under a small job-control shell (the child of
 * forkpty: it gives the terminal to bhlsim's process group, as a shell does, and looks at the
 * terminal when bhlsim stops and when it ends): q, ^C, ^\, ^Z then fg then q, SIGHUP, SIGTERM,
 * an error path (the server cannot be reached) and a real server killed under it (exit 4, as
 * drive: the server that answered stopped answering).  After each, the terminal is in the mode it
 * was in before (ICANON and ECHO on) and the shared stdin is blocking again; while stopped by
 * ^Z it is too, and bhlsim is raw again after fg. */
#include "check.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

static const char *bhlsim;
static pid_t server_pid; /* the real server of the "server gone" case */

/* the terminal's state as the shell sees it: "canon=1 echo=1 nonblock=0" */
static void tty_state(char *buf, size_t n)
{
    struct termios t;
    int fl = fcntl(0, F_GETFL);
    if (tcgetattr(0, &t) != 0) {
        snprintf(buf, n, "tcgetattr failed");
        return;
    }
    snprintf(buf, n, "canon=%d echo=%d nonblock=%d", (t.c_lflag & ICANON) != 0,
             (t.c_lflag & ECHO) != 0, (fl & O_NONBLOCK) != 0);
}

/* the shell: start bhlsim in its own foreground process group, report its pid, its stops
 * (then continue it: fg) and its end with the terminal's state */
static void shell(const char *to)
{
    signal(SIGTTOU, SIG_IGN);
    signal(SIGTTIN, SIG_IGN);
    char buf[128];
    pid_t pid = fork();
    if (pid == 0) {
        setpgid(0, 0);
        tcsetpgrp(0, getpid());
        signal(SIGTTOU, SIG_DFL);
        signal(SIGTTIN, SIG_DFL);
        char *argv[] = {(char *)bhlsim, "joystick", "--keyboard", "--to", (char *)to, NULL};
        execv(bhlsim, argv);
        _exit(127);
    }
    setpgid(pid, pid);
    tcsetpgrp(0, pid);
    printf("PID %ld\r\n", (long)pid);
    fflush(stdout);
    for (;;) {
        int st;
        if (waitpid(pid, &st, WUNTRACED) < 0) {
            if (errno == EINTR) continue;
            break;
        }
        tcsetpgrp(0, getpgrp());
        tty_state(buf, sizeof buf);
        if (WIFSTOPPED(st)) {
            printf("STOPPED %s\r\n", buf);
            fflush(stdout);
            /* fg */
            tcsetpgrp(0, pid);
            kill(-pid, SIGCONT);
            continue;
        }
        printf("END exit=%d %s\r\n", WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), buf);
        fflush(stdout);
        break;
    }
    _exit(0);
}

typedef struct pty_out {
    char text[1 << 16];
    size_t n;
} pty_out;

/* read what the pty says for up to `wait` s, until `want` appears (NULL: the whole time) */
static const char *read_until(int master, pty_out *o, const char *want, double wait)
{
    struct timespec t0;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (;;) {
        const char *at = want ? strstr(o->text, want) : NULL;
        if (at) return at;
        struct timespec t;
        clock_gettime(CLOCK_MONOTONIC, &t);
        double el = (double)(t.tv_sec - t0.tv_sec) + 1e-9 * (double)(t.tv_nsec - t0.tv_nsec);
        if (el > wait) return NULL;
        struct pollfd p = {master, POLLIN, 0};
        if (poll(&p, 1, 50) > 0) {
            ssize_t k = read(master, o->text + o->n, sizeof o->text - 1 - o->n);
            if (k <= 0) {
                if (!want) return NULL;
                return NULL;
            }
            o->n += (size_t)k;
            o->text[o->n] = '\0';
            /* bhlsim's status lines ("\r  lift ...") would fill the buffer: keep the tail */
            if (o->n > sizeof o->text / 2) {
                memmove(o->text, o->text + o->n - 4096, 4096);
                o->n = 4096;
                o->text[o->n] = '\0';
            }
        }
    }
}

/* wait until the terminal is raw (bhlsim's keyboard is open) */
static int wait_raw(int master, pty_out *o)
{
    for (int i = 0; i < 400; i++) {
        struct termios t;
        if (tcgetattr(master, &t) == 0 && !(t.c_lflag & ICANON) && !(t.c_lflag & ECHO)) return 1;
        read_until(master, o, NULL, 0.01);
    }
    return 0;
}

/* one case: what is done once bhlsim's keyboard is up, and the exit code it must end with */
static void one_case(const char *name, const char *to, const char *key, int sig, int want_exit)
{
    int master;
    pid_t sh = forkpty(&master, NULL, NULL, NULL);
    if (sh == 0) shell(to);
    CHECK(sh > 0);
    if (sh < 0) return;
    pty_out o;
    memset(&o, 0, sizeof o);
    const char *p = read_until(master, &o, "PID ", 5);
    long pid = p ? strtol(p + 4, NULL, 10) : 0;
    /* (on the error path the keyboard is raw only for a moment) */
    int raw = want_exit != 0 || wait_raw(master, &o);
    if (!raw) fprintf(stderr, "%s: the keyboard never went raw: %s\n", name, o.text);
    CHECK(raw);
    int stopped_ok = 1;
    if (key && key[0] == 0x1a) {
        /* ^Z: stopped with the terminal back, raw again after fg, then q */
        CHECK(write(master, key, 1) == 1);
        const char *st = read_until(master, &o, "STOPPED ", 5);
        stopped_ok = st && !strncmp(st, "STOPPED canon=1 echo=1 nonblock=0", 33);
        if (!stopped_ok) fprintf(stderr, "%s: while stopped: %.60s\n", name, st ? st : o.text);
        CHECK(stopped_ok);
        int again = wait_raw(master, &o);
        if (!again) fprintf(stderr, "%s: not raw again after fg\n", name);
        CHECK(again);
        CHECK(write(master, "q", 1) == 1);
    } else if (key && key[0]) {
        CHECK(write(master, key, strlen(key)) == (ssize_t)strlen(key));
    } else if (sig < 0 && server_pid > 0) {
        /* states flow for a while, then the server dies under the bridge */
        read_until(master, &o, NULL, 0.8);
        kill(server_pid, -sig);
        waitpid(server_pid, NULL, 0);
        server_pid = 0;
    } else if (sig && pid > 0) {
        kill((pid_t)pid, sig);
    }
    const char *end = read_until(master, &o, "END exit=", 10);
    char want[96];
    snprintf(want, sizeof want, "END exit=%d canon=1 echo=1 nonblock=0", want_exit);
    int ok = end && !strncmp(end, want, strlen(want));
    if (!ok) fprintf(stderr, "%s: %.60s (want %s)\n", name, end ? end : "no end seen", want);
    CHECK(ok);
    if (!end && pid > 0) kill((pid_t)pid, SIGKILL);
    int st;
    waitpid(sh, &st, 0);
    close(master);
    if (ok && stopped_ok) printf("  %s: terminal restored (exit %d)\n", name, want_exit);
}

/* bhlsim serve on a free loopback port (it says which on stderr): "127.0.0.1:PORT" in to */
static int start_server(char *to, size_t n)
{
    int fd[2];
    if (pipe(fd) != 0) return 0;
    pid_t pid = fork();
    if (pid == 0) {
        dup2(fd[1], 2);
        close(fd[0]);
        close(fd[1]);
        int null = open("/dev/null", O_RDWR);
        if (null >= 0) dup2(null, 0), dup2(null, 1);
        char *argv[] = {(char *)bhlsim, "serve", "--port", "0", "--duration", "60", NULL};
        execv(bhlsim, argv);
        _exit(127);
    }
    close(fd[1]);
    server_pid = pid;
    char buf[4096];
    size_t len = 0;
    for (int i = 0; i < 500 && len + 1 < sizeof buf; i++) {
        struct pollfd p = {fd[0], POLLIN, 0};
        if (poll(&p, 1, 20) <= 0) continue;
        ssize_t r = read(fd[0], buf + len, sizeof buf - 1 - len);
        if (r <= 0) break;
        len += (size_t)r;
        buf[len] = 0;
        const char *at = strstr(buf, " on udp ");
        int port = 0;
        if (at && sscanf(at, " on udp %*[0-9.]:%d,", &port) == 1 && port > 0) {
            snprintf(to, n, "127.0.0.1:%d", port);
            /* the rest of its log goes nowhere: a full pipe must not stall the server */
            if (fork() == 0) {
                while (read(fd[0], buf, sizeof buf) > 0) {
                }
                _exit(0);
            }
            close(fd[0]);
            return 1;
        }
    }
    buf[len] = 0;
    fprintf(stderr, "serve did not start: %s\n", buf);
    CHECK(0);
    close(fd[0]);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_keyboard_tty BHLSIM\n");
        return 2;
    }
    bhlsim = argv[1];
    /* a "server" that swallows the input datagrams (never answers) */
    int s = socket(AF_INET, SOCK_DGRAM, 0);
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t al = sizeof a;
    CHECK(bind(s, (struct sockaddr *)&a, sizeof a) == 0);
    CHECK(getsockname(s, (struct sockaddr *)&a, &al) == 0);
    char to[64];
    snprintf(to, sizeof to, "127.0.0.1:%d", ntohs(a.sin_port));
    /* the error path after the keyboard is open: the server cannot be reached (a UDP socket
     * cannot connect to the broadcast address without SO_BROADCAST: EACCES) */
    const char *unreachable = "255.255.255.255:7770";
    one_case("q", to, "q", 0, 0);
    one_case("^C", to, "\x03", 0, 0);
    one_case("^\\", to, "\x1c", 0, 0);
    one_case("^Z, fg, q", to, "\x1a", 0, 0);
    one_case("SIGHUP", to, NULL, SIGHUP, 0);
    one_case("SIGTERM", to, NULL, SIGTERM, 0);
    one_case("error (server unreachable)", unreachable, "", 0, 4);
    /* a real server, killed while the bridge drives it: exit 4, the terminal back */
    char real[64];
    if (start_server(real, sizeof real)) one_case("server gone (SIGKILL)", real, NULL, -SIGKILL, 4);
    if (server_pid > 0) {
        kill(server_pid, SIGKILL);
        waitpid(server_pid, NULL, 0);
    }
    close(s);
    return CHECK_DONE();
}
