/* The one version string of Mural: every program's --version prints it and every stats line
 * carries it, next to the version of the stats format (doc/stats.md). */
#ifndef MURAL_CORE_VERSION_H
#define MURAL_CORE_VERSION_H

#define MURAL_VERSION       "0.9.0"
/* Bumped when a stats line's fields change meaning or go away (adding fields does not). */
#define MURAL_STATS_FORMAT  2

#endif
