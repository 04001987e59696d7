/* process never allocates. Two nets: (1) malloc, calloc, realloc, free and aligned_alloc are
 * wrapped at link time (-Wl,--wrap=...) for this executable and the static torsio_detect library;
 * (2) outside AddressSanitizer builds the same functions and posix_memalign are also defined
 * here, so that the dynamic linker binds every shared library's calls to them too (FFTW's
 * fftw_execute included), forwarding to glibc's __libc_* entry points. The counters must not move
 * across process, flush and reset calls; they must move across create, which shows that the nets
 * are in place. */
#include <stddef.h>

#include "check.h"
#include "scenario.h"

static long n_alloc, n_shared;
static int counting;

void *__real_malloc(size_t);
void *__real_calloc(size_t, size_t);
void *__real_realloc(void *, size_t);
void __real_free(void *);
void *__real_aligned_alloc(size_t, size_t);
void *__wrap_malloc(size_t);
void *__wrap_calloc(size_t, size_t);
void *__wrap_realloc(void *, size_t);
void __wrap_free(void *);
void *__wrap_aligned_alloc(size_t, size_t);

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
void *__wrap_aligned_alloc(size_t a, size_t s)
{
    if (counting)
        n_alloc++;
    return __real_aligned_alloc(a, s);
}

#if !defined(__SANITIZE_ADDRESS__)
#define NET2 1
void *__libc_malloc(size_t);
void *__libc_calloc(size_t, size_t);
void *__libc_realloc(void *, size_t);
void __libc_free(void *);
void *__libc_memalign(size_t, size_t);
int posix_memalign(void **p, size_t a, size_t s);

void *malloc(size_t s)
{
    if (counting)
        n_shared++;
    return __libc_malloc(s);
}
void *calloc(size_t a, size_t b)
{
    if (counting)
        n_shared++;
    return __libc_calloc(a, b);
}
void *realloc(void *p, size_t s)
{
    if (counting)
        n_shared++;
    return __libc_realloc(p, s);
}
void free(void *p)
{
    if (counting)
        n_shared++;
    __libc_free(p);
}
void *aligned_alloc(size_t a, size_t s)
{
    if (counting)
        n_shared++;
    return __libc_memalign(a, s);
}
int posix_memalign(void **p, size_t a, size_t s)
{
    if (counting)
        n_shared++;
    *p = __libc_memalign(a, s);
    return *p ? 0 : 12; /* ENOMEM */
}
#else
#define NET2 0
#endif

int main(void)
{
    size_t n;
    float *x = busy_scenario(&n, 3, 3);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.inputs = TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF;
    int err;
    counting = 1;
    n_alloc = n_shared = 0;
    torsio_detector *d = torsio_detect_create(&c, &err);
    long at_create = n_alloc, shared_create = n_shared;
    CHECK(d != NULL && at_create > 0, "create allocates (%ld): the wrapping works", at_create);
    if (NET2)
        CHECK(shared_create > at_create, "FFTW's allocations in create are seen too (%ld)",
              shared_create);
    torsio_event ev[64];
    size_t total = 0;
    n_alloc = n_shared = 0;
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
    CHECK(n_shared == 0, "process/flush/reset allocated %ld times (any library)", n_shared);
    printf("allocations: create %ld (%ld incl. shared libraries), process+flush+reset %ld (%ld); "
           "second net %s\n",
           at_create, shared_create, n_alloc, n_shared, NET2 ? "on" : "off (ASan)");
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
