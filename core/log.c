/* Log lines are formatted into one buffer and written with a single write(2): that keeps lines
 * whole when several processes append to one file (O_APPEND) or one pipe (< PIPE_BUF). */
#include "core/log.h"

#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <time.h>
#include <unistd.h>

static pthread_mutex_t log_lock = PTHREAD_MUTEX_INITIALIZER;
static int  log_level = LOG_INFO;
static int  log_fd = 2;
static char log_prefix[96];

static const char *const log_names[] = { "DEBUG", "INFO ", "WARN ", "ERROR" };

void log_set_level(int level) { log_level = level; }
int  log_get_level(void) { return log_level; }
void log_set_fd(int fd) { log_fd = fd; }

int log_level_parse(const char *name)
{
    static const char *const names[] = { "debug", "info", "warn", "error", "off" };
    for (int i = 0; i < 5; i++)
        if (strcasecmp(name, names[i]) == 0) return i;
    return -1;
}

void log_set_prefix(const char *prefix)
{
    pthread_mutex_lock(&log_lock);
    snprintf(log_prefix, sizeof log_prefix, "%s", prefix ? prefix : "");
    pthread_mutex_unlock(&log_lock);
}

void log_msg(int level, const char *fmt, ...)
{
    if (level < log_level || level < LOG_DEBUG || level > LOG_ERROR) return;
    char line[1024];
    struct timespec ts;
    struct tm tm;
    clock_gettime(CLOCK_REALTIME, &ts);
    gmtime_r(&ts.tv_sec, &tm);
    size_t n = strftime(line, sizeof line, "%Y-%m-%dT%H:%M:%S", &tm);
    pthread_mutex_lock(&log_lock);
    n += (size_t)snprintf(line + n, sizeof line - n, ".%03ldZ %s %s%s", ts.tv_nsec / 1000000L,
                          log_names[level], log_prefix, log_prefix[0] ? ": " : "");
    pthread_mutex_unlock(&log_lock);
    if (n < sizeof line) {
        va_list ap;
        va_start(ap, fmt);
        int k = vsnprintf(line + n, sizeof line - n, fmt, ap);
        va_end(ap);
        if (k > 0) n += (size_t)k;
    }
    if (n > sizeof line - 2) n = sizeof line - 2;
    line[n++] = '\n';
    ssize_t w = write(log_fd, line, n);
    (void)w;
}
