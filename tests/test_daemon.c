/* The daemon's own defences (issue 11), each against a session handled in a forked child:
 * spawning many process groups and refusing many spawns leaks no descriptor; a task starts
 * with only 0, 1, 2 even when the daemon inherited more; a malformed SPAWN does not log the
 * previous request's program; the session's process group id stays reserved by a process of
 * the session while the session lives (so the final group kill cannot hit a reused id); the
 * program directory and file checks; the secret file opened without following symlinks or
 * blocking on a FIFO. */
#define _XOPEN_SOURCE 700   /* realpath */
#include "tests/daemon_harness.h"

#include <limits.h>
#include <sys/types.h>

#include "core/clock.h"

static char progdir[64];

static int setup(void **state)
{
    (void)state;
    dh_progdir(progdir, sizeof progdir);
    log_set_level(LOG_ERROR);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    dh_rmdir(progdir);
    return 0;
}

/* Finding 5: start() refused after 64 process groups and leaked 3 pipes per refusal. */
static void test_daemon_spawns_no_leak(void **state)
{
    (void)state;
    daemon_cfg cfg = dh_cfg(progdir);
    dh_sess s;
    dh_open(&s, &cfg);
    int32_t res[4];
    /* one task at a time, each reaped before the next: 80 groups in the old scheme */
    for (int i = 0; i < 80; i++) {
        assert_int_equal(dh_spawn(&s, "true", 1, res), 1);
        if (res[0] <= 0) fail_msg("spawn %d refused: %d", i, res[0]);
        dh_wait_exits(&s, i + 1);
    }
    int base = dh_count_fds(s.handler);
    static const char *bad[] = { "no-such-program", "../true", ".true", "sub/true", "" };
    for (int i = 0; i < 100; i++) {
        assert_int_equal(dh_spawn(&s, bad[i % 5], 2, res), 2);
        assert_true(res[0] < 0 && res[1] < 0);
    }
    const uint8_t junk[] = { 0xff, 0xff, 0xff, 0xf0, 'x' };   /* a name of 4 GiB */
    for (int i = 0; i < 20; i++) assert_int_equal(dh_spawn_raw(&s, junk, sizeof junk, res, 4), 0);
    assert_int_equal(dh_count_fds(s.handler), base);
    assert_int_equal(dh_spawn(&s, "true", 3, res), 3);
    for (int i = 0; i < 3; i++) assert_true(res[i] > 0);
    dh_wait_exits(&s, 83);
    assert_int_equal(dh_count_fds(s.handler), base);
    dh_close(&s);
}

/* Finding 5: descriptors the daemon inherited reached every task (now it has 0-2 and its key
 * pipe, 3, only). */
static void test_daemon_task_fds(void **state)
{
    (void)state;
    daemon_cfg cfg = dh_cfg(progdir);
    int inherited = open("/dev/null", O_RDONLY);   /* no O_CLOEXEC: as if murald inherited it */
    int high = fcntl(inherited, F_DUPFD, 40);
    assert_true(inherited >= 0 && high >= 40);
    dh_sess s;
    dh_open(&s, &cfg);
    close(inherited);
    close(high);
    int32_t pid;
    assert_int_equal(dh_spawn(&s, "sleeper", 1, &pid), 1);
    assert_true(pid > 0);
    char p[64], cmd[64] = "";
    snprintf(p, sizeof p, "/proc/%ld/cmdline", (long)pid);
    for (int i = 0; i < 400 && strcmp(cmd, "sleep"); i++) {   /* until the script exec'd sleep */
        FILE *f = fopen(p, "r");
        if (f) { size_t n = fread(cmd, 1, sizeof cmd - 1, f); cmd[n] = 0; fclose(f); }
        if (strcmp(cmd, "sleep")) clock_sleep(0.01);
    }
    assert_string_equal(cmd, "sleep");
    snprintf(p, sizeof p, "/proc/%ld/fd", (long)pid);
    DIR *d = opendir(p);
    assert_non_null(d);
    int seen = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        if (de->d_name[0] == '.') continue;
        int fd = atoi(de->d_name);
        if (fd > 3) fail_msg("task has descriptor %d open", fd);
        seen |= 1 << fd;
    }
    closedir(d);
    assert_int_equal(seen, 15);
    /* 3 is the key pipe (MURAL_KEYFD): a pipe holding the task's two keys and nothing else. */
    char kl[64], kt[64] = "";
    snprintf(kl, sizeof kl, "/proc/%ld/fd/3", (long)pid);
    assert_true(readlink(kl, kt, sizeof kt - 1) > 0);
    assert_true(!strncmp(kt, "pipe:", 5));
    int kfd = open(kl, O_RDONLY | O_NONBLOCK);
    assert_true(kfd >= 0);
    uint8_t keys[2 * SEAL_KEY + 1];
    assert_int_equal(read(kfd, keys, sizeof keys), 2 * SEAL_KEY);
    close(kfd);
    char link[64], target[256];
    snprintf(link, sizeof link, "/proc/%ld/fd/0", (long)pid);
    ssize_t n = readlink(link, target, sizeof target - 1);
    assert_true(n > 0);
    target[n] = 0;
    assert_string_equal(target, "/dev/null");
    dh_close(&s);   /* kills the sleeper */
    assert_int_equal(kill((pid_t)pid, 0), -1);
}

/* Finding 5: a SPAWN whose program name does not parse logged the previous request's name. */
static void test_daemon_malformed_spawn_log(void **state)
{
    (void)state;
    char logpath[] = "/tmp/mural-td-log-XXXXXX";
    int lf = mkstemp(logpath);
    assert_true(lf >= 0);
    dh_copy("/bin/true", progdir, "previous-name-x7", 0755);
    daemon_cfg cfg = dh_cfg(progdir);
    log_set_fd(lf);                  /* inherited by the handler */
    log_set_level(LOG_INFO);
    dh_sess s;
    dh_open(&s, &cfg);
    log_set_fd(2);
    log_set_level(LOG_ERROR);
    int32_t res[2];
    assert_int_equal(dh_spawn(&s, "previous-name-x7", 1, res), 1);
    assert_true(res[0] > 0);
    const uint8_t junk[] = { 0x00, 0x00, 0x01, 0x00, 'a', 'b' };   /* 256-byte name, 2 given */
    assert_int_equal(dh_spawn_raw(&s, junk, sizeof junk, res, 2), 0);
    dh_close(&s);
    char text[65536];
    ssize_t n = pread(lf, text, sizeof text - 1, 0);
    close(lf);
    unlink(logpath);
    assert_true(n > 0);
    text[n] = 0;
    if (strstr(text, "spawn of 'previous-name-x7' refused")) fail_msg("logged the previous name:\n%s", text);
    assert_non_null(strstr(text, "malformed spawn request"));
}

/* Finding 5: the group kill at the end must only reach ids the session still owns.  The
 * group's id is the pid of a process of the session that stays unreaped while the session
 * lives, so the system cannot hand the id to anyone else, even with no task alive. */
static void test_daemon_group_reserved(void **state)
{
    (void)state;
    daemon_cfg cfg = dh_cfg(progdir);
    dh_sess s;
    dh_open(&s, &cfg);
    int32_t pid;
    assert_int_equal(dh_spawn(&s, "sleeper", 1, &pid), 1);
    assert_true(pid > 0);
    long pg1 = 0, ppid = 0;
    assert_true(dh_stat((pid_t)pid, NULL, NULL, &pg1));
    assert_true(pg1 > 1);
    /* kill the task from outside and wait for its EXIT: nothing of the session runs now */
    assert_int_equal(kill((pid_t)pid, SIGKILL), 0);
    dh_wait_exits(&s, 1);
    char st = 0;
    assert_true(dh_stat((pid_t)pg1, &st, &ppid, NULL));   /* the id is still held ... */
    assert_int_equal(ppid, s.handler);                    /* ... by the session handler's child */
    int32_t pid2;
    assert_int_equal(dh_spawn(&s, "sleeper", 1, &pid2), 1);
    long pg2 = 0;
    assert_true(dh_stat((pid_t)pid2, NULL, NULL, &pg2));
    assert_int_equal(pg2, pg1);                            /* later tasks join the same group */
    dh_close(&s);
    assert_false(dh_stat((pid_t)pg1, NULL, NULL, NULL));   /* all gone with the session */
    assert_false(dh_stat((pid_t)pid2, NULL, NULL, NULL));
}

/* Finding 3: what murald accepts as its program directory and its programs. */
static void test_daemon_program_checks(void **state)
{
    (void)state;
    char dir[64], path[PATH_MAX], real[PATH_MAX], link[PATH_MAX + 64];
    mural_error e = { 0 };
    dh_progdir(dir, sizeof dir);
    assert_int_equal(daemon_progdir_check(dir, real, sizeof real, &e), 0);
    assert_int_equal(daemon_prog_resolve(dir, "true", path, sizeof path, &e), 0);
    snprintf(link, sizeof link, "%s/true", real);
    assert_string_equal(path, link);
    /* names */
    assert_int_equal(daemon_prog_resolve(dir, "../true", path, sizeof path, &e), MURAL_EINVAL);
    assert_int_equal(daemon_prog_resolve(dir, "missing", path, sizeof path, &e), MURAL_ENOENT);
    /* a group- or world-writable file or directory */
    snprintf(link, sizeof link, "%s/true", dir);
    chmod(link, 0775);
    assert_int_equal(daemon_prog_resolve(dir, "true", path, sizeof path, &e), MURAL_EAUTH);
    chmod(link, 0757);
    assert_int_equal(daemon_prog_resolve(dir, "true", path, sizeof path, &e), MURAL_EAUTH);
    chmod(link, 0755);
    chmod(dir, 0777);
    assert_int_equal(daemon_progdir_check(dir, real, sizeof real, &e), MURAL_EAUTH);
    assert_non_null(strstr(e.msg, "writable by group or others"));
    assert_int_equal(daemon_prog_resolve(dir, "true", path, sizeof path, &e), MURAL_EAUTH);
    chmod(dir, 01777);   /* sticky does not help: anyone can add files */
    assert_int_equal(daemon_progdir_check(dir, real, sizeof real, &e), MURAL_EAUTH);
    chmod(dir, 0755);
    /* not executable, not a regular file */
    dh_script(dir, "plain", "x\n", 0644);
    assert_int_equal(daemon_prog_resolve(dir, "plain", path, sizeof path, &e), MURAL_ENOENT);
    snprintf(link, sizeof link, "%s/sub", dir);
    mkdir(link, 0755);
    assert_int_equal(daemon_prog_resolve(dir, "sub", path, sizeof path, &e), MURAL_ENOENT);
    /* symlinks: inside the directory fine, leaving it refused */
    snprintf(link, sizeof link, "%s/alias", dir);
    assert_int_equal(symlink("true", link), 0);
    assert_int_equal(daemon_prog_resolve(dir, "alias", path, sizeof path, &e), 0);
    assert_non_null(strstr(path, "/true"));
    snprintf(link, sizeof link, "%s/sh", dir);
    assert_int_equal(symlink("/bin/sh", link), 0);
    assert_int_equal(daemon_prog_resolve(dir, "sh", path, sizeof path, &e), MURAL_EAUTH);
    assert_non_null(strstr(e.msg, "out of the program directory"));
    snprintf(link, sizeof link, "%s/up", dir);
    assert_int_equal(symlink("../", link), 0);
    assert_int_equal(daemon_prog_resolve(dir, "up", path, sizeof path, &e), MURAL_EAUTH);
    /* owned by another user: only root can make one */
    if (geteuid() == 0) {
        snprintf(link, sizeof link, "%s/true", dir);
        assert_int_equal(chown(link, 65534, 65534), 0);
        assert_int_equal(daemon_prog_resolve(dir, "true", path, sizeof path, &e), MURAL_EAUTH);
        assert_non_null(strstr(e.msg, "owned by another user"));
        assert_int_equal(chown(link, 0, 0), 0);
        assert_int_equal(chown(dir, 65534, 65534), 0);
        assert_int_equal(daemon_progdir_check(dir, real, sizeof real, &e), MURAL_EAUTH);
        assert_int_equal(chown(dir, 0, 0), 0);
    }
    /* the running program itself (murald, in the daemon) is never spawnable */
    char self[PATH_MAX];
    assert_non_null(realpath("/proc/self/exe", self));
    char *slash = strrchr(self, '/');
    *slash = 0;
    assert_int_equal(daemon_prog_resolve(self, slash + 1, path, sizeof path, &e), MURAL_EAUTH);
    assert_non_null(strstr(e.msg, "itself"));
    /* the default: ../libexec/mural next to the executable */
    assert_int_equal(daemon_progdir_default(path, sizeof path, &e), 0);
    snprintf(link, sizeof link, "%s/../%s", self, DAEMON_LIBEXEC);
    assert_string_equal(path, link);
    dh_rmdir(dir);
}

/* Finding 1: the secret is opened without following a symlink and without blocking. */
static void test_daemon_secret_open(void **state)
{
    (void)state;
    char dir[64], f[128], l[128], fifo[128];
    uint8_t buf[AUTH_SECRET_MAX];
    size_t n;
    mural_error e = { 0 };
    snprintf(dir, sizeof dir, "/tmp/mural-td-XXXXXX");
    assert_non_null(mkdtemp(dir));
    snprintf(f, sizeof f, "%s/secret", dir);
    snprintf(l, sizeof l, "%s/link", dir);
    snprintf(fifo, sizeof fifo, "%s/fifo", dir);
    dh_script(dir, "secret", "0123456789abcdef0123\n", 0600);
    assert_int_equal(auth_load_secret(f, buf, sizeof buf, &n, &e), 0);
    assert_int_equal(symlink(f, l), 0);   /* even to a good secret of ours */
    assert_int_equal(auth_load_secret(l, buf, sizeof buf, &n, &e), MURAL_EAUTH);
    assert_non_null(strstr(e.msg, "symbolic link"));
    assert_int_equal(mkfifo(fifo, 0600), 0);
    double t0 = clock_now();
    assert_int_equal(auth_load_secret(fifo, buf, sizeof buf, &n, &e), MURAL_EAUTH);
    assert_true(clock_now() - t0 < 2.0);
    assert_non_null(strstr(e.msg, "not a regular file"));
    dh_rmdir(dir);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_daemon_spawns_no_leak),
        cmocka_unit_test(test_daemon_task_fds),
        cmocka_unit_test(test_daemon_malformed_spawn_log),
        cmocka_unit_test(test_daemon_group_reserved),
        cmocka_unit_test(test_daemon_program_checks),
        cmocka_unit_test(test_daemon_secret_open),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("daemon", tests, setup, teardown);
}
