/* torsio_phase_process never allocates, acquisitions (FFTW's execute) included. malloc, calloc,
 * realloc, free, aligned_alloc and posix_memalign are defined here, so that the static library and
 * every shared library (FFTW) bind to these counting versions, which forward to glibc's __libc_*
 * entry points. The counter must move across create (the net is in place) and not across
 * process (three acquisitions: the start, after a 0.3 s gap, after a second one), reset and
 * get_stats. Not under AddressSanitizer, which owns malloc itself. */
#include "check.h"

#if defined(__SANITIZE_ADDRESS__)
int main(void)
{
    printf("SKIP under AddressSanitizer (it replaces malloc)\n");
    return check_report();
}
#else
#include "phase_synth.h"
#include "torsio/phase.h"

#include <stddef.h>
#include <stdlib.h>
#include <string.h>

static long n_calls;
static int counting;

void *__libc_malloc(size_t);
void *__libc_calloc(size_t, size_t);
void *__libc_realloc(void *, size_t);
void __libc_free(void *);
void *__libc_memalign(size_t, size_t);

void *malloc(size_t s)
{
    n_calls += counting;
    return __libc_malloc(s);
}
void *calloc(size_t a, size_t b)
{
    n_calls += counting;
    return __libc_calloc(a, b);
}
void *realloc(void *p, size_t s)
{
    n_calls += counting;
    return __libc_realloc(p, s);
}
void free(void *p)
{
    n_calls += counting;
    __libc_free(p);
}
void *aligned_alloc(size_t a, size_t s)
{
    n_calls += counting;
    return __libc_memalign(a, s);
}
int posix_memalign(void **p, size_t a, size_t s)
{
    n_calls += counting;
    *p = __libc_memalign(a, s);
    return *p ? 0 : 12; /* ENOMEM */
}

#define FS 5000.0
#define N  15000 /* 3 s */

static float abc[N * 3], dq[N * 2], f1[N];

int main(void)
{
    psynth ps = {17};
    for (long k = 0; k < N; k++)
        ps_frame(&ps, 2.0 * M_PI * 30.0 * (double)k / FS, 1, 320.0, 860.0, 0.5, 3, abc + 3 * k);
    for (long k = 5000; k < 6500; k++)
        abc[3 * k] = NAN; /* 0.3 s gaps: the transform acquires again after each */
    for (long k = 10000; k < 11500; k++)
        abc[3 * k + 1] = NAN;
    torsio_phase_config c;
    torsio_phase_config_default(&c);
    c.sample_rate = FS;
    counting = 1;
    torsio_phase *p = torsio_phase_create(&c, NULL);
    long at_create = n_calls;
    CHECK(p != NULL && at_create > 0, "create allocates (%ld calls): the net is in place",
          at_create);
    n_calls = 0;
    for (long k = 0; k < N; k += 333)
        torsio_phase_process(p, abc + 3 * k, (size_t)(N - k < 333 ? N - k : 333), dq + 2 * k,
                             f1 + k);
    torsio_phase_stats st;
    torsio_phase_get_stats(p, &st);
    torsio_phase_reset(p);
    torsio_phase_process(p, abc, N, dq, NULL);
    long in_process = n_calls;
    counting = 0;
    printf("create: %ld allocator calls; process (%llu acquisitions), reset, stats: %ld\n",
           at_create, (unsigned long long)st.acquisitions, in_process);
    CHECK(st.acquisitions == 3, "three acquisitions, got %llu",
          (unsigned long long)st.acquisitions);
    CHECK(in_process == 0, "process/reset/stats made %ld allocator calls", in_process);
    torsio_phase_destroy(p);
    return check_report();
}
#endif
