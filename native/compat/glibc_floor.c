/* SPDX-License-Identifier: GPL-3.0-or-later
 *
 * The glibc floor of _strata.abi3.so: Blender's own, GLIBC_2.28 (RHEL/Rocky 8), although the
 * module is built on a newer glibc. The link wraps (-Wl,--wrap=NAME, CMakeLists.txt) the few
 * references that the build machine's headers bind to versions newer than 2.28, and each
 * __wrap_NAME below calls the oldest version of the same function that every glibc from 2.28
 * has, or does the same work with such functions. tests/python/test_self_contained.py checks
 * the floor with objdump -T; a new reference above it fails there and gets a wrapper here.
 *
 * Only the module is wrapped: the C++ tests and the sanitizer build link the newest versions.
 */

#define _GNU_SOURCE
#include <errno.h>
#include <pthread.h>
#include <sys/stat.h>
#include <time.h>

#define STRATA_HIDDEN __attribute__((visibility("hidden")))

/* libm: the 2.29 (exp, log, pow) and 2.35 (hypot) versions are new implementations without the
 * SVID error wrapper; the 2.2.5 versions give the same values and also set errno */
double strata_compat_log(double);
double strata_compat_pow(double, double);
double strata_compat_hypot(double, double);
__asm__(".symver strata_compat_log, log@GLIBC_2.2.5");
__asm__(".symver strata_compat_pow, pow@GLIBC_2.2.5");
__asm__(".symver strata_compat_hypot, hypot@GLIBC_2.2.5");

STRATA_HIDDEN double __wrap_log(double x) { return strata_compat_log(x); }
STRATA_HIDDEN double __wrap_pow(double x, double y) { return strata_compat_pow(x, y); }
STRATA_HIDDEN double __wrap_hypot(double x, double y) { return strata_compat_hypot(x, y); }

/* stat became a symbol of its own in 2.33; before, <sys/stat.h> called __xstat with the
 * structure's version (1 on x86-64), which every glibc still exports */
int strata_compat_xstat(int version, const char* path, struct stat* result);
__asm__(".symver strata_compat_xstat, __xstat@GLIBC_2.2.5");

STRATA_HIDDEN int __wrap_stat(const char* path, struct stat* result) { return strata_compat_xstat(1, path, result); }

/* std::condition_variable waits on the steady clock with pthread_cond_clockwait (2.30, and
 * 2.34 once libpthread moved into libc); the same wait on the system clock, as libstdc++ does
 * where the function is missing: the deadline moved by the clocks' present difference */
STRATA_HIDDEN int __wrap_pthread_cond_clockwait(pthread_cond_t* cond, pthread_mutex_t* mutex, clockid_t clock,
                                                const struct timespec* deadline) {
  if (clock == CLOCK_REALTIME) return pthread_cond_timedwait(cond, mutex, deadline);
  if (clock != CLOCK_MONOTONIC) return EINVAL;
  struct timespec steady, system;
  clock_gettime(CLOCK_MONOTONIC, &steady);
  clock_gettime(CLOCK_REALTIME, &system);
  long long nanoseconds = (long long)(deadline->tv_sec - steady.tv_sec) * 1000000000LL +
                          (deadline->tv_nsec - steady.tv_nsec) + system.tv_nsec;
  struct timespec moved;
  moved.tv_sec = system.tv_sec + (time_t)(nanoseconds / 1000000000LL);
  moved.tv_nsec = (long)(nanoseconds % 1000000000LL);
  if (moved.tv_nsec < 0) {
    moved.tv_nsec += 1000000000L;
    moved.tv_sec -= 1;
  }
  return pthread_cond_timedwait(cond, mutex, &moved);
}

/* libstdc++'s headers (GCC 11+) read glibc's __libc_single_threaded (2.32) to skip atomic
 * reference counts in a process with one thread; the module's own copy says "maybe more than
 * one", which is always true inside Blender and always safe */
STRATA_HIDDEN char __wrap___libc_single_threaded = 0;
