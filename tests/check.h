/* check.h: the project's minimal test macros.  A test program runs its checks, prints one
 * line per failure (file:line, the expression and the values) and exits non-zero if any
 * failed. */
#ifndef BHL_TESTS_CHECK_H
#define BHL_TESTS_CHECK_H

#include <math.h>
#include <stdio.h>
#include <string.h>

/* one test program includes this header in one file (its main); helpers compiled apart use
 * tests/common/check_extern.h */
int check_failures = 0;
int check_count = 0;

#define CHECK(cond)                                                                                \
    do {                                                                                           \
        check_count++;                                                                             \
        if (!(cond)) {                                                                             \
            check_failures++;                                                                      \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);               \
        }                                                                                          \
    } while (0)

/* |a - b| <= tol */
#define CHECK_NEAR(a, b, tol)                                                                      \
    do {                                                                                           \
        double check_a_ = (a), check_b_ = (b), check_t_ = (tol);                                   \
        check_count++;                                                                             \
        if (!(fabs(check_a_ - check_b_) <= check_t_)) {                                            \
            check_failures++;                                                                      \
            fprintf(stderr, "%s:%d: CHECK_NEAR failed: %s = %.10g, %s = %.10g, tol %.3g\n",        \
                    __FILE__, __LINE__, #a, check_a_, #b, check_b_, check_t_);                     \
        }                                                                                          \
    } while (0)

/* |a - b| <= rel * |b| */
#define CHECK_REL(a, b, rel)                                                                       \
    do {                                                                                           \
        double check_a_ = (a), check_b_ = (b), check_r_ = (rel);                                   \
        check_count++;                                                                             \
        if (!(fabs(check_a_ - check_b_) <= check_r_ * fabs(check_b_))) {                           \
            check_failures++;                                                                      \
            fprintf(stderr,                                                                        \
                    "%s:%d: CHECK_REL failed: %s = %.10g, %s = %.10g, rel %.3g (is %.3g)\n",       \
                    __FILE__, __LINE__, #a, check_a_, #b, check_b_, check_r_,                      \
                    fabs(check_a_ - check_b_) / fabs(check_b_));                                   \
        }                                                                                          \
    } while (0)

/* lo <= a <= hi */
#define CHECK_RANGE(a, lo, hi)                                                                     \
    do {                                                                                           \
        double check_a_ = (a);                                                                     \
        check_count++;                                                                             \
        if (!(check_a_ >= (lo) && check_a_ <= (hi))) {                                             \
            check_failures++;                                                                      \
            fprintf(stderr, "%s:%d: CHECK_RANGE failed: %s = %.10g not in [%g, %g]\n", __FILE__,   \
                    __LINE__, #a, check_a_, (double)(lo), (double)(hi));                           \
        }                                                                                          \
    } while (0)

#define CHECK_STREQ(a, b)                                                                          \
    do {                                                                                           \
        const char *check_a_ = (a), *check_b_ = (b);                                               \
        check_count++;                                                                             \
        if (strcmp(check_a_, check_b_) != 0) {                                                     \
            check_failures++;                                                                      \
            fprintf(stderr, "%s:%d: CHECK_STREQ failed:\n  got:      %s\n  expected: %s\n",        \
                    __FILE__, __LINE__, check_a_, check_b_);                                       \
        }                                                                                          \
    } while (0)

/* the exit status of a test program */
#define CHECK_DONE()                                                                               \
    (fprintf(stderr, "%d checks, %d failed\n", check_count, check_failures), check_failures ? 1 : 0)

#endif
