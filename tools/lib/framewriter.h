/* Frames written behind the frame loop: a small pool of writer threads takes finished frames
 * from a bounded queue and writes each to its file (tools/lib/frameout.h names it; .png at a
 * chosen zlib level, or .ppm), so encoding and disk time overlap with rendering instead of
 * setting the frame rate.  Frames are separate files, so the threads write them in any
 * order.  When the queue is full fw_put waits (the run cannot get ahead of its output
 * without bound).  The first write error is kept and returned by the next fw_put and by
 * fw_close. */
#ifndef MURAL_TOOLS_LIB_FRAMEWRITER_H
#define MURAL_TOOLS_LIB_FRAMEWRITER_H

#include "core/err.h"
#include "core/image.h"

typedef struct frame_writer frame_writer;

/* Called on a writer thread after each frame is written: [t0, t1] on clock_now(). */
typedef void (*fw_done_fn)(void *ud, int frame, double t0, double t1, int thread);

/* pattern: as frameout_check; threads 1..16; queue: frames waiting at most (>= 1).
 * Errors: MURAL_EINVAL, MURAL_ENOMEM, MURAL_EIO (no thread). */
int  fw_open(const char *pattern, int png_level, int threads, int queue, fw_done_fn done,
             void *ud, frame_writer **out, mural_error *e);
/* Queues frame `frame`, taking over *im (zeroed here).  0, or the first write error. */
int  fw_put(frame_writer *w, int frame, image *im, mural_error *e);
/* Writes what is queued, stops the threads, frees w.  0 or the first write error. */
int  fw_close(frame_writer *w, mural_error *e);

#endif
