/* drm.h: the whole library in one include: the generated model tables, dense linear algebra, the
 * manipulability measures of the paper (DME, RME, DRM), the maps, their gradients, the null-space
 * climb, the rigid-body tree loops and the walker. Each part has its own header, which a program
 * may include alone (each includes what it needs):
 *   status.h      the status codes, DRM_MAX_DIM and the conventions every header below keeps
 *   drm_model.h   the generated model tables and the calls that evaluate their kernels
 *   linalg.h      Cholesky, SVD, pseudo-inverse, null-space projector (and their batches)
 *   measures.h    the DME, RME and DRM matrices, their ellipsoids, reach, DRMSI (and batches)
 *   map.h         the reconfiguration map over many configurations
 *   gradient.h    the measures' exact gradients, in their matrices and in q
 *   climb.h       the null-space climb of a measure's gradient
 *   tree.h        CRBA and RNEA as loops over a rigid-body tree table
 *   walker.h      the walking humanoid's simulation under the paper's controller
 * Installed, they are <drmkernels/drm.h>, <drmkernels/linalg.h>, ...
 */
/* Names beside libdrm (the graphics stack's Direct Rendering Manager library) and Linux's DRM
 * UAPI headers. The installed library is libdrmkernels (libdrmkernels.so.0, pkg-config module
 * drmkernels, CMake package DrmKernels, headers in include/drmkernels/, used as
 * <drmkernels/drm.h>): libdrm owns libdrm.so, -ldrm, libdrm.pc and include/libdrm/drm.h, Linux
 * include/drm/drm.h. The C names keep the drm_ / DRM_ prefix; checked against Debian bookworm's
 * libdrm-dev 2.4.114 (include/libdrm/, which carries the kernel's drm.h, drm_mode.h,
 * drm_fourcc.h and the driver headers, and xf86drm.h, xf86drmMode.h; Debian's linux-libc-dev
 * ships no include/drm/) and the exported symbols of libdrm.so.2 and libdrm_{amdgpu,intel,
 * nouveau,radeon}: no identifier in them is a macro, include guard, tag, typedef, enumerator or
 * function defined by our public headers or exported by libdrmkernels.so. Their API is drmXxx /
 * drmModeXxx, drm_intel_*, struct drm_<ioctl> (drm_version, drm_map, drm_mode_*, ...), DRM_IOCTL_*,
 * DRM_MODE_*, DRM_FORMAT_*, guards _DRM_H_, _XF86DRM_H_; ours drm_<measure or model>,
 * DRM_OK, DRM_ERR_*, DRM_KERNEL_*, DRM_WALKER_*, DRM_MAX_DIM, guards DRM_H, DRM_STATUS_H,
 * DRM_MODEL_H, DRM_LINALG_H, DRM_MEASURES_H, DRM_MAP_H, DRM_GRADIENT_H, DRM_CLIMB_H, DRM_TREE_H,
 * DRM_WALKER_H. Both sets of headers compile in one translation unit and both libraries link into
 * one program (tests/project/test_examples.py, where libdrm-dev is installed). A future kernel header
 * could still add a drm_ name: the two share the prefix, not the names. */
#ifndef DRM_H
#define DRM_H

#include "status.h"
#include "drm_model.h"
#include "linalg.h"
#include "measures.h"
#include "map.h"
#include "gradient.h"
#include "climb.h"
#include "tree.h"
#include "walker.h"

#ifdef __cplusplus
extern "C" {
#endif

/* cffi-begin */
/* nothing of its own: the headers above hold every declaration, each in its own cffi block */
/* cffi-end */

#ifdef __cplusplus
}
#endif
#endif
