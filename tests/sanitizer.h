/*
 * sanitizer.h - which sanitizer this test (and so the server it runs, built
 * with the same flags) is built with.  RSS and page-fault checks are made in
 * plain builds only: ASan's and TSan's shadow memory and ASan's quarantine
 * of freed blocks change both.
 *   TEST_UNDER_ASAN       AddressSanitizer (server/sched/warm_cache.c then
 *                         backs its blocks with malloc)
 *   TEST_UNDER_SANITIZER  ASan or TSan
 */
#ifndef MECANUM_TEST_SANITIZER_H
#define MECANUM_TEST_SANITIZER_H

#if defined(__SANITIZE_ADDRESS__)
#define TEST_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define TEST_UNDER_ASAN 1
#endif
#endif
#ifndef TEST_UNDER_ASAN
#define TEST_UNDER_ASAN 0
#endif

#if defined(__SANITIZE_THREAD__)
#define TEST_UNDER_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define TEST_UNDER_TSAN 1
#endif
#endif
#ifndef TEST_UNDER_TSAN
#define TEST_UNDER_TSAN 0
#endif

#define TEST_UNDER_SANITIZER (TEST_UNDER_ASAN || TEST_UNDER_TSAN)

#endif
