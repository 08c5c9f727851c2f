/* Internal to the VTK readers (core/vtk.c, core/vti.c, core/vtk_load.c). */
#ifndef MURAL_CORE_VTK_INT_H
#define MURAL_CORE_VTK_INT_H

#include "core/vtk.h"

/* The sample type of a legacy or XML type name; SMP_NONE if unknown. */
sample_type vtk_type_name(const char *s);
/* Checks dims, spacing, origin and the grid's bytes (the wider of stored and loaded sample)
 * and sets o->type.  line: where the grid was given. */
int vtk_check_grid(vtk_info *o, const char *name, unsigned long line, mural_error *e);

#endif
