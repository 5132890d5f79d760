/* bindings.core._fastcall: compiled single-call entry points of bindings.core.
 *
 * cffi's generic call costs more than a small kernel itself (converting each argument, one
 * ffi.from_buffer per array, copying results out of pooled buffers; bench-python,
 * docs/measurements.md). These functions do the same work in C for the common case only: inputs that are
 * exactly numpy.ndarray, float64 in native byte order, C-contiguous, of the expected shapes. For
 * anything else, and for any status but DRM_OK, they return None and bindings.core takes its
 * general path, which converts, checks and raises the named error. So a None here is never an
 * error and an error message is never written here: there is one source of them, the Python side.
 *
 * Built against the stable ABI of CPython 3.11 (Py_LIMITED_API, the first with Py_buffer in it),
 * with its own copy of the runtime (runtime/ *.c: a few hundred kB): a model table (data and
 * function pointers into bindings.core._drm or a Model.load library) arrives as an address from cffi.
 *
 * Thread safety: nothing here releases the GIL, so at most one thread is inside this module at a
 * time and one workspace per model (and one for the measures) serves every caller. No Python code
 * runs while a workspace is in use: every output array is made before the C call. */
#define PY_SSIZE_T_CLEAN
#define Py_LIMITED_API 0x030B0000
#include <Python.h>

#include <stdint.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "drm.h"
#include "drm_model.h"

/* numpy.ndarray and numpy.empty, set once at import (the module is single-phase: one interpreter) */
static PyObject *nd_type, *np_empty;

/* obj's data if obj is exactly an ndarray of float64 ("d": native byte order), C-contiguous, with
 * ndim dims; shape[i] >= 0 must match, shape[i] < 0 is set from obj. 1 and a held view on
 * success (release it), 0 otherwise, with no exception set. */
static int take(PyObject *obj, Py_buffer *v, int ndim, Py_ssize_t *shape)
{
  int i;
  if ((PyObject *)Py_TYPE(obj) != nd_type) return 0;
  if (PyObject_GetBuffer(obj, v, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
    PyErr_Clear();
    return 0;
  }
  if (v->ndim != ndim || v->itemsize != 8 || v->format == NULL || strcmp(v->format, "d") != 0) {
    PyBuffer_Release(v);
    return 0;
  }
  for (i = 0; i < ndim; ++i) {
    if (shape[i] >= 0 && v->shape[i] != shape[i]) {
      PyBuffer_Release(v);
      return 0;
    }
    shape[i] = v->shape[i];
  }
  return 1;
}

/* a new float64 C-order array of `args` = (shape,) for numpy.empty, and its writable view */
static PyObject *fresh(PyObject *args, Py_buffer *v)
{
  PyObject *a = PyObject_CallObject(np_empty, args);
  if (a == NULL) return NULL;
  if (PyObject_GetBuffer(a, v, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE) < 0) {
    Py_DECREF(a);
    return NULL;
  }
  return a;
}

/* numpy.empty's arguments ((d0,) or (d0, d1),) for the measures' outputs, the last SHAPES made:
 * building the tuples costs more than looking them up here */
#define SHAPES 32
static struct {
  Py_ssize_t d0, d1; /* d1 < 0: 1-D */
  PyObject *args;
} shapes[SHAPES];
static int shapes_next;

static PyObject *fresh_shape(Py_ssize_t d0, Py_ssize_t d1, int ndim, Py_buffer *v)
{
  int i;
  PyObject *args;
  if (ndim == 1) d1 = -1;
  for (i = 0; i < SHAPES; ++i)
    if (shapes[i].args != NULL && shapes[i].d0 == d0 && shapes[i].d1 == d1) return fresh(shapes[i].args, v);
  args = ndim == 1 ? Py_BuildValue("((n))", d0) : Py_BuildValue("((nn))", d0, d1);
  if (args == NULL) return NULL;
  i = shapes_next;
  shapes_next = (shapes_next + 1) % SHAPES;
  Py_XDECREF(shapes[i].args);
  shapes[i].d0 = d0;
  shapes[i].d1 = d1;
  shapes[i].args = args;
  return fresh(args, v);
}

/* dst (r x c, C order) = the transpose of src (r x c column-major), i.e. dst[a c + b] = src[b r + a];
 * by 2 x 2 blocks with SSE2 where there is SSE2 (faster than the plain loop on the humanoid's
 * 126 x 18 J, where the transpose is a visible part of a call) */
static void transpose(double *dst, const double *src, Py_ssize_t r, Py_ssize_t c)
{
  Py_ssize_t a = 0, b;
#if defined(__SSE2__)
  for (; a + 2 <= r; a += 2) {
    for (b = 0; b + 2 <= c; b += 2) {
      __m128d x = _mm_loadu_pd(src + b * r + a), y = _mm_loadu_pd(src + (b + 1) * r + a);
      _mm_storeu_pd(dst + a * c + b, _mm_unpacklo_pd(x, y));
      _mm_storeu_pd(dst + (a + 1) * c + b, _mm_unpackhi_pd(x, y));
    }
    for (; b < c; ++b) {
      dst[a * c + b] = src[b * r + a];
      dst[(a + 1) * c + b] = src[b * r + a + 1];
    }
  }
#endif
  for (; a < r; ++a)
    for (b = 0; b < c; ++b) dst[a * c + b] = src[b * r + a];
}

static void release(Py_buffer *v, int n)
{
  while (n-- > 0) PyBuffer_Release(&v[n]);
}

static void decref(PyObject **r, int n)
{
  while (n-- > 0) Py_DECREF(r[n]);
}

/* ---- a model and its kernels ------------------------------------------------------------------ */

/* the batched calls' workspaces: they release the GIL, so each concurrent one needs its own */
#define POOL 16

typedef struct {
  PyObject_HEAD
  const drm_model *m;
  drm_data wk; /* the single calls' (they hold the GIL) */
  double *buf;
  PyObject *owner; /* keeps the table's memory (and a loaded library) alive */
  size_t nwork;    /* doubles of each data buffer */
  int nfree, nmade;
  drm_data pool[POOL];
  double *pool_buf[POOL];
  int free_ix[POOL];
} FModel;

/* a free batch workspace's index (made on first use), or -1: all POOL in use, or no memory */
static int pool_take(FModel *fm)
{
  int i;
  if (fm->nfree > 0) return fm->free_ix[--fm->nfree];
  if (fm->nmade == POOL) return -1;
  i = fm->nmade;
  if ((fm->pool_buf[i] = PyMem_Malloc(fm->nwork * sizeof(double))) == NULL) return -1;
  if (drm_data_init(&fm->pool[i], fm->m, fm->pool_buf[i], fm->nwork) != DRM_OK) {
    PyMem_Free(fm->pool_buf[i]);
    fm->pool_buf[i] = NULL;
    return -1;
  }
  fm->nmade++;
  return i;
}

#define MAX_OUT 8

typedef struct {
  PyObject_HEAD
  FModel *fm;
  int k, n_in, n_out;
  Py_ssize_t nv;
  Py_ssize_t rows[MAX_OUT], cols[MAX_OUT]; /* C's column-major (rows x cols); cols 0: a vector */
  Py_ssize_t at[MAX_OUT];                  /* >= 0: C writes it at scratch + at, then the result is
                                              its C-order transpose; -1: C writes the result */
  PyObject *args[MAX_OUT];                 /* (result shape,) for numpy.empty */
  double *scratch;
} FKernel;

static PyTypeObject *FModel_type, *FKernel_type;

static void FModel_dealloc(PyObject *self)
{
  FModel *fm = (FModel *)self;
  PyTypeObject *tp = Py_TYPE(self);
  int i;
  for (i = 0; i < fm->nmade; ++i) PyMem_Free(fm->pool_buf[i]);
  PyMem_Free(fm->buf);
  Py_XDECREF(fm->owner);
  PyObject_Free(self);
  Py_DECREF(tp);
}

/* Model(address of a drm_model, owner): a workspace for that table; owner is kept alive with it */
static PyObject *FModel_new(PyTypeObject *tp, PyObject *args, PyObject *kw)
{
  unsigned long long addr;
  PyObject *owner;
  FModel *fm;
  size_t n;
  if (kw != NULL && PyDict_Size(kw) != 0) {
    PyErr_SetString(PyExc_TypeError, "_fastcall.Model takes no keyword arguments");
    return NULL;
  }
  if (!PyArg_ParseTuple(args, "KO", &addr, &owner)) return NULL;
  fm = PyObject_New(FModel, tp);
  if (fm == NULL) return NULL;
  fm->m = (const drm_model *)(uintptr_t)addr;
  fm->buf = NULL;
  fm->nfree = fm->nmade = 0;
  Py_INCREF(owner);
  fm->owner = owner;
  fm->nwork = n = drm_data_work_size(fm->m);
  if (n == 0 || (fm->buf = PyMem_Malloc(n * sizeof(double))) == NULL || drm_data_init(&fm->wk, fm->m, fm->buf, n) != DRM_OK) {
    Py_DECREF(fm);
    PyErr_SetString(PyExc_RuntimeError, "_fastcall.Model: the table's workspace");
    return NULL;
  }
  return (PyObject *)fm;
}

static void FKernel_dealloc(PyObject *self)
{
  FKernel *kr = (FKernel *)self;
  PyTypeObject *tp = Py_TYPE(self);
  int i;
  for (i = 0; i < MAX_OUT; ++i) Py_XDECREF(kr->args[i]);
  PyMem_Free(kr->scratch);
  Py_XDECREF((PyObject *)kr->fm);
  PyObject_Free(self);
  Py_DECREF(tp);
}

/* Model.kernel(k, outs): kernel k of the table; outs, one per output: (rows, cols, shape,
 * transpose), C writing (rows x cols) column-major (cols 0: a vector of rows), the result an array
 * of `shape` (rows cols doubles) holding it as it is, or, with transpose, its C-order transpose */
static PyObject *FModel_kernel(PyObject *self, PyObject *args)
{
  FModel *fm = (FModel *)self;
  int k, i;
  PyObject *outs;
  FKernel *kr;
  Py_ssize_t total = 0;
  if (!PyArg_ParseTuple(args, "iO!", &k, &PyTuple_Type, &outs)) return NULL;
  if (k < 0 || k >= fm->m->nkernels || PyTuple_Size(outs) != fm->m->kernels[k].n_out ||
      PyTuple_Size(outs) > MAX_OUT || fm->m->kernels[k].n_in < 1 || fm->m->kernels[k].n_in > 2) {
    PyErr_SetString(PyExc_ValueError, "_fastcall.Model.kernel: k or outs");
    return NULL;
  }
  kr = PyObject_New(FKernel, FKernel_type);
  if (kr == NULL) return NULL;
  for (i = 0; i < MAX_OUT; ++i) kr->args[i] = NULL;
  kr->scratch = NULL;
  Py_INCREF(self);
  kr->fm = fm;
  kr->k = k;
  kr->n_in = fm->m->kernels[k].n_in;
  kr->n_out = (int)PyTuple_Size(outs);
  kr->nv = fm->m->nv;
  for (i = 0; i < kr->n_out; ++i) {
    PyObject *shape;
    int tr;
    if (!PyArg_ParseTuple(PyTuple_GetItem(outs, i), "nnO!p", &kr->rows[i], &kr->cols[i], &PyTuple_Type, &shape,
                          &tr)) {
      Py_DECREF(kr);
      return NULL;
    }
    if (kr->rows[i] < 0 || kr->cols[i] < 0 ||
        (size_t)(kr->rows[i] * (kr->cols[i] ? kr->cols[i] : 1)) != drm_kernel_out_count(fm->m, k, i) ||
        (tr && kr->cols[i] == 0)) {
      Py_DECREF(kr);
      PyErr_SetString(PyExc_ValueError, "_fastcall.Model.kernel: an output's size");
      return NULL;
    }
    if ((kr->args[i] = PyTuple_Pack(1, shape)) == NULL) {
      Py_DECREF(kr);
      return NULL;
    }
    kr->at[i] = tr ? total : -1;
    if (tr) total += kr->rows[i] * kr->cols[i];
  }
  if (total > 0 && (kr->scratch = PyMem_Malloc((size_t)total * sizeof(double))) == NULL) {
    Py_DECREF(kr);
    return PyErr_NoMemory();
  }
  return (PyObject *)kr;
}

/* kernel.run(q[, qd]): the outputs at one configuration (an array, or a tuple of them), or None */
static PyObject *FKernel_run(PyObject *self, PyObject *const *argv, Py_ssize_t argc)
{
  FKernel *kr = (FKernel *)self;
  Py_buffer in[2], out[MAX_OUT];
  PyObject *res[MAX_OUT];
  const double *pin[2];
  double *pout[MAX_OUT];
  int i, nin = 0, nout = 0, st;
  PyObject *ret;
  if (argc != kr->n_in) Py_RETURN_NONE;
  for (; nin < argc; ++nin) {
    Py_ssize_t shape[1];
    shape[0] = kr->nv;
    if (!take(argv[nin], &in[nin], 1, shape)) goto fallback;
    pin[nin] = (const double *)in[nin].buf;
  }
  for (; nout < kr->n_out; ++nout) {
    if ((res[nout] = fresh(kr->args[nout], &out[nout])) == NULL) goto fail;
    pout[nout] = kr->at[nout] >= 0 ? kr->scratch + kr->at[nout] : (double *)out[nout].buf;
  }
  st = drm_kernel_eval(kr->fm->m, &kr->fm->wk, kr->k, pin, pout);
  if (st == DRM_OK) {
    for (i = 0; i < kr->n_out; ++i)
      if (kr->at[i] >= 0) transpose((double *)out[i].buf, pout[i], kr->rows[i], kr->cols[i]);
  }
  for (i = 0; i < nout; ++i) PyBuffer_Release(&out[i]);
  for (i = 0; i < nin; ++i) PyBuffer_Release(&in[i]);
  if (st != DRM_OK) {
    for (i = 0; i < nout; ++i) Py_DECREF(res[i]);
    Py_RETURN_NONE;
  }
  if (nout == 1) return res[0];
  if ((ret = PyTuple_New(nout)) == NULL) {
    for (i = 0; i < nout; ++i) Py_DECREF(res[i]);
    return NULL;
  }
  for (i = 0; i < nout; ++i) PyTuple_SetItem(ret, i, res[i]); /* steals the reference */
  return ret;
fallback:
  for (i = 0; i < nin; ++i) PyBuffer_Release(&in[i]);
  Py_RETURN_NONE;
fail:
  for (i = 0; i < nout; ++i) {
    PyBuffer_Release(&out[i]);
    Py_DECREF(res[i]);
  }
  for (i = 0; i < nin; ++i) PyBuffer_Release(&in[i]);
  return NULL;
}

/* kernel.batch(Q[, QD]): Q (N x nv), N >= 1, exact as run's inputs; C's storage of each output
 * (N x rows) for a vector, (N x cols x rows) in C order (N column-major blocks) for a matrix, as a
 * tuple, with the GIL released around the C loop; or None (the general path) */
static PyObject *FKernel_batch(PyObject *self, PyObject *const *argv, Py_ssize_t argc)
{
  FKernel *kr = (FKernel *)self;
  FModel *fm = kr->fm;
  Py_buffer in[2], out[MAX_OUT];
  PyObject *res[MAX_OUT], *ret;
  const double *pin[2];
  double *pout[MAX_OUT];
  Py_ssize_t count = -1;
  int i, nin = 0, nout = 0, st, w, failed;
  if (argc != kr->n_in) Py_RETURN_NONE;
  for (; nin < argc; ++nin) {
    Py_ssize_t shape[2];
    shape[0] = count;
    shape[1] = kr->nv;
    if (!take(argv[nin], &in[nin], 2, shape)) goto fallback;
    count = shape[0];
    pin[nin] = (const double *)in[nin].buf;
  }
  nin = (int)argc;
  if (count < 1 || count > INT32_MAX) goto fallback;
  for (; nout < kr->n_out; ++nout) {
    PyObject *args = kr->cols[nout] ? Py_BuildValue("((nnn))", count, kr->cols[nout], kr->rows[nout])
                                    : Py_BuildValue("((nn))", count, kr->rows[nout]);
    res[nout] = args == NULL ? NULL : fresh(args, &out[nout]);
    Py_XDECREF(args);
    if (res[nout] == NULL) goto fail;
    pout[nout] = (double *)out[nout].buf;
  }
  if ((w = pool_take(fm)) < 0) {
    st = -1;
  } else {
    Py_BEGIN_ALLOW_THREADS
    st = drm_kernel_eval_batch(fm->m, &fm->pool[w], kr->k, (int)count, pin, pout, &failed);
    Py_END_ALLOW_THREADS
    fm->free_ix[fm->nfree++] = w;
  }
  release(out, nout);
  release(in, nin);
  if (st != DRM_OK) {
    decref(res, nout);
    Py_RETURN_NONE;
  }
  if ((ret = PyTuple_New(nout)) == NULL) {
    decref(res, nout);
    return NULL;
  }
  for (i = 0; i < nout; ++i) PyTuple_SetItem(ret, i, res[i]); /* steals the reference */
  return ret;
fallback:
  release(in, nin);
  Py_RETURN_NONE;
fail:
  release(out, nout);
  decref(res, nout);
  release(in, nin);
  return NULL;
}

static PyMethodDef FModel_methods[] = {
    {"kernel", FModel_kernel, METH_VARARGS, "kernel(k, outs) -> the compiled single call of kernel k"},
    {NULL, NULL, 0, NULL}};
static PyMethodDef FKernel_methods[] = {
    {"run", (PyCFunction)(void (*)(void))FKernel_run, METH_FASTCALL,
     "run(q[, qd]) -> the outputs at one configuration, or None (take the general path)"},
    {"batch", (PyCFunction)(void (*)(void))FKernel_batch, METH_FASTCALL,
     "batch(Q[, QD]) -> C's storage of each output at N configurations, or None"},
    {NULL, NULL, 0, NULL}};

static PyType_Slot FModel_slots[] = {{Py_tp_new, (void *)FModel_new},
                                     {Py_tp_dealloc, (void *)FModel_dealloc},
                                     {Py_tp_methods, FModel_methods},
                                     {0, NULL}};
static PyType_Slot FKernel_slots[] = {
    {Py_tp_dealloc, (void *)FKernel_dealloc}, {Py_tp_methods, FKernel_methods}, {0, NULL}};
static PyType_Spec FModel_spec = {"bindings.core._fastcall.Model", sizeof(FModel), 0, Py_TPFLAGS_DEFAULT, FModel_slots};
static PyType_Spec FKernel_spec = {"bindings.core._fastcall.Kernel", sizeof(FKernel), 0, Py_TPFLAGS_DEFAULT,
                                   FKernel_slots};

/* ---- the measures ------------------------------------------------------------------------------- */

/* one workspace for every measure (the GIL serialises the calls), grown to the largest asked; asked
 * for only after the call's arrays are made (making them can run Python code, another measure) */
static double *mwork;
static size_t mwork_n;

static double *measure_work(size_t n)
{
  if (n > mwork_n) {
    double *w = PyMem_Realloc(mwork, n * sizeof(double));
    if (w == NULL) return NULL;
    mwork = w;
    mwork_n = n;
  }
  return mwork;
}

/* rtol as the general path takes it without conversion: a float in [0, 1) */
static int take_rtol(PyObject *o, double *rtol)
{
  if (!PyFloat_CheckExact(o)) return 0;
  *rtol = PyFloat_AsDouble(o);
  return *rtol >= 0.0 && *rtol < 1.0;
}

/* n new arrays of shapes sh[i] (1-D when sh[i][1] < 0) and their views; 0, nothing left, an
 * exception set, on failure */
static int fresh_all(int n, const Py_ssize_t (*sh)[2], PyObject **res, Py_buffer *out)
{
  int i;
  for (i = 0; i < n; ++i) {
    res[i] = fresh_shape(sh[i][0], sh[i][1], sh[i][1] < 0 ? 1 : 2, &out[i]);
    if (res[i] == NULL) {
      release(out, i);
      decref(res, i);
      return 0;
    }
  }
  return 1;
}

/* dimensions the C functions take (int, nonzero) */
static int dims_ok(Py_ssize_t a, Py_ssize_t b)
{
  return a > 0 && b > 0 && a <= INT32_MAX && b <= INT32_MAX;
}

/* the C call's status: on DRM_OK the results, else None (the general path raises) */
#define RETURN_RESULTS(st, n, ...)                                                                     \
  do {                                                                                                 \
    release(out, n);                                                                                   \
    release(in, nin);                                                                                  \
    if ((st) != DRM_OK) {                                                                              \
      decref(res, n);                                                                                  \
      Py_RETURN_NONE;                                                                                  \
    }                                                                                                  \
    return Py_BuildValue(__VA_ARGS__);                                                                 \
  } while (0)

/* the work of a call, or (no exception: dimensions the C side refuses) NULL; on NULL the views
 * and arrays are dropped */
#define WORK_OR_RETURN(size, n)                                                                        \
  do {                                                                                                 \
    size_t want_ = (size);                                                                             \
    if (want_ == 0 || measure_work(want_) == NULL) {                                                   \
      release(out, n);                                                                                 \
      decref(res, n);                                                                                  \
      release(in, nin);                                                                                \
      if (want_ == 0) Py_RETURN_NONE;                                                                  \
      return PyErr_NoMemory();                                                                         \
    }                                                                                                  \
  } while (0)

#define ARRAYS_OR_RETURN(n, sh)                                                                        \
  do {                                                                                                 \
    if (!fresh_all(n, sh, res, out)) {                                                                 \
      release(in, nin);                                                                                \
      return NULL;                                                                                     \
    }                                                                                                  \
  } while (0)

/* the inputs: argv[0..k) matrices (take), then maybe rtol; else None */
#define FALLBACK()                                                                                     \
  do {                                                                                                 \
    release(in, nin);                                                                                  \
    Py_RETURN_NONE;                                                                                    \
  } while (0)

/* svd(A) -> (U, s, V), A (m x n): U (m x p), s (p), V (n x p) */
static PyObject *f_svd(PyObject *mod, PyObject *const *argv, Py_ssize_t argc)
{
  Py_buffer in[1], out[3];
  PyObject *res[3];
  Py_ssize_t a[2] = {-1, -1}, m, n, p;
  int nin = 0, st;
  (void)mod;
  if (argc != 1 || !take(argv[0], &in[0], 2, a)) FALLBACK();
  nin = 1;
  m = a[0], n = a[1], p = m < n ? m : n;
  if (!dims_ok(m, n)) FALLBACK();
  {
    const Py_ssize_t sh[3][2] = {{m, p}, {p, -1}, {n, p}};
    ARRAYS_OR_RETURN(3, sh);
  }
  WORK_OR_RETURN(drm_svd_batch_work_size((int)m, (int)n), 3);
  st = drm_svd_batch((int)m, (int)n, 1, in[0].buf, out[0].buf, out[1].buf, out[2].buf, NULL, mwork, mwork_n);
  RETURN_RESULTS(st, 3, "(NNN)", res[0], res[1], res[2]);
}

/* pinv(A, rtol) -> (A+ (n x m), rank) */
static PyObject *f_pinv(PyObject *mod, PyObject *const *argv, Py_ssize_t argc)
{
  Py_buffer in[1], out[1];
  PyObject *res[1];
  Py_ssize_t a[2] = {-1, -1}, m, n;
  int nin = 0, st, rank = 0;
  double rtol;
  (void)mod;
  if (argc != 2 || !take_rtol(argv[1], &rtol) || !take(argv[0], &in[0], 2, a)) FALLBACK();
  nin = 1;
  m = a[0], n = a[1];
  if (!dims_ok(m, n)) FALLBACK();
  {
    const Py_ssize_t sh[1][2] = {{n, m}};
    ARRAYS_OR_RETURN(1, sh);
  }
  WORK_OR_RETURN(drm_pinv_batch_work_size((int)m, (int)n), 1);
  st = drm_pinv_batch((int)m, (int)n, 1, in[0].buf, rtol, out[0].buf, &rank, NULL, mwork, mwork_n);
  RETURN_RESULTS(st, 1, "(Ni)", res[0], rank);
}

/* proj(B, rtol) -> (I - B+ B (n x n), rank of B), B (k x n) */
static PyObject *f_proj(PyObject *mod, PyObject *const *argv, Py_ssize_t argc)
{
  Py_buffer in[1], out[1];
  PyObject *res[1];
  Py_ssize_t a[2] = {-1, -1}, k, n;
  int nin = 0, st, rank = 0;
  double rtol;
  (void)mod;
  if (argc != 2 || !take_rtol(argv[1], &rtol) || !take(argv[0], &in[0], 2, a)) FALLBACK();
  nin = 1;
  k = a[0], n = a[1];
  if (!dims_ok(k, n)) FALLBACK();
  {
    const Py_ssize_t sh[1][2] = {{n, n}};
    ARRAYS_OR_RETURN(1, sh);
  }
  WORK_OR_RETURN(drm_nullspace_projector_batch_work_size((int)k, (int)n), 1);
  st = drm_nullspace_projector_batch((int)k, (int)n, 1, in[0].buf, rtol, out[0].buf, &rank, NULL, mwork, mwork_n);
  RETURN_RESULTS(st, 1, "(Ni)", res[0], rank);
}

/* ellipsoid(A, rtol) -> (a copy of A, s (p), axes (m x p), rank, measure, volume, None, None):
 * Ellipsoid's fields in order */
static PyObject *f_ellipsoid(PyObject *mod, PyObject *const *argv, Py_ssize_t argc)
{
  Py_buffer in[1], out[3];
  PyObject *res[3];
  Py_ssize_t a[2] = {-1, -1}, m, n, p;
  int nin = 0, st;
  double rtol;
  drm_ellipsoid e;
  (void)mod;
  if (argc != 2 || !take_rtol(argv[1], &rtol) || !take(argv[0], &in[0], 2, a)) FALLBACK();
  nin = 1;
  m = a[0], n = a[1], p = m < n ? m : n;
  if (!dims_ok(m, n)) FALLBACK();
  {
    const Py_ssize_t sh[3][2] = {{m, n}, {p, -1}, {m, p}};
    ARRAYS_OR_RETURN(3, sh);
  }
  WORK_OR_RETURN(drm_ellipsoid_batch_work_size((int)m, (int)n), 3);
  memcpy(out[0].buf, in[0].buf, (size_t)(m * n) * sizeof(double));
  st = drm_ellipsoid_batch((int)m, (int)n, 1, in[0].buf, rtol, out[1].buf, out[2].buf, &e, NULL, mwork, mwork_n);
  RETURN_RESULTS(st, 3, "(NNNiddOO)", res[0], res[1], res[2], e.rank, e.measure, e.volume, Py_None, Py_None);
}

/* dme(M, Jj, rtol) -> (E (m x n), s, axes, rank, measure, volume, None, None), M (n x n), Jj (m x n) */
static PyObject *f_dme(PyObject *mod, PyObject *const *argv, Py_ssize_t argc)
{
  Py_buffer in[2], out[3];
  PyObject *res[3];
  Py_ssize_t a[2] = {-1, -1}, b[2] = {-1, -1}, m, n, p;
  int nin = 0, st;
  double rtol;
  drm_ellipsoid e;
  (void)mod;
  if (argc != 3 || !take_rtol(argv[2], &rtol) || !take(argv[0], &in[0], 2, a)) FALLBACK();
  nin = 1;
  b[1] = n = a[1];
  if (a[0] != n || !take(argv[1], &in[1], 2, b)) FALLBACK();
  nin = 2;
  m = b[0], p = m < n ? m : n;
  if (!dims_ok(m, n)) FALLBACK();
  {
    const Py_ssize_t sh[3][2] = {{m, n}, {p, -1}, {m, p}};
    ARRAYS_OR_RETURN(3, sh);
  }
  WORK_OR_RETURN(drm_dme_batch_work_size((int)n, (int)m), 3);
  st = drm_dme_batch((int)n, (int)m, 1, in[0].buf, in[1].buf, rtol, out[0].buf, out[1].buf, out[2].buf, &e, NULL,
                     mwork, mwork_n);
  RETURN_RESULTS(st, 3, "(NNNiddOO)", res[0], res[1], res[2], e.rank, e.measure, e.volume, Py_None, Py_None);
}

/* rme(Jj, Jn, rtol) -> (R (m x n), s, axes, rank, measure, volume, None, rank of Jn), Jn (k x n) */
static PyObject *f_rme(PyObject *mod, PyObject *const *argv, Py_ssize_t argc)
{
  Py_buffer in[2], out[3];
  PyObject *res[3];
  Py_ssize_t a[2] = {-1, -1}, b[2] = {-1, -1}, m, n, k, p;
  int nin = 0, st, rank_n = 0;
  double rtol;
  drm_ellipsoid e;
  (void)mod;
  if (argc != 3 || !take_rtol(argv[2], &rtol) || !take(argv[0], &in[0], 2, a)) FALLBACK();
  nin = 1;
  m = a[0], b[1] = n = a[1];
  if (!take(argv[1], &in[1], 2, b)) FALLBACK();
  nin = 2;
  k = b[0], p = m < n ? m : n;
  if (!dims_ok(m, n) || !dims_ok(k, n)) FALLBACK();
  {
    const Py_ssize_t sh[3][2] = {{m, n}, {p, -1}, {m, p}};
    ARRAYS_OR_RETURN(3, sh);
  }
  WORK_OR_RETURN(drm_rme_batch_work_size((int)n, (int)m, (int)k), 3);
  st = drm_rme_batch((int)n, (int)m, (int)k, 1, in[0].buf, in[1].buf, rtol, out[0].buf, &rank_n, out[1].buf,
                     out[2].buf, &e, NULL, mwork, mwork_n);
  RETURN_RESULTS(st, 3, "(NNNiddOi)", res[0], res[1], res[2], e.rank, e.measure, e.volume, Py_None, rank_n);
}

/* drm(M, Jj, Jn, rtol) -> (A (m x n), s, axes, rank, measure, volume, None, rank of B = Jn M^-1) */
static PyObject *f_drm(PyObject *mod, PyObject *const *argv, Py_ssize_t argc)
{
  Py_buffer in[3], out[3];
  PyObject *res[3];
  Py_ssize_t a[2] = {-1, -1}, b[2] = {-1, -1}, c[2] = {-1, -1}, m, n, k, p;
  int nin = 0, st, rank_b = 0;
  double rtol;
  drm_ellipsoid e;
  (void)mod;
  if (argc != 4 || !take_rtol(argv[3], &rtol) || !take(argv[0], &in[0], 2, a)) FALLBACK();
  nin = 1;
  b[1] = c[1] = n = a[1];
  if (a[0] != n || !take(argv[1], &in[1], 2, b)) FALLBACK();
  nin = 2;
  if (!take(argv[2], &in[2], 2, c)) FALLBACK();
  nin = 3;
  m = b[0], k = c[0], p = m < n ? m : n;
  if (!dims_ok(m, n) || !dims_ok(k, n)) FALLBACK();
  {
    const Py_ssize_t sh[3][2] = {{m, n}, {p, -1}, {m, p}};
    ARRAYS_OR_RETURN(3, sh);
  }
  WORK_OR_RETURN(drm_drme_batch_work_size((int)n, (int)m, (int)k), 3);
  st = drm_drme_batch((int)n, (int)m, (int)k, 1, in[0].buf, in[1].buf, in[2].buf, NULL, NULL, NULL, rtol, out[0].buf,
                     NULL, &rank_b, out[1].buf, out[2].buf, &e, NULL, mwork, mwork_n);
  RETURN_RESULTS(st, 3, "(NNNiddOi)", res[0], res[1], res[2], e.rank, e.measure, e.volume, Py_None, rank_b);
}

/* _transpose(src (c x r) C-order, i.e. (r x c) column-major) -> its C-order (r x c) copy: for the
 * tests, which check transpose() at every small shape (the built-in models have even nv only) */
static PyObject *f_transpose(PyObject *mod, PyObject *const *argv, Py_ssize_t argc)
{
  Py_buffer in[1], out[1];
  PyObject *res[1];
  Py_ssize_t a[2] = {-1, -1};
  int nin = 0;
  (void)mod;
  if (argc != 1 || !take(argv[0], &in[0], 2, a)) FALLBACK();
  nin = 1;
  {
    const Py_ssize_t sh[1][2] = {{a[1], a[0]}};
    ARRAYS_OR_RETURN(1, sh);
  }
  transpose(out[0].buf, in[0].buf, a[1], a[0]);
  release(out, 1);
  release(in, 1);
  return res[0];
}

/* ---- the module ----------------------------------------------------------------------------------- */

#define FAST(name, doc) {#name, (PyCFunction)(void (*)(void))f_##name, METH_FASTCALL, doc}
static PyMethodDef module_methods[] = {
    FAST(svd, "svd(A) -> (U, s, V) or None"),
    FAST(pinv, "pinv(A, rtol) -> (A+, rank) or None"),
    FAST(proj, "proj(B, rtol) -> (I - B+ B, rank) or None"),
    FAST(ellipsoid, "ellipsoid(A, rtol) -> Ellipsoid's fields or None"),
    FAST(dme, "dme(M, Jj, rtol) -> Ellipsoid's fields or None"),
    FAST(rme, "rme(Jj, Jn, rtol) -> Ellipsoid's fields or None"),
    FAST(drm, "drm(M, Jj, Jn, rtol) -> Ellipsoid's fields or None"),
    {"_transpose", (PyCFunction)(void (*)(void))f_transpose, METH_FASTCALL, "_transpose(X) -> X.T, C order (tests)"},
    {NULL, NULL, 0, NULL}};

static void module_free(void *mod)
{
  int i;
  (void)mod;
  for (i = 0; i < SHAPES; ++i) Py_CLEAR(shapes[i].args);
  PyMem_Free(mwork);
  mwork = NULL;
  mwork_n = 0;
}

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, "bindings.core._fastcall",
    "Compiled single-call entry points of bindings.core (see _fastcall.c); None means: take the general path.",
    -1, module_methods, NULL, NULL, NULL, module_free};

PyMODINIT_FUNC PyInit__fastcall(void)
{
  PyObject *np, *mod;
  if ((np = PyImport_ImportModule("numpy")) == NULL) return NULL;
  nd_type = PyObject_GetAttrString(np, "ndarray");
  np_empty = PyObject_GetAttrString(np, "empty");
  Py_DECREF(np);
  if (nd_type == NULL || np_empty == NULL) return NULL;
  if ((mod = PyModule_Create(&module_def)) == NULL) return NULL;
  FModel_type = (PyTypeObject *)PyType_FromSpec(&FModel_spec);
  FKernel_type = (PyTypeObject *)PyType_FromSpec(&FKernel_spec);
  if (FModel_type == NULL || FKernel_type == NULL || PyModule_AddObjectRef(mod, "Model", (PyObject *)FModel_type) < 0) {
    Py_DECREF(mod);
    return NULL;
  }
  return mod;
}
