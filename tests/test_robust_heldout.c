/* test_robust_heldout.c — the noise-robust K estimator on its held-out set (tests/robust_matrix.h:
 * all of N2_2011-03-09 and the window at frame 12000 of the three development recordings, not
 * looked at while the estimator was developed). The same requirements as on the development set
 * (test_robust.c): every value it returns within 10 % of the true K, noise-free never worse than
 * the reference objective by more than 2 percentage points, the 95 % interval covering K in at
 * least 90 % of the noisy cases. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "robust_matrix.h"
#include "testutil.h"

#if defined(__SANITIZE_ADDRESS__)
#define QUICK 1
#else
#define QUICK 0
#endif

static void t_heldout_set(void **state) {
    (void)state;
    rm_case *c = NULL;
    int n = rm_run(1, QUICK, &c);
    if (n < 0) {
        print_message("SKIP: shared data 'eigenworms/' is absent (../shared/data)\n");
        skip();
    }
    if (QUICK) print_message("SKIP (sanitizer build): the reduced matrix only; the release build runs all of it\n");
    assert_int_equal(rm_check(c, n, "held-out set", QUICK ? 0.5 : 0.7, NULL, NULL, NULL), 0);
    assert_true(n == (QUICK ? 24 : 144));
    free(c);
}

int main(void) {
    const struct CMUnitTest tests[] = {cmocka_unit_test(t_heldout_set)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
