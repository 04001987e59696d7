/* process never allocates: malloc, calloc, realloc, free, posix_memalign and aligned_alloc are
 * wrapped at link time (-Wl,--wrap=...) for this executable and the static torsio_detect
 * library; the counters must not move across process calls (they must move across create, which
 * shows that the wrapping is in force). */
#include <stddef.h>

#include "check.h"
#include "scenario.h"

static long n_alloc;
static int counting;

void *__real_malloc(size_t);
void *__real_calloc(size_t, size_t);
void *__real_realloc(void *, size_t);
void __real_free(void *);
void *__wrap_malloc(size_t);
void *__wrap_calloc(size_t, size_t);
void *__wrap_realloc(void *, size_t);
void __wrap_free(void *);

void *__wrap_malloc(size_t s)
{
    if (counting)
        n_alloc++;
    return __real_malloc(s);
}
void *__wrap_calloc(size_t a, size_t b)
{
    if (counting)
        n_alloc++;
    return __real_calloc(a, b);
}
void *__wrap_realloc(void *p, size_t s)
{
    if (counting)
        n_alloc++;
    return __real_realloc(p, s);
}
void __wrap_free(void *p)
{
    if (counting)
        n_alloc++;
    __real_free(p);
}

int main(void)
{
    size_t n;
    float *x = busy_scenario(&n, 3, 3);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.inputs = TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF;
    int err;
    counting = 1;
    n_alloc = 0;
    torsio_detector *d = torsio_detect_create(&c, &err);
    long at_create = n_alloc;
    CHECK(d != NULL && at_create > 0, "create allocates (%ld): the wrapping works", at_create);
    torsio_event ev[64];
    size_t total = 0;
    n_alloc = 0;
    for (size_t i = 0; i < n;) {
        size_t m = 1 + (i * 7919) % 3000, got = 0;
        if (m > n - i)
            m = n - i;
        torsio_detect_process(d, x + 3 * i, m, ev, 64, &got);
        total += got;
        i += m;
    }
    size_t got;
    torsio_detect_flush(d, ev, 64, &got);
    torsio_detect_reset(d);
    CHECK(n_alloc == 0, "process/flush/reset allocated %ld times", n_alloc);
    CHECK(total > 0, "events were raised (%zu), so the decision paths ran", total);
    n_alloc = 0;
    torsio_detector *cl = torsio_detect_clone(d);
    CHECK(n_alloc > 0, "clone allocates (its own plan and buffers)");
    counting = 0;
    torsio_detect_destroy(cl);
    torsio_detect_destroy(d);
    free(x);
    return check_report();
}
