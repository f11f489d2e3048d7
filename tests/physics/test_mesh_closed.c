/* test_mesh_closed: every mesh in assets/stl is a closed, consistently wound surface.
 *
 * A closed, consistently wound surface walks every edge once each way: the neighbouring triangle
 * walks a->b as b->a.  A mesh assembled from closed solids (an eye, a cap and a tube) may share
 * edges between the solids, so the rule checked is count(a->b) = count(b->a) for every edge.  Vertices are compared by their
 * exact 32-bit float bits, as the STL stores them: a revolved mesh whose last segment ends at
 * sin(2 pi) = -2.4e-16 instead of at the first segment's 0 leaves its seam open even though it
 * looks closed, and the mass properties and normals along the seam are then those of an open
 * surface.  Usage: test_mesh_closed FILE.stl...  (binary STL, as tools/meshgen writes). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    uint32_t a[3], b[3]; /* float bits of the edge's two vertices, in walking order */
} edge;

static int vcmp(const uint32_t *x, const uint32_t *y)
{
    for (int k = 0; k < 3; k++)
        if (x[k] != y[k]) return x[k] < y[k] ? -1 : 1;
    return 0;
}

static int ecmp(const void *p, const void *q)
{
    const edge *e = p, *f = q;
    int c = vcmp(e->a, f->a);
    return c ? c : vcmp(e->b, f->b);
}

/* the number of directed edges not matched one for one by the reverse edge, or -1 */
static long open_edges(const char *path, long *ntri)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "%s: cannot open\n", path);
        return -1;
    }
    unsigned char head[84];
    if (fread(head, 1, 84, f) != 84) {
        fprintf(stderr, "%s: shorter than an STL header\n", path);
        fclose(f);
        return -1;
    }
    uint32_t n = (uint32_t)head[80] | (uint32_t)head[81] << 8 | (uint32_t)head[82] << 16 |
                 (uint32_t)head[83] << 24;
    if (n == 0 || n > 10000000u) {
        fprintf(stderr, "%s: %u triangles\n", path, n);
        fclose(f);
        return -1;
    }
    edge *e = malloc(sizeof *e * 3 * (size_t)n);
    if (!e) {
        fclose(f);
        return -1;
    }
    for (uint32_t t = 0; t < n; t++) {
        unsigned char rec[50];
        if (fread(rec, 1, 50, f) != 50) {
            fprintf(stderr, "%s: truncated at triangle %u\n", path, t);
            free(e);
            fclose(f);
            return -1;
        }
        uint32_t v[3][3];
        for (int i = 0; i < 3; i++)
            for (int k = 0; k < 3; k++) {
                const unsigned char *p = rec + 12 + 12 * i + 4 * k;
                v[i][k] = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 |
                          (uint32_t)p[3] << 24;
            }
        for (int i = 0; i < 3; i++) {
            edge *x = &e[3 * (size_t)t + i];
            memcpy(x->a, v[i], sizeof x->a);
            memcpy(x->b, v[(i + 1) % 3], sizeof x->b);
        }
    }
    fclose(f);
    size_t m = 3 * (size_t)n;
    qsort(e, m, sizeof *e, ecmp);
    /* count(a->b) must equal count(b->a) for every edge: a union of closed solids (a cylinder's
     * cap abutting its tube) shares edges between its parts, each part closed on its own */
    long bad = 0;
    for (size_t i = 0; i < m;) {
        size_t j = i + 1;
        while (j < m && ecmp(&e[i], &e[j]) == 0) j++;
        edge r;
        memcpy(r.a, e[i].b, sizeof r.a);
        memcpy(r.b, e[i].a, sizeof r.b);
        size_t lo = 0, hi = m; /* first index not below r */
        while (lo < hi) {
            size_t mid = lo + (hi - lo) / 2;
            if (ecmp(&e[mid], &r) < 0) lo = mid + 1;
            else hi = mid;
        }
        size_t k = lo;
        while (k < m && ecmp(&e[k], &r) == 0) k++;
        if (k - lo != j - i) bad += (long)(j - i);
        i = j;
    }
    free(e);
    *ntri = (long)n;
    return bad;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_mesh_closed FILE.stl...\n");
        return 2;
    }
    int fails = 0;
    for (int i = 1; i < argc; i++) {
        long ntri = 0, bad = open_edges(argv[i], &ntri);
        if (bad != 0) {
            fprintf(stderr, "FAIL %s: %ld edges without their reverse (of %ld)\n", argv[i], bad,
                    3 * ntri);
            fails++;
        } else {
            printf("ok   %s: %ld triangles, every edge matched by its reverse\n", argv[i], ntri);
        }
    }
    return fails ? 1 : 0;
}
