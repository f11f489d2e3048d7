/* check_extern.h: the counters of check.h, for helpers compiled apart from a test's main */
#ifndef BHL_TESTS_CHECK_EXTERN_H
#define BHL_TESTS_CHECK_EXTERN_H
extern int check_failures, check_count;
#endif
