/* mat_guard_priv.h — private to io/: structural checks run before libmatio touches a file
 * (mat5_guard.c). */
#ifndef WORMCRAWL_MAT_GUARD_PRIV_H
#define WORMCRAWL_MAT_GUARD_PRIV_H

#include <stddef.h>

/* Walk every element of the MAT v5 file at path and refuse (WC_EFORMAT / WC_ELIMIT, one-line
 * message "FILE: variable.field: what") any whose dimensions claim more data than it holds,
 * that runs past its parent, is nested too deeply or does not inflate, or a file whose arrays
 * would need more than budget bytes once decoded. WC_OK when libmatio may read it. */
int io_mat5_guard(const char *path, size_t budget, char *err, size_t errlen);

#endif
