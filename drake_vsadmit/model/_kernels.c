/* The per-tick mathematics of the blocks in C: drake_vsadmit.model._kernels, re-exported by drake_vsadmit.model.kernels.
 *
 * Each function mirrors a numpy function that stays the tested reference (tests/test_kernels.py compares them
 * for exact equality).  It performs the reference's floating-point operations in the same order; every matrix
 * product is the BLAS call numba's np.dot makes for operands of that memory layout (dgemm, dgemv or ddot of
 * scipy.linalg.cython_blas, as numba calls them; numpy's `@` gives the same bits), so a simulation is the same
 * to the last bit as with the numpy functions.  Built with -ffp-contract=off: no fused multiply-adds that the
 * reference does not make.
 *
 * Arguments are checked as the kernels' signatures say (float64, contiguous, the layout named, outputs
 * writable); a mismatch raises TypeError naming the argument.  Outputs are written into arrays the caller
 * allocated once: no allocation per call.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_22_API_VERSION
#include <numpy/arrayobject.h>

#include <math.h>
#include <string.h>

/* ------------------------------------------------------------------------------------------------------------
 * BLAS of scipy.linalg.cython_blas (Fortran conventions, 32-bit integers), as numba's helper library calls it */

typedef void (*dgemm_t)(char *, char *, int *, int *, int *, double *, double *, int *, double *, int *, double *,
                        double *, int *);
typedef void (*dgemv_t)(char *, int *, int *, double *, double *, int *, double *, int *, double *, double *, int *);
typedef double (*ddot_t)(int *, double *, int *, double *, int *);

static dgemm_t blas_dgemm;
static dgemv_t blas_dgemv;
static ddot_t blas_ddot;

static void *cython_function(PyObject *capi, const char *name)
{
    PyObject *capsule = PyDict_GetItemString(capi, name); /* borrowed */
    if (capsule == NULL) {
        PyErr_Format(PyExc_ImportError, "scipy.linalg.cython_blas has no %s", name);
        return NULL;
    }
    return PyCapsule_GetPointer(capsule, PyCapsule_GetName(capsule));
}

static int import_blas(void)
{
    PyObject *mod = PyImport_ImportModule("scipy.linalg.cython_blas");
    if (mod == NULL) return -1;
    PyObject *capi = PyObject_GetAttrString(mod, "__pyx_capi__");
    Py_DECREF(mod);
    if (capi == NULL) return -1;
    blas_dgemm = (dgemm_t)cython_function(capi, "dgemm");
    blas_dgemv = (dgemv_t)cython_function(capi, "dgemv");
    blas_ddot = (ddot_t)cython_function(capi, "ddot");
    Py_DECREF(capi);
    return (blas_dgemm && blas_dgemv && blas_ddot) ? 0 : -1;
}

/* A matrix operand: data, shape, and layout 'C' (row-major) or 'F' (column-major), as numba types it. */
typedef struct {
    double *d;
    int rows, cols;
    char lay;
} Mat;

static double ddot_(int n, const double *x, const double *y)
{
    int inc = 1;
    return blas_ddot(&n, (double *)x, &inc, (double *)y, &inc);
}

/* numba's call_xxgemv: the matrix a (shape s0 x s1, layout lay) times v, transposed when do_trans. */
static void gemv_(int do_trans, const double *a, char lay, int s0, int s1, const double *v, double *out)
{
    int m, n, lda, inc = 1;
    double alpha = 1.0, beta = 0.0;
    char trans = do_trans ? 't' : 'n';
    if (lay == 'F') {
        m = s0; n = s1; lda = s0;
    } else {
        n = s0; m = s1; lda = s1;
    }
    blas_dgemv(&trans, &m, &n, &alpha, (double *)a, &lda, (double *)v, &inc, &beta, out, &inc);
}

/* np.dot(x, y, out) for matrices, out row-major (numba's dot_3_mm, with its vector special cases). */
static void dot_mm(Mat x, Mat y, double *out)
{
    int m = x.rows, k = x.cols, n = y.cols;
    if (k == 0 || m == 0 || n == 0) {
        memset(out, 0, sizeof(double) * (size_t)m * (size_t)n);
        return;
    }
    if (n == 1) {
        if (m == 1)
            out[0] = ddot_(k, x.d, y.d);
        else
            gemv_(x.lay == 'C', x.d, x.lay, m, k, y.d, out);
        return;
    }
    if (m == 1) {
        gemv_(y.lay != 'C', y.d, y.lay, k, n, x.d, out);
        return;
    }
    /* call_xxgemm: C = Y^T-order product, the operands transposed when their layout is not the output's */
    char transa = y.lay == 'C' ? 'n' : 't', transb = x.lay == 'C' ? 'n' : 't';
    int lda = y.lay == 'C' ? n : k, ldb = x.lay == 'C' ? k : m, ldc = n;
    double alpha = 1.0, beta = 0.0;
    blas_dgemm(&transa, &transb, &n, &m, &k, &alpha, y.d, &lda, x.d, &ldb, &beta, out, &ldc);
}

/* np.dot(matrix, vector) (numba's dot_3_vm, matrix * vector). */
static void dot_mv(Mat x, const double *v, double *out)
{
    if (x.cols == 0 || x.rows == 0) {
        memset(out, 0, sizeof(double) * (size_t)x.rows);
        return;
    }
    gemv_(x.lay == 'C', x.d, x.lay, x.rows, x.cols, v, out);
}

/* np.dot(vector, matrix) (numba's dot_3_vm, vector * matrix). */
static void dot_vm(const double *v, Mat y, double *out)
{
    if (y.rows == 0 || y.cols == 0) {
        memset(out, 0, sizeof(double) * (size_t)y.cols);
        return;
    }
    gemv_(y.lay == 'F', y.d, y.lay, y.rows, y.cols, v, out);
}

static Mat mat(double *d, int rows, int cols, char lay)
{
    Mat a = {d, rows, cols, lay};
    return a;
}

static Mat transposed(Mat a)
{
    return mat(a.d, a.cols, a.rows, a.lay == 'C' ? 'F' : 'C');
}

/* Element (r, c) of a matrix in either layout. */
#define AT(a, r, c) ((a).lay == 'C' ? (a).d[(size_t)(r) * (a).cols + (c)] : (a).d[(size_t)(c) * (a).rows + (r)])

/* numpy's NaN-propagating maximum/minimum and sign of doubles (numba's lowering of np.maximum, ...). */
static double np_maximum(double a, double b)
{
    if (isnan(a) || isnan(b)) return isnan(a) ? a : b;
    return a >= b ? a : b;
}

static double np_minimum(double a, double b)
{
    if (isnan(a) || isnan(b)) return isnan(a) ? a : b;
    return a <= b ? a : b;
}

static double np_sign(double x)
{
    if (x > 0.0) return 1.0;
    if (x < 0.0) return -1.0;
    if (x == 0.0) return 0.0;
    return x; /* NaN */
}

/* ------------------------------------------------------------------------------------------------------------
 * Argument checks */

enum { IN = 0, OUT = 1 };

static int check_array(PyObject *o, int k, int ndim, int writable, PyArrayObject **a)
{
    if (!PyArray_Check(o)) {
        PyErr_Format(PyExc_TypeError, "argument %d: a float64 numpy array is needed, got %s", k, Py_TYPE(o)->tp_name);
        return -1;
    }
    *a = (PyArrayObject *)o;
    if (PyArray_NDIM(*a) != ndim || PyArray_TYPE(*a) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(*a)) {
        PyErr_Format(PyExc_TypeError, "argument %d: a %d-d float64 array is needed, got %d-d of type %d", k, ndim,
                     PyArray_NDIM(*a), PyArray_TYPE(*a));
        return -1;
    }
    if (writable && !PyArray_ISWRITEABLE(*a)) {
        PyErr_Format(PyExc_TypeError, "argument %d: an output array must be writable", k);
        return -1;
    }
    return 0;
}

/* A contiguous vector; *n its length. */
static int vec(PyObject *const *args, int k, int writable, double **d, int *n)
{
    PyArrayObject *a;
    if (check_array(args[k], k, 1, writable, &a)) return -1;
    if (!PyArray_IS_C_CONTIGUOUS(a)) {
        PyErr_Format(PyExc_TypeError, "argument %d: a contiguous vector is needed", k);
        return -1;
    }
    *d = (double *)PyArray_DATA(a);
    *n = (int)PyArray_DIM(a, 0);
    return 0;
}

/* A matrix of layout `allowed` ("C", "F" or "CF"); numba types an array contiguous both ways as 'C'. */
static int matrix(PyObject *const *args, int k, int writable, const char *allowed, Mat *m)
{
    PyArrayObject *a;
    if (check_array(args[k], k, 2, writable, &a)) return -1;
    char lay = PyArray_IS_C_CONTIGUOUS(a) ? 'C' : (PyArray_IS_F_CONTIGUOUS(a) ? 'F' : 'A');
    if (lay == 'A' || strchr(allowed, lay) == NULL) {
        PyErr_Format(PyExc_TypeError, "argument %d: a %s-contiguous matrix is needed", k,
                     strcmp(allowed, "F") == 0 ? "column-major (F)" : (strcmp(allowed, "C") == 0 ? "row-major (C)" : "C- or F"));
        return -1;
    }
    *m = mat((double *)PyArray_DATA(a), (int)PyArray_DIM(a, 0), (int)PyArray_DIM(a, 1), lay);
    return 0;
}

static int scalar(PyObject *const *args, int k, double *x)
{
    *x = PyFloat_AsDouble(args[k]);
    if (*x == -1.0 && PyErr_Occurred()) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError, "argument %d: a float is needed, got %s", k, Py_TYPE(args[k])->tp_name);
        return -1;
    }
    return 0;
}

static int integer(PyObject *const *args, int k, long *x)
{
    *x = PyLong_AsLong(args[k]);
    if (*x == -1 && PyErr_Occurred()) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError, "argument %d: an int is needed, got %s", k, Py_TYPE(args[k])->tp_name);
        return -1;
    }
    return 0;
}

static int nargs_is(Py_ssize_t nargs, Py_ssize_t want, const char *name)
{
    if (nargs != want) {
        PyErr_Format(PyExc_TypeError, "%s takes %zd arguments, got %zd", name, want, nargs);
        return -1;
    }
    return 0;
}

static int size_is(int got, int want, int k)
{
    if (got != want) {
        PyErr_Format(PyExc_ValueError, "argument %d: %d entries expected, got %d", k, want, got);
        return -1;
    }
    return 0;
}

#define TRY(x)                  \
    do {                        \
        if ((x) != 0) return NULL; \
    } while (0)

/* Points and their rates: at most this many feature points per camera (stack buffers). */
#define MAX_POINTS 64
#define MAX_JOINTS 32

/* ------------------------------------------------------------------------------------------------------------
 * Pinhole camera (drake_vsadmit.geometry.camera) */

static int all_finite_(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

/* p (N x 3, row-major); pd, pdd one row per point or one shared row. */
static void project_with_derivatives_(const double *p, int N, const double *pd, int pd_rows, const double *pdd,
                                      int pdd_rows, double f, double cx, double cy, double *s, double *sd, double *sdd)
{
    for (int i = 0; i < N; i++) {
        int j = pd_rows > 1 ? i : 0, k = pdd_rows > 1 ? i : 0;
        double iZ = 1.0 / p[3 * i + 2];
        double Zd = pd[3 * j + 2], Zdd = pdd[3 * k + 2];
        for (int c = 0; c < 2; c++) {
            double X = p[3 * i + c];
            double num = (pd[3 * j + c] - X * Zd * iZ) * iZ;
            s[2 * i + c] = f * X * iZ + (c == 0 ? cx : cy);
            sd[2 * i + c] = f * num;
            sdd[2 * i + c] = f * ((pdd[3 * k + c] - X * Zdd * iZ) * iZ - 2.0 * Zd * num * iZ);
        }
    }
}

static void interaction_matrix_(const double *s, const double *Z, int N, double f, double cx, double cy, double *L)
{
    for (int i = 0; i < N; i++) {
        double x = (s[2 * i] - cx) / f, y = (s[2 * i + 1] - cy) / f, iz = 1.0 / Z[i];
        double *a = L + 12 * i, *b = L + 12 * i + 6;
        a[0] = f * -iz;
        a[1] = f * 0.0;
        a[2] = f * (x * iz);
        a[3] = f * (x * y);
        a[4] = f * -(1.0 + x * x);
        a[5] = f * y;
        b[0] = f * 0.0;
        b[1] = f * -iz;
        b[2] = f * (y * iz);
        b[3] = f * (1.0 + y * y);
        b[4] = f * (-x * y);
        b[5] = f * -x;
    }
}

/* _skew_T of kernels.py: row-major 3 x 3. */
static void skew_T(const double *w, double *S)
{
    S[0] = 0.0; S[1] = w[2]; S[2] = -w[1];
    S[3] = -w[2]; S[4] = 0.0; S[5] = w[0];
    S[6] = w[1]; S[7] = -w[0]; S[8] = 0.0;
}

/* (p_WA - p_WC) R_WC: the points in the camera frame, N x 3 row-major into p. */
static void points_in_camera(Mat R_WC, const double *p_WC, const double *p_WA, int N, double *p)
{
    double d[3 * MAX_POINTS];
    for (int i = 0; i < N; i++)
        for (int c = 0; c < 3; c++) d[3 * i + c] = p_WA[3 * i + c] - p_WC[c];
    dot_mm(mat(d, N, 3, 'C'), R_WC, p);
}

static int visible(const double *s, const double *Z, int N, double width, double height)
{
    for (int i = 0; i < N; i++) {
        double u = s[2 * i], v = s[2 * i + 1];
        if (!(Z[i] > 0.0 && 0.0 <= u && u <= width && 0.0 <= v && v <= height)) return 0;
    }
    return 1;
}

static void translating_camera_features_(Mat R_WC, const double *p_WC, const double *v_WC, const double *a_WC,
                                         const double *p_WA, int N, double f, double cx, double cy, double *s,
                                         double *sd, double *sdd, double *Z)
{
    double p[3 * MAX_POINTS], pdot[3], pddot[3];
    points_in_camera(R_WC, p_WC, p_WA, N, p);
    Mat Rt = transposed(R_WC);
    dot_mv(Rt, v_WC, pdot);
    dot_mv(Rt, a_WC, pddot);
    for (int c = 0; c < 3; c++) {
        pdot[c] = -pdot[c];
        pddot[c] = -pddot[c];
    }
    project_with_derivatives_(p, N, pdot, 1, pddot, 1, f, cx, cy, s, sd, sdd);
    for (int i = 0; i < N; i++) Z[i] = p[3 * i + 2];
}

static int check_points(int N, int k)
{
    if (N > MAX_POINTS) {
        PyErr_Format(PyExc_ValueError, "argument %d: at most %d feature points, got %d", k, MAX_POINTS, N);
        return -1;
    }
    return 0;
}

static PyObject *k_all_finite(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double *x;
    int n;
    TRY(nargs_is(nargs, 1, "all_finite"));
    TRY(vec(args, 0, IN, &x, &n));
    return PyBool_FromLong(all_finite_(x, n));
}

static PyObject *k_project_with_derivatives(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Mat p, pd, pdd;
    double f, cx, cy, *s, *sd, *sdd;
    int ns, nsd, nsdd;
    TRY(nargs_is(nargs, 9, "project_with_derivatives"));
    TRY(matrix(args, 0, IN, "C", &p));
    TRY(matrix(args, 1, IN, "C", &pd));
    TRY(matrix(args, 2, IN, "C", &pdd));
    TRY(scalar(args, 3, &f));
    TRY(scalar(args, 4, &cx));
    TRY(scalar(args, 5, &cy));
    TRY(vec(args, 6, OUT, &s, &ns));
    TRY(vec(args, 7, OUT, &sd, &nsd));
    TRY(vec(args, 8, OUT, &sdd, &nsdd));
    int N = p.rows;
    if (p.cols != 3 || pd.cols != 3 || pdd.cols != 3 || (pd.rows != 1 && pd.rows != N) ||
        (pdd.rows != 1 && pdd.rows != N)) {
        PyErr_SetString(PyExc_ValueError, "project_with_derivatives: p is N x 3, pd and pdd N x 3 or 1 x 3");
        return NULL;
    }
    TRY(size_is(ns, 2 * N, 6));
    TRY(size_is(nsd, 2 * N, 7));
    TRY(size_is(nsdd, 2 * N, 8));
    project_with_derivatives_(p.d, N, pd.d, pd.rows, pdd.d, pdd.rows, f, cx, cy, s, sd, sdd);
    Py_RETURN_NONE;
}

static PyObject *k_interaction_matrix(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double *s, *Z, f, cx, cy;
    int ns, N;
    Mat L;
    TRY(nargs_is(nargs, 6, "interaction_matrix"));
    TRY(vec(args, 0, IN, &s, &ns));
    TRY(vec(args, 1, IN, &Z, &N));
    TRY(scalar(args, 2, &f));
    TRY(scalar(args, 3, &cx));
    TRY(scalar(args, 4, &cy));
    TRY(matrix(args, 5, OUT, "C", &L));
    TRY(size_is(ns, 2 * N, 0));
    if (L.rows != 2 * N || L.cols != 6) {
        PyErr_SetString(PyExc_ValueError, "interaction_matrix: L must be 2N x 6");
        return NULL;
    }
    interaction_matrix_(s, Z, N, f, cx, cy, L.d);
    Py_RETURN_NONE;
}

static PyObject *k_camera_measure(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Mat X, pts;
    double f, cx, cy, width, height, *s, *Z;
    int ns, nZ;
    TRY(nargs_is(nargs, 9, "camera_measure"));
    TRY(matrix(args, 0, IN, "F", &X));
    TRY(matrix(args, 1, IN, "C", &pts));
    TRY(scalar(args, 2, &f));
    TRY(scalar(args, 3, &cx));
    TRY(scalar(args, 4, &cy));
    TRY(scalar(args, 5, &width));
    TRY(scalar(args, 6, &height));
    TRY(vec(args, 7, OUT, &s, &ns));
    TRY(vec(args, 8, OUT, &Z, &nZ));
    int N = pts.rows;
    if (X.rows != 3 || X.cols != 4 || pts.cols != 3) {
        PyErr_SetString(PyExc_ValueError, "camera_measure: X_WC is 3 x 4, p_WA N x 3");
        return NULL;
    }
    TRY(check_points(N, 1));
    TRY(size_is(ns, 2 * N, 7));
    TRY(size_is(nZ, N, 8));
    double R[9], p_WC[3], p[3 * MAX_POINTS];
    for (int c = 0; c < 3; c++)
        for (int r = 0; r < 3; r++) R[3 * c + r] = AT(X, r, c); /* column-major, as RotationMatrix.matrix() is */
    for (int r = 0; r < 3; r++) p_WC[r] = AT(X, r, 3);
    points_in_camera(mat(R, 3, 3, 'F'), p_WC, pts.d, N, p);
    for (int i = 0; i < N; i++) {
        Z[i] = p[3 * i + 2];
        if (p[3 * i + 2] > 0) {
            s[2 * i] = f * p[3 * i] / p[3 * i + 2] + cx;
            s[2 * i + 1] = f * p[3 * i + 1] / p[3 * i + 2] + cy;
        } else { /* no projection behind the camera */
            s[2 * i] = NAN;
            s[2 * i + 1] = NAN;
        }
    }
    return PyBool_FromLong(visible(s, Z, N, width, height));
}

static PyObject *k_translating_camera_features(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Mat R, pts;
    double *p_WC, *v_WC, *a_WC, f, cx, cy, *s, *sd, *sdd, *Z;
    int n1, n2, n3, ns, nsd, nsdd, nZ;
    TRY(nargs_is(nargs, 12, "translating_camera_features"));
    TRY(matrix(args, 0, IN, "C", &R));
    TRY(vec(args, 1, IN, &p_WC, &n1));
    TRY(vec(args, 2, IN, &v_WC, &n2));
    TRY(vec(args, 3, IN, &a_WC, &n3));
    TRY(matrix(args, 4, IN, "C", &pts));
    TRY(scalar(args, 5, &f));
    TRY(scalar(args, 6, &cx));
    TRY(scalar(args, 7, &cy));
    TRY(vec(args, 8, OUT, &s, &ns));
    TRY(vec(args, 9, OUT, &sd, &nsd));
    TRY(vec(args, 10, OUT, &sdd, &nsdd));
    TRY(vec(args, 11, OUT, &Z, &nZ));
    int N = pts.rows;
    if (R.rows != 3 || R.cols != 3 || pts.cols != 3) {
        PyErr_SetString(PyExc_ValueError, "translating_camera_features: R_WC is 3 x 3, p_WA N x 3");
        return NULL;
    }
    TRY(check_points(N, 4));
    TRY(size_is(n1, 3, 1));
    TRY(size_is(n2, 3, 2));
    TRY(size_is(n3, 3, 3));
    TRY(size_is(ns, 2 * N, 8));
    TRY(size_is(nsd, 2 * N, 9));
    TRY(size_is(nsdd, 2 * N, 10));
    TRY(size_is(nZ, N, 11));
    translating_camera_features_(R, p_WC, v_WC, a_WC, pts.d, N, f, cx, cy, s, sd, sdd, Z);
    Py_RETURN_NONE;
}

/* ------------------------------------------------------------------------------------------------------------
 * The desired path and the admittance reference */

static PyObject *k_desired_tool_position(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double t, *P, *p, *v, *a;
    int nP, np_, nv, na;
    TRY(nargs_is(nargs, 5, "desired_tool_position"));
    TRY(scalar(args, 0, &t));
    TRY(vec(args, 1, IN, &P, &nP));
    TRY(vec(args, 2, OUT, &p, &np_));
    TRY(vec(args, 3, OUT, &v, &nv));
    TRY(vec(args, 4, OUT, &a, &na));
    TRY(size_is(nP, 11, 1));
    TRY(size_is(np_, 3, 2));
    TRY(size_is(nv, 3, 3));
    TRY(size_is(na, 3, 4));
    double hold_end = P[0], approach_end = P[1], c = P[2];
    for (int i = 0; i < 3; i++) {
        v[i] = 0.0;
        a[i] = 0.0;
    }
    if (t < hold_end) {
        for (int i = 0; i < 3; i++) p[i] = P[3 + i];
        if (t < approach_end) {
            double d = approach_end - t;
            p[2] += c * pow(d, 3.0);
            v[2] = -3.0 * c * pow(d, 2.0);
            a[2] = 6.0 * c * d;
        }
        Py_RETURN_NONE;
    }
    double R = P[6], w = P[7], th = w * (t - hold_end);
    double sn = sin(th), cs = cos(th);
    p[0] = P[8] + R * sn;
    p[1] = P[9] + R * cs;
    p[2] = P[10];
    v[0] = R * w * cs;
    v[1] = -R * w * sn;
    v[2] = 0.0;
    a[0] = -R * w * w * sn;
    a[1] = -R * w * w * cs;
    a[2] = 0.0;
    Py_RETURN_NONE;
}

static PyObject *k_reference_features(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Mat R, pts;
    double *p_TC_W, *p_d, *v_d, *a_d, *n_W, e, ed, edd, f, cx, cy, *out;
    int n1, n2, n3, n4, n5, nout;
    TRY(nargs_is(nargs, 14, "reference_features"));
    TRY(matrix(args, 0, IN, "C", &R));
    TRY(vec(args, 1, IN, &p_TC_W, &n1));
    TRY(vec(args, 2, IN, &p_d, &n2));
    TRY(vec(args, 3, IN, &v_d, &n3));
    TRY(vec(args, 4, IN, &a_d, &n4));
    TRY(vec(args, 5, IN, &n_W, &n5));
    TRY(matrix(args, 6, IN, "C", &pts));
    TRY(scalar(args, 7, &e));
    TRY(scalar(args, 8, &ed));
    TRY(scalar(args, 9, &edd));
    TRY(scalar(args, 10, &f));
    TRY(scalar(args, 11, &cx));
    TRY(scalar(args, 12, &cy));
    TRY(vec(args, 13, OUT, &out, &nout));
    int N = pts.rows, m = 2 * N;
    if (R.rows != 3 || R.cols != 3 || pts.cols != 3) {
        PyErr_SetString(PyExc_ValueError, "reference_features: R_WC is 3 x 3, p_WA N x 3");
        return NULL;
    }
    TRY(check_points(N, 6));
    TRY(size_is(n1, 3, 1));
    TRY(size_is(n2, 3, 2));
    TRY(size_is(n3, 3, 3));
    TRY(size_is(n4, 3, 4));
    TRY(size_is(n5, 3, 5));
    TRY(size_is(nout, 3 * m + 3, 13));
    double p[3], v[3], a[3], p_WC[3], Z[MAX_POINTS];
    for (int i = 0; i < 3; i++) {
        p[i] = p_d[i] - e * n_W[i];
        v[i] = v_d[i] - ed * n_W[i];
        a[i] = a_d[i] - edd * n_W[i];
        p_WC[i] = p[i] + p_TC_W[i];
    }
    translating_camera_features_(R, p_WC, v, a, pts.d, N, f, cx, cy, out, out + m, out + 2 * m, Z);
    for (int i = 0; i < 3; i++) out[3 * m + i] = p[i];
    Py_RETURN_NONE;
}

static PyObject *k_admittance_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Mat Ad;
    double *Bd, *x, F_d, F_meas, k_p, k_j, period, *out;
    int nB, nx, nout;
    TRY(nargs_is(nargs, 9, "admittance_step"));
    TRY(matrix(args, 0, IN, "C", &Ad));
    TRY(vec(args, 1, IN, &Bd, &nB));
    TRY(vec(args, 2, IN, &x, &nx));
    TRY(scalar(args, 3, &F_d));
    TRY(scalar(args, 4, &F_meas));
    TRY(scalar(args, 5, &k_p));
    TRY(scalar(args, 6, &k_j));
    TRY(scalar(args, 7, &period));
    TRY(vec(args, 8, OUT, &out, &nout));
    if (Ad.rows != 2 || Ad.cols != 2) {
        PyErr_SetString(PyExc_ValueError, "admittance_step: Ad is 2 x 2");
        return NULL;
    }
    TRY(size_is(nB, 2, 1));
    TRY(size_is(nx, 4, 2));
    TRY(size_is(nout, 4, 8));
    double e_f = F_d - F_meas;
    if (!isfinite(e_f)) Py_RETURN_FALSE;
    double e = x[0], ed = x[1], integral = x[2];
    double u = k_p * e_f + k_j * integral, x2[2] = {e, ed}, y[2];
    dot_mv(Ad, x2, y);
    y[0] = y[0] + Bd[0] * u;
    y[1] = y[1] + Bd[1] * u;
    out[0] = y[0];
    out[1] = y[1];
    out[2] = integral + e_f * period;
    out[3] = (y[1] - ed) / period;
    Py_RETURN_TRUE;
}

/* ------------------------------------------------------------------------------------------------------------
 * The controller's model of the arm: feature kinematics */

static PyObject *k_feature_kinematics(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Mat J_WC, J_C, J_s;
    double *v, *s, *Z, *A, f, cx, cy, *s_dot, *Jdot;
    int nv, ns, N, nA, nsd, nJd;
    TRY(nargs_is(nargs, 12, "feature_kinematics"));
    TRY(matrix(args, 0, IN, "F", &J_WC));
    TRY(vec(args, 1, IN, &v, &nv));
    TRY(vec(args, 2, IN, &s, &ns));
    TRY(vec(args, 3, IN, &Z, &N));
    TRY(vec(args, 4, IN, &A, &nA));
    TRY(scalar(args, 5, &f));
    TRY(scalar(args, 6, &cx));
    TRY(scalar(args, 7, &cy));
    TRY(matrix(args, 8, OUT, "F", &J_C));
    TRY(matrix(args, 9, OUT, "C", &J_s));
    TRY(vec(args, 10, OUT, &s_dot, &nsd));
    TRY(vec(args, 11, OUT, &Jdot, &nJd));
    int n = J_WC.cols, m = 2 * N;
    TRY(check_points(N, 3));
    if (J_WC.rows != 6 || J_C.rows != 6 || J_C.cols != n || J_s.rows != m || J_s.cols != n || n > MAX_JOINTS) {
        PyErr_SetString(PyExc_ValueError, "feature_kinematics: J_WC and J_C are 6 x n, J_s 2N x n");
        return NULL;
    }
    TRY(size_is(nv, n, 1));
    TRY(size_is(ns, m, 2));
    TRY(size_is(nA, 6, 4));
    TRY(size_is(nsd, m, 10));
    TRY(size_is(nJd, m, 11));
    for (int c = 0; c < n; c++)
        for (int r = 0; r < 3; r++) {
            J_C.d[6 * c + r] = AT(J_WC, 3 + r, c);
            J_C.d[6 * c + 3 + r] = AT(J_WC, r, c);
        }
    double L[12 * MAX_POINTS];
    interaction_matrix_(s, Z, N, f, cx, cy, L);
    dot_mm(mat(L, m, 6, 'C'), J_C, J_s.d);
    double V[6];
    dot_mv(J_C, v, V);
    double *v_C = V, *w_C = V + 3;
    double p[3 * MAX_POINTS], pS[3 * MAX_POINTS], pdot[3 * MAX_POINTS], pSa[3 * MAX_POINTS], pdS[3 * MAX_POINTS];
    double pddot[3 * MAX_POINTS], Sw[9], Sa[9], vS[3];
    for (int i = 0; i < N; i++) {
        p[3 * i] = (s[2 * i] - cx) * Z[i] / f;
        p[3 * i + 1] = (s[2 * i + 1] - cy) * Z[i] / f;
        p[3 * i + 2] = Z[i];
    }
    skew_T(w_C, Sw);
    dot_mm(mat(p, N, 3, 'C'), mat(Sw, 3, 3, 'C'), pS);
    for (int i = 0; i < N; i++)
        for (int c = 0; c < 3; c++) pdot[3 * i + c] = -v_C[c] - pS[3 * i + c];
    const double *alpha = A, *a_C = A + 3;
    dot_vm(v_C, mat(Sw, 3, 3, 'C'), vS);
    skew_T(alpha, Sa);
    dot_mm(mat(p, N, 3, 'C'), mat(Sa, 3, 3, 'C'), pSa);
    dot_mm(mat(pdot, N, 3, 'C'), mat(Sw, 3, 3, 'C'), pdS);
    for (int i = 0; i < N; i++)
        for (int c = 0; c < 3; c++) pddot[3 * i + c] = ((vS[c] - a_C[c]) - pSa[3 * i + c]) - pdS[3 * i + c];
    double s_p[2 * MAX_POINTS];
    project_with_derivatives_(p, N, pdot, N, pddot, N, f, cx, cy, s_p, s_dot, Jdot);
    Py_RETURN_NONE;
}

/* ------------------------------------------------------------------------------------------------------------
 * Control laws */

#define LAW_LEAKAGE 0
#define LAW_INTEGRAL 1
#define LAW_STATIC 2

/* J_sᵀJ_s and J_sᵀb into JtJ (n x n, row-major) and Jtb, as np.dot(J_s.T, ...) computes them. */
static void normal_equations(Mat J_s, const double *b, double *JtJ, double *Jtb)
{
    Mat Jt = transposed(J_s);
    dot_mm(Jt, J_s, JtJ);
    dot_mv(Jt, b, Jtb);
}

static int check_normal_equations(Mat J_s, Mat JtJ, int nJtb, int m, int k)
{
    if (J_s.rows != m || JtJ.rows != J_s.cols || JtJ.cols != J_s.cols || nJtb != J_s.cols) {
        PyErr_Format(PyExc_ValueError, "argument %d: J_s is m x n with m = %d, JtJ n x n, Jtb n", k, m);
        return -1;
    }
    return 0;
}

static PyObject *k_sliding_mode_law(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double *s, *s_r, *s_r_dot, *s_r_ddot, *xi1, *xi2, *xi1_dot, *s_dot, *Jdot, *k, *e_c, *r, *k_used, *b, *Jtb;
    int n[15];
    Mat J_s, P, JtJ;
    long law;
    TRY(nargs_is(nargs, 19, "sliding_mode_law"));
    double **vin[9] = {&s, &s_r, &s_r_dot, &s_r_ddot, &xi1, &xi2, &xi1_dot, &s_dot, &Jdot};
    for (int i = 0; i < 9; i++) TRY(vec(args, i, IN, vin[i], &n[i]));
    TRY(matrix(args, 9, IN, "C", &J_s));
    TRY(vec(args, 10, IN, &k, &n[10]));
    TRY(matrix(args, 11, IN, "C", &P));
    TRY(integer(args, 12, &law));
    double **vout[4] = {&e_c, &r, &k_used, &b};
    for (int i = 0; i < 4; i++) TRY(vec(args, 13 + i, OUT, vout[i], &n[11 + i]));
    TRY(matrix(args, 17, OUT, "C", &JtJ));
    int nJtb;
    TRY(vec(args, 18, OUT, &Jtb, &nJtb));
    int m = n[0];
    for (int i = 1; i < 9; i++) TRY(size_is(n[i], m, i));
    TRY(size_is(n[10], m, 10));
    for (int i = 11; i < 15; i++) TRY(size_is(n[i], m, i + 2));
    if (P.rows != 5 || P.cols != m) {
        PyErr_SetString(PyExc_ValueError, "sliding_mode_law: P is 5 x m (lambda, phi, h1, h2, a)");
        return NULL;
    }
    TRY(check_normal_equations(J_s, JtJ, nJtb, m, 9));
    if (m > 2 * MAX_POINTS) {
        PyErr_SetString(PyExc_ValueError, "sliding_mode_law: too many features");
        return NULL;
    }
    const double *lam = P.d, *phi = P.d + m, *h1 = P.d + 2 * m, *h2 = P.d + 3 * m, *a = P.d + 4 * m;
    double e_c_dot[2 * MAX_POINTS];
    for (int i = 0; i < m; i++) {
        e_c[i] = (s[i] - s_r[i]) - xi1[i];
        e_c_dot[i] = (s_dot[i] - s_r_dot[i]) - xi1_dot[i];
        r[i] = e_c_dot[i] + lam[i] * e_c[i];
        k_used[i] = law == LAW_STATIC ? a[i] * fabs(r[i]) : k[i];
    }
    for (int i = 0; i < m; i++) {
        double v_cmd = s_r_ddot[i] - h1[i] * xi1_dot[i] - h2[i] * xi2[i] - lam[i] * e_c_dot[i];
        v_cmd = v_cmd - k_used[i] * np_sign(r[i]) - phi[i] * r[i];
        b[i] = v_cmd - Jdot[i];
    }
    normal_equations(J_s, b, JtJ.d, Jtb);
    Py_RETURN_NONE;
}

static PyObject *k_computed_torque(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Mat M, J_tip;
    double *qdd, *Cv, *tau_g, *n_W, F_n, *tau;
    int nq, nC, ng, nn, nt;
    TRY(nargs_is(nargs, 8, "computed_torque"));
    TRY(matrix(args, 0, IN, "CF", &M));
    TRY(vec(args, 1, IN, &qdd, &nq));
    TRY(vec(args, 2, IN, &Cv, &nC));
    TRY(vec(args, 3, IN, &tau_g, &ng));
    TRY(matrix(args, 4, IN, "F", &J_tip));
    TRY(vec(args, 5, IN, &n_W, &nn));
    TRY(scalar(args, 6, &F_n));
    TRY(vec(args, 7, OUT, &tau, &nt));
    int n = nt;
    if (M.rows != n || M.cols != n || J_tip.rows != 3 || J_tip.cols != n || n > MAX_JOINTS) {
        PyErr_SetString(PyExc_ValueError, "computed_torque: M is n x n, J_tip 3 x n");
        return NULL;
    }
    TRY(size_is(nq, n, 1));
    TRY(size_is(nC, n, 2));
    TRY(size_is(ng, n, 3));
    TRY(size_is(nn, 3, 5));
    double Fn[3], Mq[MAX_JOINTS], JF[MAX_JOINTS];
    for (int i = 0; i < 3; i++) Fn[i] = F_n * n_W[i];
    dot_mv(M, qdd, Mq);
    dot_mv(transposed(J_tip), Fn, JF);
    int ok = 1;
    for (int i = 0; i < n; i++) {
        tau[i] = Mq[i] + Cv[i] - tau_g[i] - JF[i];
        ok = ok && isfinite(tau[i]);
    }
    return PyBool_FromLong(ok);
}

static PyObject *k_update_gain(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double *k, *r, period, *k_next;
    int nk, nr, nkn;
    long law;
    Mat G;
    TRY(nargs_is(nargs, 6, "update_gain"));
    TRY(vec(args, 0, IN, &k, &nk));
    TRY(vec(args, 1, IN, &r, &nr));
    TRY(integer(args, 2, &law));
    TRY(matrix(args, 3, IN, "C", &G));
    TRY(scalar(args, 4, &period));
    TRY(vec(args, 5, OUT, &k_next, &nkn));
    TRY(size_is(nr, nk, 1));
    TRY(size_is(nkn, nk, 5));
    if (G.rows != 3 || G.cols != nk) {
        PyErr_SetString(PyExc_ValueError, "update_gain: G is 3 x m");
        return NULL;
    }
    const double *G0 = G.d, *G1 = G.d + nk, *G2 = G.d + 2 * nk;
    for (int i = 0; i < nk; i++) {
        double ar = fabs(r[i]);
        if (law == LAW_LEAKAGE)
            k_next[i] = G0[i] * k[i] + G1[i] * ar;
        else if (law == LAW_INTEGRAL)
            k_next[i] = k[i] + G2[i] * ar * period;
        else
            k_next[i] = G2[i] * ar;
    }
    Py_RETURN_NONE;
}

static PyObject *k_pvfc_vision(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double *s, *s_d, *s_d_dot, *s_d_ddot, *s_dot, *Jdot, K_dv, K_pv, *e_s, *b, *Jtb;
    int n[8], nJtb;
    Mat J_s, JtJ;
    TRY(nargs_is(nargs, 13, "pvfc_vision"));
    double **vin[6] = {&s, &s_d, &s_d_dot, &s_d_ddot, &s_dot, &Jdot};
    for (int i = 0; i < 6; i++) TRY(vec(args, i, IN, vin[i], &n[i]));
    TRY(scalar(args, 6, &K_dv));
    TRY(scalar(args, 7, &K_pv));
    TRY(matrix(args, 8, IN, "C", &J_s));
    TRY(vec(args, 9, OUT, &e_s, &n[6]));
    TRY(vec(args, 10, OUT, &b, &n[7]));
    TRY(matrix(args, 11, OUT, "C", &JtJ));
    TRY(vec(args, 12, OUT, &Jtb, &nJtb));
    int m = n[0];
    for (int i = 1; i < 8; i++) TRY(size_is(n[i], m, i < 6 ? i : i + 3));
    TRY(check_normal_equations(J_s, JtJ, nJtb, m, 8));
    for (int i = 0; i < m; i++) {
        e_s[i] = s[i] - s_d[i];
        double a_vision = s_d_ddot[i] - K_dv * (s_dot[i] - s_d_dot[i]) - K_pv * e_s[i];
        b[i] = a_vision - Jdot[i];
    }
    normal_equations(J_s, b, JtJ.d, Jtb);
    Py_RETURN_NONE;
}

/* ------------------------------------------------------------------------------------------------------------
 * Sensors, auxiliary dynamics, saturation */

static void cross(const double *a, const double *b, double *out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* The contact force on the tool in world: the weld's reaction less the tool's weight and inertia. */
static int contact_force_(PyObject *const *args, double *f)
{
    Mat X;
    double *f_reaction, *p_T, *w, *A, mass, *g;
    int n1, n2, n3, nA, ng;
    if (matrix(args, 0, IN, "F", &X) || vec(args, 1, IN, &f_reaction, &n1) ||
        vec(args, 2, IN, &p_T, &n2) || vec(args, 3, IN, &w, &n3) || vec(args, 4, IN, &A, &nA) ||
        scalar(args, 5, &mass) || vec(args, 6, IN, &g, &ng))
        return -1;
    if (X.rows != 3 || X.cols != 4) {
        PyErr_SetString(PyExc_ValueError, "contact_force: X_WT is 3 x 4");
        return -1;
    }
    if (size_is(n1, 3, 1) || size_is(n2, 3, 2) || size_is(n3, 3, 3) || size_is(nA, 6, 4) || size_is(ng, 3, 6))
        return -1;
    double R[9], f_W[3], p_W[3], c1[3], c2[3], c3[3];
    for (int c = 0; c < 3; c++)
        for (int r = 0; r < 3; r++) R[3 * c + r] = AT(X, r, c); /* column-major, as RotationMatrix.matrix() is */
    Mat RW = mat(R, 3, 3, 'F');
    dot_mv(RW, f_reaction, f_W);
    dot_mv(RW, p_T, p_W);
    const double *alpha = A, *a = A + 3;
    cross(alpha, p_W, c1);
    cross(w, p_W, c2);
    cross(w, c2, c3);
    for (int i = 0; i < 3; i++) {
        double a_cm = a[i] + (c1[i] + c3[i]);
        f[i] = mass * (a_cm - g[i]) - f_W[i];
    }
    return 0;
}

static PyObject *k_contact_force(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double *n_W, *out;
    int nn, nout;
    TRY(nargs_is(nargs, 9, "contact_force"));
    TRY(vec(args, 7, IN, &n_W, &nn));
    TRY(vec(args, 8, OUT, &out, &nout));
    TRY(size_is(nn, 3, 7));
    TRY(size_is(nout, 3, 8));
    if (contact_force_(args, out)) return NULL;
    return PyFloat_FromDouble(ddot_(3, n_W, out));
}

static PyObject *k_adm_advance(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double *xi, *dtau, *G;
    int nxi, n, nG;
    Mat T, out;
    TRY(nargs_is(nargs, 5, "adm_advance"));
    TRY(vec(args, 0, IN, &xi, &nxi));
    TRY(vec(args, 1, IN, &dtau, &n));
    TRY(vec(args, 2, IN, &G, &nG));
    TRY(matrix(args, 3, IN, "C", &T));
    TRY(matrix(args, 4, OUT, "C", &out));
    int m = T.cols;
    if (T.rows != 6 || out.rows != 3 || out.cols != m || m > 2 * MAX_POINTS) {
        PyErr_SetString(PyExc_ValueError, "adm_advance: T is 6 x m, out 3 x m");
        return NULL;
    }
    TRY(size_is(nxi, 2 * m, 0));
    TRY(size_is(nG, m * n, 2));
    int any_dtau = 0;
    for (int j = 0; j < n; j++) any_dtau = any_dtau || dtau[j] != 0.0;
    double dr[2 * MAX_POINTS];
    if (any_dtau)
        dot_mv(mat(G, m, n, 'C'), dtau, dr);
    else
        memset(dr, 0, sizeof(double) * (size_t)m);
    const double *T0 = T.d, *T1 = T.d + m, *T2 = T.d + 2 * m, *T3 = T.d + 3 * m, *T4 = T.d + 4 * m, *T5 = T.d + 5 * m;
    for (int i = 0; i < m; i++) {
        double x1 = T0[i] * xi[i] + T1[i] * xi[m + i] + T2[i] * dr[i];
        double x2 = T3[i] * xi[m + i] + T4[i] * dr[i];
        out.d[i] = x1;
        out.d[m + i] = x2;
        out.d[2 * m + i] = T5[i] * x1 + x2;
    }
    Py_RETURN_NONE;
}

static PyObject *k_saturate(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double *tau, *lo, *hi, fraction, *w, *out;
    int n, n1, n2, n4, n5;
    TRY(nargs_is(nargs, 6, "saturate"));
    TRY(vec(args, 0, IN, &tau, &n));
    TRY(vec(args, 1, IN, &lo, &n1));
    TRY(vec(args, 2, IN, &hi, &n2));
    TRY(scalar(args, 3, &fraction));
    TRY(vec(args, 4, IN, &w, &n4));
    TRY(vec(args, 5, OUT, &out, &n5));
    TRY(size_is(n1, n, 1));
    TRY(size_is(n2, n, 2));
    TRY(size_is(n4, n, 4));
    TRY(size_is(n5, n, 5));
    for (int i = 0; i < n; i++) {
        double x = np_minimum(np_maximum(tau[i], lo[i]), hi[i]);
        out[i] = fraction > 0.0 ? x + fraction * fabs(x) * w[i] : x;
    }
    Py_RETURN_NONE;
}

static PyObject *k_saturation_loss(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double *tau, *lo, *hi, *out;
    int n, n1, n2, n3;
    TRY(nargs_is(nargs, 4, "saturation_loss"));
    TRY(vec(args, 0, IN, &tau, &n));
    TRY(vec(args, 1, IN, &lo, &n1));
    TRY(vec(args, 2, IN, &hi, &n2));
    TRY(vec(args, 3, OUT, &out, &n3));
    TRY(size_is(n1, n, 1));
    TRY(size_is(n2, n, 2));
    TRY(size_is(n3, n, 3));
    for (int i = 0; i < n; i++) out[i] = np_minimum(np_maximum(tau[i], lo[i]), hi[i]) - tau[i];
    Py_RETURN_NONE;
}

/* ------------------------------------------------------------------------------------------------------------ */

#define K(name, doc) {#name, (PyCFunction)(void (*)(void))k_##name, METH_FASTCALL, doc}

static PyMethodDef methods[] = {
    K(all_finite, "all_finite(x) -> bool: np.all(np.isfinite(x))."),
    K(project_with_derivatives,
      "project_with_derivatives(p, pd, pdd, f, cx, cy, s, sd, sdd): geometry.camera.project_with_derivatives into "
      "s, sd, sdd (2N each); pd, pdd one row per point or one shared row."),
    K(interaction_matrix, "interaction_matrix(s, Z, f, cx, cy, L): geometry.camera.interaction_matrix into L (2N x 6)."),
    K(camera_measure,
      "camera_measure(X_WC, p_WA, f, cx, cy, width, height, s, Z) -> bool: CameraFeatureSensor.measure for the pose "
      "X_WC (3 x 4, GetAsMatrix34()): noise-free features s (NaN behind the camera) and depths Z; whether every "
      "point is visible (visibility_violations is empty)."),
    K(translating_camera_features,
      "translating_camera_features(R_WC, p_WC, v_WC, a_WC, p_WA, f, cx, cy, s, sd, sdd, Z): "
      "geometry.camera.features_of_translating_camera into s, sd, sdd (2N) and Z (N)."),
    K(desired_tool_position,
      "desired_tool_position(t, params, p, v, a): geometry.trajectory.desired_tool_position into p, v, a; params is "
      "[hold_end, approach_end, cubic, target (3), R, w, center (3)] (DesiredTrajectory packs it)."),
    K(reference_features,
      "reference_features(R_WC, p_TC_W, p_d, v_d, a_d, n_W, p_WA, e, ed, edd, f, cx, cy, out): "
      "VisionAdmittanceReference's exact mapping, p_r = p_d - e n and the features seen from p_r + p_TC_W: "
      "out = [s_r, s_r_dot, s_r_ddot (2N each), p_r (3)]."),
    K(admittance_step,
      "admittance_step(Ad, Bd, x, F_d, F_meas, k_p, k_j, period, out) -> bool: VisionAdmittanceReference's update, "
      "x = [e, e_dot, integral of e_f, mean e_ddot] -> out; False for a non-finite force error."),
    K(feature_kinematics,
      "feature_kinematics(J_WC, v, s, Z, A_bias, f, cx, cy, J_C, J_s, s_dot, Jdot_s_v): ArmModel.evaluate's feature "
      "kinematics: J_C (6 x n, [v; w] rows, column-major) from Drake's camera Jacobian J_WC ([w; v] rows), "
      "J_s = L_s J_C, s_dot = J_s v and Jdot_s v from the camera's bias acceleration [alpha; a]."),
    K(sliding_mode_law,
      "sliding_mode_law(s, s_r, s_r_dot, s_r_ddot, xi1, xi2, xi1_dot, s_dot, Jdot_s_v, J_s, k, P, law, e_c, r, "
      "k_used, b, JtJ, Jtb): LTASMC / ASMC up to the solve: e_c, r (29)-(30), the gains in use, the feature "
      "acceleration command (32)-(33) less Jdot_s v (b), and the normal equations. P rows: lambda, phi, h1, h2, a."),
    K(computed_torque,
      "computed_torque(M, qdd, Cv, tau_g, J_tip, n_W, F_n, tau) -> bool: tau = M qdd + C v - g - J_tip^T (F_n n); M "
      "column- or row-major; whether tau is finite."),
    K(update_gain,
      "update_gain(k, r, law, G, period, k_next): systems.ltasmc.update_gain; G rows exp(-mu T), "
      "(1 - exp(-mu T))/mu, a."),
    K(pvfc_vision,
      "pvfc_vision(s, s_d, s_d_dot, s_d_ddot, s_dot, Jdot_s_v, K_dv, K_pv, J_s, e_s, b, JtJ, Jtb): PVFC's "
      "feature-space PD up to the solve."),
    K(contact_force,
      "contact_force(X_WT, f_reaction, p_TTcm_T, w_WT, A_WT, mass, g_W, n_W, out) -> float: the contact force on "
      "the tool in world [N] into out (3) and its normal part n . f (systems.force_sensor.contact_force_W and "
      "contact_normal_force), from the weld's reaction, the tool's pose (3 x 4), angular velocity and spatial "
      "acceleration [alpha; a]."),
    K(adm_advance,
      "adm_advance(xi, delta_tau, G_flat, T, out): AuxiliaryDynamics.advanced_state and xi1_dot: out rows xi1(t_k), "
      "xi2(t_k), xi1_dot(t_k); T rows a1, c12, g1, a2, g2, -h1."),
    K(saturate, "saturate(tau, lo, hi, fraction, w, out): sat(tau) (eq. 2) plus fraction |sat(tau)| w when fraction > 0."),
    K(saturation_loss, "saturation_loss(tau, lo, hi, out): delta_tau = sat(tau) - tau."),
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_kernels",
    "The blocks' per-tick mathematics in C (drake_vsadmit.model.kernels re-exports and documents them).", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__kernels(void)
{
    import_array();
    if (import_blas() != 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    if (PyModule_AddIntConstant(m, "LAW_LEAKAGE", LAW_LEAKAGE) || PyModule_AddIntConstant(m, "LAW_INTEGRAL", LAW_INTEGRAL) ||
        PyModule_AddIntConstant(m, "LAW_STATIC", LAW_STATIC) || PyModule_AddIntConstant(m, "MAX_POINTS", MAX_POINTS) ||
        PyModule_AddIntConstant(m, "MAX_JOINTS", MAX_JOINTS)) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
