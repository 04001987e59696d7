/* Minimal test harness shared by every test executable: CHECK-style assertions that count, and a
 * closing line "N passed, N failed" that CI reads. Header only. */
#ifndef TORSIO_CHECK_H
#define TORSIO_CHECK_H

#include <math.h>
#include <stdio.h>

static int check_passed, check_failed;

#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        if (cond) {                                                                                \
            check_passed++;                                                                        \
        } else {                                                                                   \
            check_failed++;                                                                        \
            fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);                        \
            fprintf(stderr, __VA_ARGS__);                                                          \
            fputc('\n', stderr);                                                                   \
        }                                                                                          \
    } while (0)

/* |got - want| <= rel * |want| */
#define CHECK_REL(got, want, rel, what)                                                            \
    do {                                                                                           \
        double g_ = (got), w_ = (want);                                                            \
        CHECK(fabs(g_ - w_) <= (rel)*fabs(w_), "%s: got %.6g, want %.6g within %.3g%%", what, g_,  \
              w_, 100.0 * (rel));                                                                  \
    } while (0)

#define CHECK_NEAR(got, want, tol, what)                                                           \
    do {                                                                                           \
        double g_ = (got), w_ = (want);                                                            \
        CHECK(fabs(g_ - w_) <= (tol), "%s: got %.6g, want %.6g +- %.3g", what, g_, w_,             \
              (double)(tol));                                                                      \
    } while (0)

static inline int check_report(void)
{
    printf("%d passed, %d failed\n", check_passed, check_failed);
    return check_failed ? 1 : 0;
}

#endif
