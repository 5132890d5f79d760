/* internal.h: helpers shared by the runtime's files; not part of the public API. */
#ifndef DRM_INTERNAL_H
#define DRM_INTERNAL_H

#include <stddef.h>

int drm__dim_ok(int d);
int drm__all_finite(size_t count, const double *x);
int drm__rtol_ok(double rtol);
/* number of s[i] > rtol * s[0] in a descending spectrum s (p) */
int drm__rank(int p, const double *s, double rtol);

#endif
