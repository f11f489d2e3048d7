/* client.c: a UDP client of a bhlsim server (see net.h): input out, state in */
#include "bhl/net.h"

#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

struct bhl_client {
    int fd;
    uint32_t id;
    uint32_t seq;
    unsigned long dropped;
    uint8_t buf[2048];
};

/* a non-zero client id from the system's random source (the clock if it has none) */
static uint32_t random_id(void)
{
    uint32_t id = 0;
    if (getrandom(&id, sizeof id, GRND_NONBLOCK) != (ssize_t)sizeof id) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        id = (uint32_t)ts.tv_nsec ^ (uint32_t)getpid() << 16;
    }
    return id ? id : 1;
}

bhl_client *bhl_client_open(const char *host, int port, char *err, size_t errlen)
{
    struct addrinfo hints, *res = NULL;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_DGRAM;
    hints.ai_flags = AI_NUMERICHOST | AI_NUMERICSERV;
    char ps[16];
    snprintf(ps, sizeof ps, "%d", port);
    int rc = port > 0 && port <= 65535 ? getaddrinfo(host, ps, &hints, &res) : EAI_SERVICE;
    if (rc != 0 || !res) {
        snprintf(err, errlen, "server address \"%s\" port %d: %s", host, port,
                 port > 0 && port <= 65535 ? gai_strerror(rc) : "port must be 1..65535");
        return NULL;
    }
    bhl_client *c = calloc(1, sizeof *c);
    if (!c) {
        snprintf(err, errlen, "client: out of memory");
        freeaddrinfo(res);
        return NULL;
    }
    c->fd = socket(res->ai_family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    /* connected: send() goes to the server and only its datagrams are received */
    if (c->fd < 0 || connect(c->fd, res->ai_addr, res->ai_addrlen) != 0) {
        snprintf(err, errlen, "cannot reach %s port %d: %s", host, port, strerror(errno));
        freeaddrinfo(res);
        bhl_client_close(c);
        return NULL;
    }
    freeaddrinfo(res);
    c->id = random_id();
    return c;
}

void bhl_client_close(bhl_client *c)
{
    if (!c) return;
    if (c->fd >= 0) close(c->fd);
    free(c);
}

uint32_t bhl_client_id(const bhl_client *c)
{
    return c->id;
}

int bhl_client_send_raw(bhl_client *c, const void *buf, size_t len)
{
    ssize_t k = send(c->fd, buf, len, 0);
    return k == (ssize_t)len ? BHL_OK : BHL_EIO;
}

int bhl_client_send_msg(bhl_client *c, const bhl_input_msg *in)
{
    uint8_t b[BHL_NET_INPUT_SIZE];
    bhl_net_encode_input(in, b);
    return bhl_client_send_raw(c, b, sizeof b);
}

int bhl_client_send(bhl_client *c, double lift, double bucket, double throttle, uint32_t buttons)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    bhl_input_msg m;
    m.client_id = c->id;
    m.seq = ++c->seq;
    m.client_time = (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
    m.lift = lift;
    m.bucket = bucket;
    m.throttle = throttle;
    m.buttons = buttons;
    return bhl_client_send_msg(c, &m);
}

int bhl_client_recv(bhl_client *c, bhl_state_msg *st, double timeout_s)
{
    struct timespec t0;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (;;) {
        struct timespec t;
        clock_gettime(CLOCK_MONOTONIC, &t);
        double left =
            timeout_s - ((double)(t.tv_sec - t0.tv_sec) + 1e-9 * (double)(t.tv_nsec - t0.tv_nsec));
        int ms = left > 0 ? (int)(left * 1000.0 + 0.999) : 0;
        struct pollfd p = {c->fd, POLLIN, 0};
        int r = poll(&p, 1, ms);
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) return -1;
        if (r == 0) return 0;
        ssize_t k = recv(c->fd, c->buf, sizeof c->buf, MSG_DONTWAIT | MSG_TRUNC);
        if (k < 0) {
            /* ECONNREFUSED: nobody at the server's port (yet); keep waiting */
            if (errno == EAGAIN || errno == EINTR || errno == ECONNREFUSED) continue;
            return -1;
        }
        size_t len = (size_t)k < sizeof c->buf ? (size_t)k : sizeof c->buf;
        if (bhl_net_decode_state(c->buf, len, st) == BHL_DROP_NONE) return 1;
        c->dropped++;
    }
}

unsigned long bhl_client_dropped(const bhl_client *c)
{
    return c->dropped;
}
