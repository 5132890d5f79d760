/* fuzz_model.c: the model-table calls, drm_data_work_size, drm_data_init, drm_find_kernel,
 * drm_find_point and drm_kernel_eval, on every generated model and on damaged copies of their
 * tables (dimensions out of range, missing kernels, NULL or failing kernel functions, absurd
 * work sizes), with short or misaligned work buffers, damaged drm_data structs, NULL pointers
 * and NaN/Inf inputs. fuzz_models.h (written by mk/fuzz.mk) lists the generated models.
 *
 * Tree-backed copies too (drm_model.h): every kernel the loops compute but the damaged one made an
 * entry with NULL eval and work, on a tree, points and (sometimes) a coupling made from the input
 * with the model's dimensions, or with tables damaged so that they are not the model's (no loops,
 * a point count or coordinate count off by one, a parent after its child, an entry's arguments or
 * point not its kind's): the same calls, the same refusals. */
#include "drm_model.h"
#include "fuzz_common.h"
#include "fuzz_models.h"
#include "tree.h"

static const drm_model *const MODELS[] = {FUZZ_MODELS};
#define NMODELS ((int)(sizeof MODELS / sizeof MODELS[0]))
/* the kernel table a model's copy holds (humanoid_r_free, the largest built-in, has 74) */
#define FUZZ_MAX_KERNELS 256

/* stand-ins for a broken table's kernel functions */
static int work_fails(drm_int *a, drm_int *r, drm_int *iw, drm_int *w) {
  (void)a, (void)r, (void)iw, (void)w;
  return 1;
}
static int work_negative(drm_int *a, drm_int *r, drm_int *iw, drm_int *w) {
  *a = 1, *r = -1, *iw = 0, *w = 0;
  return 0;
}
static int work_huge(drm_int *a, drm_int *r, drm_int *iw, drm_int *w) {
  *a = (drm_int)1 << 61, *r = 1, *iw = 0, *w = (drm_int)1 << 62;
  return 0;
}
static int eval_fails(const double **arg, double **res, drm_int *iw, double *w, int mem) {
  (void)arg, (void)res, (void)iw, (void)w, (void)mem;
  return 1;
}

/* the output sizes drm_model.h documents for each kind; 0 for an unknown kind. Written out here
 * from the header, not taken from model.c's own table: buffers of exactly these sizes let ASan
 * catch a kernel or a table in model.c that writes more than the header promises. */
static size_t out_size(const drm_model *m, int kind, int point, int i) {
  size_t nv = (size_t)m->nv, np = (size_t)m->npoints, nc = point > 0 ? (size_t)point : 0;
  switch (kind) {
  case DRM_KERNEL_MASS_MATRIX: return i == 0 ? nv * nv : 0;
  case DRM_KERNEL_BIAS:
  case DRM_KERNEL_GRAVITY: return i == 0 ? nv : 0;
  case DRM_KERNEL_POINT_POSITIONS: return i == 0 ? 3 * np : 0;
  case DRM_KERNEL_LINK_POSES: return i == 0 ? 12 * nv : 0;
  case DRM_KERNEL_COM:
  case DRM_KERNEL_COM_JACOBIAN_DOT_QDOT: return i == 0 ? 3 : 0;
  case DRM_KERNEL_COM_JACOBIAN: return i == 0 ? 3 * nv : 0;
  case DRM_KERNEL_JACOBIAN: return i == 0 ? 6 * nv : 0;
  case DRM_KERNEL_JACOBIAN_DOT_QDOT: return i == 0 ? 6 : 0;
  case DRM_KERNEL_DYNAMICS: return i == 0 ? nv * nv : i == 1 || i == 2 ? nv : i == 3 ? 6 * np * nv : 0;
  case DRM_KERNEL_MASS_JACOBIANS: return i == 0 ? nv * nv : i == 1 ? 6 * np * nv : 0;
  case DRM_KERNEL_JACOBIANS: return i == 0 ? 6 * np * nv : 0;
  case DRM_KERNEL_MASS_BIAS_GRAVITY: return i == 0 ? nv * nv : i == 1 || i == 2 ? nv : 0;
  case DRM_KERNEL_CONTACT_DYNAMICS:
    return i == 0 ? nv * nv : i == 1 || i == 2 ? nv : i == 3 ? 3 * nc : i == 4 ? 3 * nc * nv : 0;
  case DRM_KERNEL_MASS_JACOBIANS_DIR: return i == 0 ? nv * nv : i == 1 ? 6 * np * nv : 0;
  case DRM_KERNEL_MASS_JACOBIANS_ADJ: return i == 0 ? nv : 0;
  default: return 0;
  }
}

/* the input sizes drm_model.h documents: (nv) each, but the adjoint kernel's weights */
static size_t in_size(const drm_model *m, int kind, int i) {
  size_t nv = (size_t)m->nv, np = (size_t)m->npoints;
  if (kind == DRM_KERNEL_MASS_JACOBIANS_ADJ) return i == 0 ? nv : i == 1 ? nv * nv : 6 * np * nv;
  return nv;
}

static void find_points(fz *f, const drm_model *m) {
  char name[24];
  int i, len, st;
  for (i = 0; i < 2; ++i) {
    uint8_t c = fz_u8(f);
    const char *arg = name;
    if (c < 100 && m->npoints > 0) {
      arg = m->point_names[c % m->npoints];
    } else if (c < 110) {
      arg = NULL;
    } else {
      int j;
      len = fz_u8(f) % (int)sizeof name;
      for (j = 0; j < len; ++j) name[j] = (char)(fz_u8(f) | 1);
      name[len] = '\0';
      if (len > 0 && m->npoints > 0 && (c & 1)) /* a real name with a byte changed or cut */
        strncpy(name, m->point_names[c % m->npoints], (size_t)len), name[len] = '\0';
    }
    st = drm_find_point(m, arg);
    if (st < 0) fz_status_known("drm_find_point", st);
    if (st >= 0) {
      if (st >= m->npoints || arg == NULL || strcmp(m->point_names[st], arg) != 0)
        FZ_FAIL("drm_find_point(%s) = %d", arg ? arg : "NULL", st);
    } else if (arg != NULL && c < 100) {
      FZ_FAIL("drm_find_point missed %s", arg);
    }
  }
}

static void eval_one(fz *f, const drm_model *m, drm_data *wk, int must_fail) {
  int k, st, i, bad = 0, nulls = fz_u8(f) & 0x3f, kind = -1, n_in = 0, n_out = 0, nv = m->nv;
  const double *in[8];
  double *out[8];
  double *bufs_in[8], *bufs_out[8];
  size_t sizes[8], blocks;
  int batch, count, failed, overlap = 0, unknown_size = 0;
  uint8_t how = fz_u8(f);
  if (how < 160) {
    st = drm_find_kernel(m, (int)(fz_u8(f) % 14) - 1, (int)(fz_u8(f) % (m->npoints > 0 ? m->npoints + 3 : 3)) - 1);
  } else if (how < 200) {
    st = drm_find_kernel(how & 1 ? m : NULL, (int)fz_u32(f), (int)fz_u32(f));
  } else {
    st = (int)(fz_u8(f) % 24) - 2;
  }
  fz_status_known("drm_find_kernel", st < 0 ? st : 0);
  k = st;
  if (k >= 0 && k < m->nkernels) {
    kind = m->kernels[k].kind;
    n_in = m->kernels[k].n_in;
    n_out = m->kernels[k].n_out;
  } else if (k >= 0) {
    n_in = n_out = 2; /* an index past the table: the call must refuse it */
  }
  if (n_in < 0) n_in = 0;
  if (n_out < 0) n_out = 0;
  if (n_in > 8) n_in = 8;
  if (n_out > 8) n_out = 8;
  /* drm_kernel_eval, or a batch of count configurations (-1..4) through drm_kernel_eval_batch */
  batch = fz_chance(f, 96);
  count = batch ? (int)(fz_u8(f) % 6) - 1 : 1;
  blocks = count > 0 ? (size_t)count : 0;
  for (i = 0; i < n_in; ++i) {
    bufs_in[i] = fz_doubles(f, nv > 0 && nv <= DRM_MAX_DIM ? blocks * in_size(m, kind, i) : 0, &bad);
    in[i] = nulls == 8 + i ? NULL : bufs_in[i];
  }
  for (i = 0; i < n_out; ++i) {
    sizes[i] = out_size(m, kind, kind >= 0 ? m->kernels[k].point : -1, i);
    if (sizes[i] == 0) unknown_size = 1;
    bufs_out[i] = fz_out(blocks * sizes[i]);
    out[i] = nulls == 16 + i ? NULL : bufs_out[i];
  }
  /* an output over an input (the batch must refuse it) */
  if (batch && n_in > 0 && n_out > 0 && count > 0 && nv > 0 && (size_t)nv <= sizes[0] && fz_chance(f, 24)) {
    out[0] = bufs_in[0];
    overlap = 1;
  }
  if (batch) {
    failed = -7;
    st = drm_kernel_eval_batch(nulls == 1 ? NULL : m, nulls == 2 ? NULL : wk, k, count, nulls == 3 ? NULL : in,
                               nulls == 4 ? NULL : out, nulls == 5 ? NULL : &failed);
    fz_expect_error("drm_kernel_eval_batch", st,
                    must_fail || (bad && count > 0) || k < 0 || k >= m->nkernels || (nulls >= 1 && nulls <= 4) ||
                        (nulls >= 8 && nulls < 8 + n_in) || (nulls >= 16 && nulls < 16 + n_out) || count < 0 ||
                        overlap || unknown_size,
                    "bad input");
    if (nulls != 5 && (failed < -1 || failed >= (count > 0 ? count : 1) || (st == DRM_OK && failed != -1)))
      FZ_FAIL("drm_kernel_eval_batch: failed_at %d of %d", failed, count);
  } else {
    st = drm_kernel_eval(nulls == 1 ? NULL : m, nulls == 2 ? NULL : wk, k, nulls == 3 ? NULL : in,
                         nulls == 4 ? NULL : out);
    fz_expect_error("drm_kernel_eval", st,
                    must_fail || bad || k < 0 || k >= m->nkernels || (nulls >= 1 && nulls <= 4) ||
                        (nulls >= 8 && nulls < 8 + n_in) || (nulls >= 16 && nulls < 16 + n_out),
                    "bad input");
  }
  if (st == DRM_OK)
    for (i = 0; i < n_out; ++i) fz_expect_finite("drm_kernel_eval", "out", blocks * sizes[i], bufs_out[i]);
  if (!batch && !must_fail && kind >= 0 && k >= 0 && k < m->nkernels)
    for (i = 0; i < n_out + 1; ++i)
      if (drm_kernel_out_count(m, k, i) != (i < n_out ? sizes[i] : 0)) FZ_FAIL("drm_kernel_out_count(%d)", i);
  for (i = 0; i < n_in; ++i) free(bufs_in[i]);
  for (i = 0; i < n_out; ++i) free(bufs_out[i]);
}

/* a tree-backed copy's tables, from the input: nv joints (a valid tree), np points on them, and,
 * when coupled, the identity coupling of nvc coordinates (nvc = nv for the model's own) */
typedef struct {
  drm_tree tree;
  drm_tree_points pts;
  drm_tree_coupling cpl;
  drm_model_loops loops;
  int *ints;     /* parent, kind, placed, point link, source, joint */
  double *dbls;  /* axis, rot, xyz, mass, com, inertia, offsets, multiplier, offset */
} fuzz_loops;

static void make_loops(fz *f, fuzz_loops *L, int nv, int np, int coupled, int nvc) {
  const size_t n = (size_t)nv, p = (size_t)(np > 0 ? np : 0);
  int i, *parent, *kind, *placed, *link, *source, *joint;
  double *d;
  L->ints = (int *)malloc(sizeof(int) * (5 * n + p + 1));
  L->dbls = fz_doubles(f, 36 * n + 3 * p, NULL); /* NaN and Inf too: the outputs say so (DRM_ERR_OVERFLOW) */
  if (L->ints == NULL) abort();
  parent = L->ints, kind = parent + n, placed = kind + n, source = placed + n, joint = source + n, link = joint + n;
  for (i = 0; i < nv; ++i) {
    parent[i] = (int)(fz_u8(f) % (uint8_t)(i + 1 > 255 ? 255 : i + 1)) - 1;
    kind[i] = fz_u8(f) % 8;
    placed[i] = fz_u8(f) & 1;
    source[i] = i < nvc ? i : nvc - 1; /* the last coordinate's joint drives the rest one to one */
    joint[i] = i;
  }
  for (i = 0; i < np; ++i) link[i] = (int)(fz_u8(f) % (uint8_t)(nv + 1 > 255 ? 255 : nv + 1)) - 1;
  d = L->dbls;
  L->tree.name = "fuzz";
  L->tree.nv = nv;
  L->tree.parent = parent, L->tree.kind = kind, L->tree.placed = placed;
  L->tree.axis = d, L->tree.rot = d + 3 * n, L->tree.xyz = d + 12 * n, L->tree.mass = d + 15 * n;
  L->tree.com = d + 16 * n, L->tree.inertia = d + 19 * n;
  L->tree.armature = 0.0;
  L->tree.gravity[0] = L->tree.gravity[1] = 0.0, L->tree.gravity[2] = -9.81;
  L->tree.frame = fz_u8(f) & 1 ? d + 25 * n : NULL;
  L->pts.npoints = np, L->pts.link = link, L->pts.offset = d + 36 * n;
  /* multipliers 1 and offsets 0: the joints past the coordinates follow the last one */
  L->cpl.nv = nvc, L->cpl.source = source, L->cpl.joint = joint, L->cpl.armature = 0.0;
  L->cpl.multiplier = d + 34 * n, L->cpl.offset = d + 35 * n;
  for (i = 0; i < nv; ++i) d[34 * n + (size_t)i] = 1.0, d[35 * n + (size_t)i] = 0.0;
  L->loops.tree = &L->tree;
  L->loops.points = &L->pts;
  L->loops.coupling = coupled ? &L->cpl : NULL;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fz f;
  drm_model copy;
  drm_kernel kernels[FUZZ_MAX_KERNELS];
  const drm_model *m;
  drm_data wk;
  size_t need, nwork;
  double *block;
  int off, st, short_ws = 0, bad_model = 0, damage, calls, nulls, k = -1, treed, loops_bad = 0, bad_entry = -1;
  fuzz_loops L;
  f.p = data;
  f.n = size;
  /* the model, and in the first byte's high bit whether the copy is tree-backed (no byte more for
   * the seeds made before: they keep their meaning where the bit is clear) */
  treed = fz_u8(&f);
  m = MODELS[treed % NMODELS];
  copy = *m;
  if (copy.nkernels > FUZZ_MAX_KERNELS) abort(); /* a model with more: raise FUZZ_MAX_KERNELS */
  memcpy(kernels, m->kernels, sizeof(drm_kernel) * (size_t)copy.nkernels);
  copy.kernels = kernels;
  memset(&L, 0, sizeof L);
  damage = fz_u8(&f);
  if (damage >= 192) k = (int)(fz_u8(&f) % (uint8_t)copy.nkernels);
  if (treed >= 128) {
    /* a tree-backed copy: the loops' tables with the model's dimensions, or damaged (below) */
    const uint8_t how = fz_u8(&f);
    const int coupled = how & 1, nvc = copy.nv - (how % 16 == 15 ? 1 : 0);
    int i, a, b;
    make_loops(&f, &L, copy.nv, copy.npoints + (how % 16 == 13 ? 1 : 0), coupled, coupled ? nvc : copy.nv);
    for (i = 0; i < copy.nkernels; ++i)
      if (i != k && drm_tree_kernel_arity(kernels[i].kind, &a, &b) == DRM_OK)
        kernels[i].eval = NULL, kernels[i].work = NULL;
    copy.loops = &L.loops;
    switch (how % 16) {
    case 11: copy.loops = NULL, loops_bad = 1; break;
    case 12: L.ints[0] = 0, loops_bad = 1; break; /* joint 0 its own parent: not a tree */
    case 13: loops_bad = 1; break;               /* a point more than the model's */
    case 14:                                     /* an entry's arguments or point not its kind's */
      for (i = 0; i < copy.nkernels && bad_entry < 0; ++i)
        if (kernels[i].eval == NULL) {
          if (kernels[i].kind == DRM_KERNEL_JACOBIAN) kernels[i].point = copy.npoints;
          else kernels[i].n_in += 1;
          bad_entry = i;
        }
      break;
    case 15: loops_bad = coupled; break; /* a coordinate fewer than the model's */
    default: break;
    }
  }
  if (damage >= 192) {
    switch (damage % 14) {
    case 0: copy.nv = 0, bad_model = 1; break;
    case 1: copy.nv = -1, bad_model = 1; break;
    case 2: copy.nv = DRM_MAX_DIM + 1, bad_model = 1; break;
    case 3: copy.nkernels = 0, bad_model = 1; break;
    case 4: copy.nkernels = -3, bad_model = 1; break;
    case 5: copy.kernels = NULL, bad_model = 1; break;
    case 6: copy.npoints = -1, bad_model = 1; break;
    case 7: copy.nkernels = 1 + k; break; /* a shorter table is still a table */
    case 8: kernels[k].eval = NULL, bad_model = 2; break;
    case 9: kernels[k].work = NULL, bad_model = 2; break;
    case 10: kernels[k].work = work_fails, bad_model = 2; break;
    case 11: kernels[k].work = work_negative, bad_model = 2; break;
    case 12: kernels[k].work = work_huge, bad_model = 2; break;
    default: kernels[k].eval = eval_fails, kernels[k].n_in = (int)(fz_u8(&f) % 4) - 1; break;
    }
  }
  /* tables not the model's are refused where an entry of the loops is left (a shorter table may
   * have cut them all away) */
  if (copy.kernels != NULL && copy.nkernels > 0) {
    int i;
    for (i = 0; i < copy.nkernels; ++i)
      if (kernels[i].eval == NULL && kernels[i].work == NULL && (loops_bad || i == bad_entry) && !bad_model)
        bad_model = 2;
  }
  m = &copy;
  need = drm_data_work_size(m);
  if (bad_model && need != 0) FZ_FAIL("drm_data_work_size of a damaged table = %zu", need);
  if (!bad_model && need == 0) FZ_FAIL("drm_data_work_size = 0 for a good table");
  nwork = fz_nwork(&f, need, &short_ws);
  off = fz_u8(&f) % 4; /* any double's address, not only a 16-byte aligned one */
  block = (double *)malloc(((size_t)off + nwork + 1) * sizeof(double));
  if (block == NULL) abort();
  nulls = fz_u8(&f) & 0x1f;
  st = drm_data_init(nulls == 1 ? NULL : &wk, nulls == 2 ? NULL : m, nulls == 3 ? NULL : block + off, nwork);
  fz_expect_error("drm_data_init", st, bad_model || short_ws || (nulls >= 1 && nulls <= 3), "bad input");
  if (bad_model == 0) find_points(&f, m);
  if (copy.npoints > 0 && fz_chance(&f, 4)) { /* a table without its names */
    copy.point_names = NULL;
    if (drm_find_point(m, "tip1") >= 0) FZ_FAIL("drm_find_point on a table without point names");
  }
  if (st == DRM_OK) {
    /* a damaged workspace: shorter than it says, or missing a block */
    uint8_t c = fz_u8(&f);
    int wk_bad = 0;
    if (c >= 230) {
      switch (c % 6) {
      case 0: wk.sz_arg = 0, wk_bad = 1; break;
      case 1: wk.sz_res = 0, wk_bad = 1; break;
      case 2: wk.arg = NULL, wk_bad = 1; break;
      case 3: wk.res = NULL, wk_bad = 1; break;
      default: break;
      }
    }
    for (calls = 1 + fz_u8(&f) % 4; calls > 0; --calls) eval_one(&f, m, &wk, bad_model || wk_bad);
  }
  free(block);
  free(L.ints), free(L.dbls);
  return 0;
}
