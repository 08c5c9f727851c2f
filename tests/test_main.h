/* Shared boilerplate for cmocka test drivers: argv[1], if given, is a glob that selects which
 * tests run (flashrom's tests/tests.c does the same). */
#ifndef MURAL_TESTS_TEST_MAIN_H
#define MURAL_TESTS_TEST_MAIN_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

/* Skips the current cmocka test and says why: prints "SKIP: reason" (which
 * scripts/run-tests.sh counts and shows) then calls cmocka's skip().  A test never skips
 * silently. */
#define MURAL_SKIP(...)                                                      \
    do {                                                                     \
        print_message("SKIP: " __VA_ARGS__);                                 \
        print_message("\n");                                                 \
        skip();                                                              \
    } while (0)

#define MURAL_TEST_MAIN(group_name, tests)                                   \
    int main(int argc, char **argv)                                          \
    {                                                                        \
        if (argc > 1) cmocka_set_test_filter(argv[1]);                       \
        return cmocka_run_group_tests_name(group_name, tests, NULL, NULL);   \
    }

#endif
