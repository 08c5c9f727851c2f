/* Logging with levels and a source prefix, so the logs of many nodes can be merged and sorted.
 *
 * Each line is "<wall time ISO-8601 with ms> <level> <prefix>: <text>\n", e.g.
 * "2026-12-12T05:30:01.123Z INFO  node3@127.0.0.2[t40002]: frame 7 done".  The prefix is set
 * once per process by the program (tools/), typically task id and host.  Lines go to the sink
 * set with log_set_fd (default stderr), written with one write(2) so lines from several
 * processes sharing a file do not interleave.  Thread-safe.  Libraries may log at DEBUG/INFO
 * for progress; they report errors through return codes, not through the log. */
#ifndef MURAL_CORE_LOG_H
#define MURAL_CORE_LOG_H

enum { LOG_DEBUG = 0, LOG_INFO = 1, LOG_WARN = 2, LOG_ERROR = 3, LOG_OFF = 4 };

void log_set_level(int level);           /* messages below level are dropped */
int  log_get_level(void);
int  log_level_parse(const char *name);  /* "debug".."error"/"off" -> level, -1 if unknown */
void log_set_prefix(const char *prefix); /* copied; NULL or "" for none */
void log_set_fd(int fd);                 /* where lines go; the caller keeps ownership */

void log_msg(int level, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

#define log_debug(...) log_msg(LOG_DEBUG, __VA_ARGS__)
#define log_info(...)  log_msg(LOG_INFO, __VA_ARGS__)
#define log_warn(...)  log_msg(LOG_WARN, __VA_ARGS__)
#define log_error(...) log_msg(LOG_ERROR, __VA_ARGS__)

#endif
