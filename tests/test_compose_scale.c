/* Compositing at scale (issue 14 item 8): every strategy with P = 16, 37 and 64 ranks over
 * the in-process communicator, both operators, a shuffled visibility order and a root that
 * is not rank 0, against the per-pixel definition of tests/compose_fixture.h.  P = 37 is
 * prime (binary swap's fold of the ranks past the largest power of two, direct send's
 * uneven bands); 64 gives bands of under one row on the 29-row frame. */
#include "render/compose/compose.h"

#include "core/err.h"
#include "core/image.h"
#include "net/comm.h"
#include "net/comm_local.h"

#include <stdio.h>
#include <string.h>

#include "tests/test_main.h"
#include "tests/compose_fixture.h"

#define BIGP 64

typedef struct sjob {
    const comp_strategy *s;
    comp_params          p;
    image               *pieces;
    image                out[BIGP];
    comp_stats           st[BIGP];
    mural_error          err[BIGP];
} sjob;

static sjob *cur;

static int body(comm *c, void *arg)
{
    (void)arg;
    int r = comm_rank(c);
    return comp_run(cur->s, c, &cur->p, &cur->pieces[r], &cur->out[r], &cur->st[r],
                    &cur->err[r]);
}

static void test_many_ranks(void **state)
{
    (void)state;
    static sjob j;
    static image pieces[BIGP];
    const int ps[] = { 16, 37, 64 };
    for (int si = 0; si < comp_strategy_count(); si++) {
        const comp_strategy *s = comp_strategy_at(si);
        for (size_t pi = 0; pi < sizeof ps / sizeof *ps; pi++) {
            int P = ps[pi];
            for (int op = COMP_DEPTH; op <= COMP_OVER; op++) {
                rng = (unsigned)(7000 + 100 * si + 10 * P + op);
                int order[BIGP];
                for (int i = 0; i < P; i++) order[i] = i;
                for (int i = P - 1; i > 0; i--) {
                    int k = (int)(next_rand() % (unsigned)(i + 1)), t = order[i];
                    order[i] = order[k];
                    order[k] = t;
                }
                for (int r = 0; r < P; r++) make_piece(&pieces[r], op, r);
                memset(&j, 0, sizeof j);
                j.s = s;
                j.pieces = pieces;
                j.p = (comp_params){ op, W, H, P / 3, order, 100, 0, 0,
                                     pi % 2 ? COMP_WIRE_RAW : COMP_WIRE_RLE, 0, 0 };
                comm_local_world *w;
                assert_int_equal(comm_local_create(P, 20.0, &w), 0);
                cur = &j;
                int rcs[BIGP];
                assert_int_equal(comm_local_run(w, body, NULL, rcs), 0);
                comm_local_destroy(w);
                long sent = 0;
                for (int r = 0; r < P; r++) {
                    if (rcs[r]) fail_msg("%s P=%d op=%d rank %d: %s", s->name, P, op, r,
                                         err_text(&j.err[r], rcs[r]));
                    if (r != j.p.root) assert_int_equal(j.out[r].width, 0);
                    sent += (long)j.st[r].msgs_sent;
                }
                image want;
                expected(op, pieces, P, order, &want);
                const image *got = &j.out[j.p.root];
                assert_int_equal(got->width, W);
                assert_int_equal(got->height, H);
                double d = max_diff(got, &want, op);
                if (d > (op == COMP_DEPTH ? 0.0 : 1e-6))
                    fail_msg("%s P=%d op=%d: max difference %g", s->name, P, op, d);
                print_message("%-6s P=%2d %s: %ld messages, matches\n", s->name, P,
                              op == COMP_DEPTH ? "depth" : "over ", sent);
                assert_true(sent >= P - 1);      /* every rank's piece reached the frame */
                image_fini(&want);
                for (int r = 0; r < P; r++) {
                    image_fini(&j.out[r]);
                    image_fini(&pieces[r]);
                }
            }
        }
    }
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_many_ranks),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("compose_scale", tests, NULL, NULL);
}
