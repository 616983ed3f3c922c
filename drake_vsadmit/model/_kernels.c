/* The per-tick mathematics of the blocks in C: drake_vsadmit.model._kernels, one of the two implementations that
 * drake_vsadmit.model.kernels chooses between (the other, and the documentation of every kernel, is
 * drake_vsadmit/model/reference_kernels.py, which has the same signatures).
 *
 * Each function performs the numpy reference's floating-point operations in the same order; every matrix
 * product is the BLAS call (dgemm, dgemv or ddot of scipy.linalg.cython_blas) that numpy's `@` makes for
 * operands of that memory layout, so a simulation is the same to the last bit on either implementation.  Built
 * with -ffp-contract=off: no fused multiply-adds that the reference does not make.
 *
 * Arguments are checked against a signature string per kernel (parse() below: float64, contiguous, the layout
 * named, outputs writable, sizes); a mismatch raises TypeError or ValueError naming the argument.  Outputs are
 * written into arrays the caller allocated once.  The packed parameter layouts and the adaptive-law codes are
 * read when the module is loaded from drake_vsadmit.model.laws, where they are declared.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_22_API_VERSION
#include <numpy/arrayobject.h>

#include <ctype.h>
#include <math.h>
#include <string.h>

/* Stack buffers: at most this many feature points and joints. */
#define MAX_POINTS 64
#define MAX_JOINTS 32

/* ------------------------------------------------------------------------------------------------------------
 * BLAS of scipy.linalg.cython_blas (Fortran conventions, 32-bit integers), called as numpy's `@` calls it */

typedef void (*dgemm_t)(char *, char *, int *, int *, int *, double *, double *, int *, double *, int *, double *,
                        double *, int *);
typedef void (*dgemv_t)(char *, int *, int *, double *, double *, int *, double *, int *, double *, double *, int *);
typedef double (*ddot_t)(int *, double *, int *, double *, int *);

static dgemm_t blas_dgemm;
static dgemv_t blas_dgemv;
static ddot_t blas_ddot;

/* The C function `name` of scipy.linalg.cython_blas, from its table of exported functions (what a Cython
 * `cimport` reads), refused unless the capsule's name, its C signature, is `signature` (as cimport checks). */
#define D "__pyx_t_5scipy_6linalg_11cython_blas_d"
static const char *DGEMM_SIGNATURE = "void (char *, char *, int *, int *, int *, " D " *, " D " *, int *, " D
                                     " *, int *, " D " *, " D " *, int *)";
static const char *DGEMV_SIGNATURE =
    "void (char *, int *, int *, " D " *, " D " *, int *, " D " *, int *, " D " *, " D " *, int *)";
static const char *DDOT_SIGNATURE = D " (int *, " D " *, int *, " D " *, int *)";
#undef D

static void *cython_function(PyObject *capi, const char *name, const char *signature)
{
    PyObject *capsule = PyDict_GetItemString(capi, name); /* borrowed */
    if (capsule == NULL) {
        PyErr_Format(PyExc_ImportError, "scipy.linalg.cython_blas has no %s", name);
        return NULL;
    }
    const char *got = PyCapsule_GetName(capsule);
    if (got == NULL || strcmp(got, signature) != 0) {
        PyErr_Format(PyExc_ImportError, "scipy.linalg.cython_blas.%s has the signature %s, not %s", name,
                     got ? got : "(none)", signature);
        return NULL;
    }
    return PyCapsule_GetPointer(capsule, got);
}

static int import_blas(void)
{
    PyObject *mod = PyImport_ImportModule("scipy.linalg.cython_blas");
    if (mod == NULL) return -1;
    PyObject *capi = PyObject_GetAttrString(mod, "__pyx_capi__");
    Py_DECREF(mod);
    if (capi == NULL) return -1;
    blas_dgemm = (dgemm_t)cython_function(capi, "dgemm", DGEMM_SIGNATURE);
    blas_dgemv = blas_dgemm ? (dgemv_t)cython_function(capi, "dgemv", DGEMV_SIGNATURE) : NULL;
    blas_ddot = blas_dgemv ? (ddot_t)cython_function(capi, "ddot", DDOT_SIGNATURE) : NULL;
    Py_DECREF(capi);
    return (blas_dgemm && blas_dgemv && blas_ddot) ? 0 : -1;
}

/* A matrix operand: data, shape, and layout 'C' (row-major) or 'F' (column-major; contiguous both ways is 'C'). */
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

/* dgemv on the matrix a (shape s0 x s1, layout lay) and v, transposed when do_trans (Fortran's column-major view). */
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

/* x @ y into out (row-major) for matrices: dgemm, or dgemv / ddot when a side is a single row or column. */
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
    /* row-major out = column-major out^T = y^T x^T: the operands transposed when their layout is not the output's */
    char transa = y.lay == 'C' ? 'n' : 't', transb = x.lay == 'C' ? 'n' : 't';
    int lda = y.lay == 'C' ? n : k, ldb = x.lay == 'C' ? k : m, ldc = n;
    double alpha = 1.0, beta = 0.0;
    blas_dgemm(&transa, &transb, &n, &m, &k, &alpha, y.d, &lda, x.d, &ldb, &beta, out, &ldc);
}

/* x @ v for a matrix x and a vector v: dgemv. */
static void dot_mv(Mat x, const double *v, double *out)
{
    if (x.cols == 0 || x.rows == 0) {
        memset(out, 0, sizeof(double) * (size_t)x.rows);
        return;
    }
    gemv_(x.lay == 'C', x.d, x.lay, x.rows, x.cols, v, out);
}

/* v @ y for a vector v and a matrix y: dgemv. */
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

/* np.maximum, np.minimum (NaN propagates) and np.sign of doubles. */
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
 * The layouts of drake_vsadmit.model.laws, read at import */

enum { P_HOLD, P_APPROACH, P_CUBIC, P_TARGET, P_RADIUS, P_RATE, P_CENTER, P_FIELDS };
static const char *PATH_NAMES[] = {"hold_end_s", "approach_end_s", "approach_cubic_m_per_s3", "approach_target_W_m",
                                   "circle_radius_m", "circle_rate_rad_per_s", "circle_center_W_m"};
enum { S_LAM, S_PHI, S_H1, S_H2, S_A, S_FIELDS };
static const char *SLIDING_NAMES[] = {"lam", "phi", "h1", "h2", "a"};
enum { G_DECAY, G_LEAK, G_A, G_FIELDS };
static const char *GAIN_NAMES[] = {"decay", "leak_gain", "a"};
enum { T_A1, T_C12, T_G1, T_A2, T_G2, T_MINUS_H1, T_FIELDS };
static const char *ADM_NAMES[] = {"a1", "c12", "g1", "a2", "g2", "minus_h1"};
enum { X_E, X_ED, X_INT, X_EDD, X_FIELDS };
static const char *ADMITTANCE_NAMES[] = {"e", "e_dot", "integral", "e_ddot"};

static int PATH[P_FIELDS], SLIDING[S_FIELDS], GAIN[G_FIELDS], ADM[T_FIELDS], ADMITTANCE[X_FIELDS];
/* The layouts' sizes, pre-bound to these letters in the signatures below. */
static const char SIZE_LETTERS[] = "PSGTX";
static long layout_size[5];
static long LAW_LEAKAGE, LAW_INTEGRAL, LAW_STATIC;

static int read_long(PyObject *o, const char *name, long *x)
{
    PyObject *v = PyObject_GetAttrString(o, name);
    if (v == NULL) return -1;
    *x = PyLong_AsLong(v);
    Py_DECREF(v);
    return (*x == -1 && PyErr_Occurred()) ? -1 : 0;
}

/* offsets[i] = laws.<layout>.offsets[names[i]] (each field must be declared), *size = laws.<layout>.size */
static int read_layout(PyObject *laws, const char *layout, const char **names, int n, int *offsets, long *size)
{
    PyObject *lay = PyObject_GetAttrString(laws, layout);
    if (lay == NULL) return -1;
    PyObject *table = PyObject_GetAttrString(lay, "offsets");
    int ok = table != NULL && read_long(lay, "size", size) == 0;
    for (int i = 0; ok && i < n; i++) {
        PyObject *v = PyMapping_GetItemString(table, names[i]);
        ok = v != NULL;
        if (ok) offsets[i] = (int)PyLong_AsLong(v);
        Py_XDECREF(v);
    }
    Py_XDECREF(table);
    Py_DECREF(lay);
    return ok && !PyErr_Occurred() ? 0 : -1;
}

static int import_layouts(void)
{
    PyObject *laws = PyImport_ImportModule("drake_vsadmit.model.laws");
    if (laws == NULL) return -1;
    int err = read_layout(laws, "PATH_LAYOUT", PATH_NAMES, P_FIELDS, PATH, &layout_size[0]) ||
              read_layout(laws, "SLIDING_LAYOUT", SLIDING_NAMES, S_FIELDS, SLIDING, &layout_size[1]) ||
              read_layout(laws, "GAIN_LAYOUT", GAIN_NAMES, G_FIELDS, GAIN, &layout_size[2]) ||
              read_layout(laws, "ADM_LAYOUT", ADM_NAMES, T_FIELDS, ADM, &layout_size[3]) ||
              read_layout(laws, "ADMITTANCE_LAYOUT", ADMITTANCE_NAMES, X_FIELDS, ADMITTANCE, &layout_size[4]) ||
              read_long(laws, "LAW_LEAKAGE", &LAW_LEAKAGE) || read_long(laws, "LAW_INTEGRAL", &LAW_INTEGRAL) ||
              read_long(laws, "LAW_STATIC", &LAW_STATIC);
    Py_DECREF(laws);
    return err ? -1 : 0;
}

/* ------------------------------------------------------------------------------------------------------------
 * Arguments, checked against a signature: one word per argument,
 *   d  a float            i  an int
 *   vD a vector (in)      oD a vector (out, writable)
 *   CD,D FD,D AD,D  a matrix in, row-major (C), column-major (F) or either (A)
 *   WD,D XD,D       a matrix out, row-major or column-major
 * with each size D a number, a letter (bound to the first size it stands alone for; the letters of SIZE_LETTERS
 * are the layouts' sizes), a multiple or product of letters with an optional constant (2N, mn, 6N+3), or ? (any).
 * N (points) is at most MAX_POINTS, m (features) 2 MAX_POINTS and n (joints) MAX_JOINTS. */

typedef struct {
    double *d; /* an array's data */
    int rows, cols;
    char lay; /* 'C' or 'F' (numpy calls an array contiguous both ways 'C') */
    double x; /* d */
    long i;   /* i */
} Arg;

#define MAX_ARGS 20

typedef struct {
    long coef, add;
    char letters[4];
} Term;

static const char *term(const char *p, Term *t)
{
    int k = 0;
    t->coef = 1;
    t->add = 0;
    if (*p == '?') {
        t->coef = -1;
        return p + 1;
    }
    if (isdigit((unsigned char)*p)) t->coef = strtol(p, (char **)&p, 10);
    while (isalpha((unsigned char)*p) && k < 3) t->letters[k++] = *p++;
    t->letters[k] = 0;
    if (k == 0) { /* a constant */
        t->add = t->coef;
        t->coef = 0;
    } else if (*p == '+') {
        t->add = strtol(p + 1, (char **)&p, 10);
    }
    return p;
}

/* The value of t (-1: any; -2: a letter not bound). */
static long value(const Term *t, const long *bound)
{
    if (t->coef < 0) return -1;
    long v = t->coef;
    for (const char *c = t->letters; *c; c++) {
        if (bound[(unsigned char)*c] < 0) return -2;
        v *= bound[(unsigned char)*c];
    }
    return v + t->add;
}

static int fail_type(int k, const char *what, PyObject *o)
{
    PyErr_Format(PyExc_TypeError, "argument %d: %s is needed, got %s", k, what, Py_TYPE(o)->tp_name);
    return -1;
}

static int array(PyObject *o, int k, char kind, Arg *a)
{
    int ndim = (kind == 'v' || kind == 'o') ? 1 : 2, out = strchr("oWX", kind) != NULL;
    if (!PyArray_Check(o)) return fail_type(k, "a float64 numpy array", o);
    PyArrayObject *arr = (PyArrayObject *)o;
    if (PyArray_NDIM(arr) != ndim || PyArray_TYPE(arr) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(arr)) {
        PyErr_Format(PyExc_TypeError, "argument %d: a %d-d float64 array is needed, got %d-d of type %d", k, ndim,
                     PyArray_NDIM(arr), PyArray_TYPE(arr));
        return -1;
    }
    if (out && !PyArray_ISWRITEABLE(arr)) {
        PyErr_Format(PyExc_TypeError, "argument %d: an output array must be writable", k);
        return -1;
    }
    a->d = (double *)PyArray_DATA(arr);
    a->rows = (int)PyArray_DIM(arr, 0);
    a->cols = ndim == 2 ? (int)PyArray_DIM(arr, 1) : 1;
    a->lay = PyArray_IS_C_CONTIGUOUS(arr) ? 'C' : (PyArray_IS_F_CONTIGUOUS(arr) ? 'F' : 'A');
    if (ndim == 1 && a->lay == 'A') {
        PyErr_Format(PyExc_TypeError, "argument %d: a contiguous vector is needed", k);
        return -1;
    }
    const char *allowed = (kind == 'C' || kind == 'W') ? "C" : ((kind == 'F' || kind == 'X') ? "F" : "CF");
    if (ndim == 2 && (a->lay == 'A' || strchr(allowed, a->lay) == NULL)) {
        PyErr_Format(PyExc_TypeError, "argument %d: a %s-contiguous matrix is needed", k,
                     allowed[1] ? "C- or F" : (allowed[0] == 'F' ? "column-major (F)" : "row-major (C)"));
        return -1;
    }
    return 0;
}

/* A signature, split once into its words' kinds and sizes. */
typedef struct {
    int n;
    char kinds[MAX_ARGS];
    Term dims[MAX_ARGS][2];
} Sig;

static void compile_signature(const char *p, Sig *sig)
{
    int n = 0;
    while (*p && n < MAX_ARGS) {
        sig->kinds[n] = *p++;
        int nd = 0;
        while (*p && *p != ' ' && nd < 2) {
            p = term(p, &sig->dims[n][nd++]);
            if (*p == ',') p++;
        }
        while (*p == ' ') p++;
        n++;
    }
    sig->n = n;
}

/* args -> a[] by the signature; the kernel's name (and its signature's text) for errors. */
static int parse(PyObject *const *args, Py_ssize_t nargs, const char *name, const char *text, const Sig *sig, Arg *a)
{
    const char *kinds = sig->kinds;
    const Term(*dims)[2] = sig->dims;
    long bound[128];
    int n = sig->n;
    for (int c = 0; c < 128; c++) bound[c] = -1;
    for (int c = 0; SIZE_LETTERS[c]; c++) bound[(unsigned char)SIZE_LETTERS[c]] = layout_size[c];
    if (nargs != n) {
        PyErr_Format(PyExc_TypeError, "%s takes %d arguments, got %zd", name, n, nargs);
        return -1;
    }
    for (int k = 0; k < n; k++) {
        PyObject *o = args[k];
        if (kinds[k] == 'd') {
            a[k].x = PyFloat_AsDouble(o);
            if (a[k].x == -1.0 && PyErr_Occurred()) {
                PyErr_Clear();
                return fail_type(k, "a float", o);
            }
        } else if (kinds[k] == 'i') {
            a[k].i = PyLong_AsLong(o);
            if (a[k].i == -1 && PyErr_Occurred()) {
                PyErr_Clear();
                return fail_type(k, "an int", o);
            }
        } else if (array(o, k, kinds[k], &a[k])) {
            return -1;
        }
    }
    /* sizes: bind each letter to the first size it stands alone for, then check them all */
    for (int pass = 0; pass < 2; pass++)
        for (int k = 0; k < n; k++) {
            if (kinds[k] == 'd' || kinds[k] == 'i') continue;
            int matrix = kinds[k] != 'v' && kinds[k] != 'o', got[2] = {a[k].rows, a[k].cols};
            for (int j = 0; j < 1 + matrix; j++) {
                const Term *t = &dims[k][j];
                if (pass == 0) {
                    if (t->coef == 1 && t->add == 0 && t->letters[1] == 0 && bound[(unsigned char)t->letters[0]] < 0)
                        bound[(unsigned char)t->letters[0]] = got[j];
                    continue;
                }
                long want = value(t, bound);
                if (want == -1 || want == got[j]) continue;
                if (matrix)
                    PyErr_Format(PyExc_ValueError, "argument %d: %s %ld, got %d (%s: %s)", k,
                                 j ? "columns expected" : "rows expected", want, got[j], name, text);
                else
                    PyErr_Format(PyExc_ValueError, "argument %d: %ld entries expected, got %d", k, want, got[j]);
                return -1;
            }
        }
    if (bound['N'] > MAX_POINTS || bound['m'] > 2 * MAX_POINTS || bound['n'] > MAX_JOINTS) {
        PyErr_Format(PyExc_ValueError, "%s: at most %d points (%d features) and %d joints", name, MAX_POINTS,
                     2 * MAX_POINTS, MAX_JOINTS);
        return -1;
    }
    return 0;
}

static Mat as_mat(Arg a)
{
    return mat(a.d, a.rows, a.cols, a.lay);
}

#define KERNEL(name, text)                                                                                 \
    static PyObject *k_##name(PyObject *self, PyObject *const *args, Py_ssize_t nargs)                   \
    {                                                                                                     \
        static Sig sig; /* compiled on the first call */                                                  \
        Arg a[MAX_ARGS];                                                                                  \
        if (sig.n == 0) compile_signature(text, &sig);                                                    \
        if (parse(args, nargs, #name, text, &sig, a)) return NULL;                                        \
        return name##_k(a);                                                                               \
    }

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

/* ------------------------------------------------------------------------------------------------------------
 * The kernels: name_(a) on the parsed arguments, then KERNEL(name, signature) */

static PyObject *all_finite_k(Arg *a)
{
    return PyBool_FromLong(all_finite_(a[0].d, a[0].rows));
}

static PyObject *project_with_derivatives_k(Arg *a)
{
    int N = a[0].rows;
    if ((a[1].rows != 1 && a[1].rows != N) || (a[2].rows != 1 && a[2].rows != N)) {
        PyErr_SetString(PyExc_ValueError, "project_with_derivatives: pd and pdd N x 3 or 1 x 3");
        return NULL;
    }
    project_with_derivatives_(a[0].d, N, a[1].d, a[1].rows, a[2].d, a[2].rows, a[3].x, a[4].x, a[5].x, a[6].d, a[7].d,
                              a[8].d);
    Py_RETURN_NONE;
}

static PyObject *interaction_matrix_k(Arg *a)
{
    interaction_matrix_(a[0].d, a[1].d, a[1].rows, a[2].x, a[3].x, a[4].x, a[5].d);
    Py_RETURN_NONE;
}

static PyObject *camera_measure_k(Arg *a)
{
    Mat X = as_mat(a[0]);
    double f = a[2].x, cx = a[3].x, cy = a[4].x, *s = a[7].d, *Z = a[8].d;
    int N = a[1].rows;
    double R[9], p_WC[3], p[3 * MAX_POINTS];
    for (int c = 0; c < 3; c++)
        for (int r = 0; r < 3; r++) R[3 * c + r] = AT(X, r, c); /* column-major, as RotationMatrix.matrix() is */
    for (int r = 0; r < 3; r++) p_WC[r] = AT(X, r, 3);
    points_in_camera(mat(R, 3, 3, 'F'), p_WC, a[1].d, N, p);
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
    return PyBool_FromLong(visible(s, Z, N, a[5].x, a[6].x));
}

static PyObject *translating_camera_features_k(Arg *a)
{
    translating_camera_features_(as_mat(a[0]), a[1].d, a[2].d, a[3].d, a[4].d, a[4].rows, a[5].x, a[6].x, a[7].x,
                                 a[8].d, a[9].d, a[10].d, a[11].d);
    Py_RETURN_NONE;
}

static PyObject *desired_tool_position_k(Arg *a)
{
    double t = a[0].x, *P = a[1].d, *p = a[2].d, *v = a[3].d, *acc = a[4].d;
    double hold_end = P[PATH[P_HOLD]], approach_end = P[PATH[P_APPROACH]], c = P[PATH[P_CUBIC]];
    for (int i = 0; i < 3; i++) {
        v[i] = 0.0;
        acc[i] = 0.0;
    }
    if (t < hold_end) {
        for (int i = 0; i < 3; i++) p[i] = P[PATH[P_TARGET] + i];
        if (t < approach_end) {
            double d = approach_end - t;
            p[2] += c * pow(d, 3.0);
            v[2] = -3.0 * c * pow(d, 2.0);
            acc[2] = 6.0 * c * d;
        }
        Py_RETURN_NONE;
    }
    double R = P[PATH[P_RADIUS]], w = P[PATH[P_RATE]], th = w * (t - hold_end), *center = P + PATH[P_CENTER];
    double sn = sin(th), cs = cos(th);
    p[0] = center[0] + R * sn;
    p[1] = center[1] + R * cs;
    p[2] = center[2];
    v[0] = R * w * cs;
    v[1] = -R * w * sn;
    v[2] = 0.0;
    acc[0] = -R * w * w * sn;
    acc[1] = -R * w * w * cs;
    acc[2] = 0.0;
    Py_RETURN_NONE;
}

static PyObject *reference_features_k(Arg *a)
{
    double *p_TC_W = a[1].d, *p_d = a[2].d, *v_d = a[3].d, *a_d = a[4].d, *n_W = a[5].d, *out = a[13].d;
    double e = a[7].x, ed = a[8].x, edd = a[9].x;
    int N = a[6].rows, m = 2 * N;
    double p[3], v[3], acc[3], p_WC[3], Z[MAX_POINTS];
    for (int i = 0; i < 3; i++) {
        p[i] = p_d[i] - e * n_W[i];
        v[i] = v_d[i] - ed * n_W[i];
        acc[i] = a_d[i] - edd * n_W[i];
        p_WC[i] = p[i] + p_TC_W[i];
    }
    translating_camera_features_(as_mat(a[0]), p_WC, v, acc, a[6].d, N, a[10].x, a[11].x, a[12].x, out, out + m,
                                 out + 2 * m, Z);
    for (int i = 0; i < 3; i++) out[3 * m + i] = p[i];
    Py_RETURN_NONE;
}

static PyObject *admittance_step_k(Arg *a)
{
    double *Bd = a[1].d, *x = a[2].d, k_p = a[5].x, k_j = a[6].x, period = a[7].x, *out = a[8].d;
    double e_f = a[3].x - a[4].x;
    if (!isfinite(e_f)) Py_RETURN_FALSE;
    double e = x[ADMITTANCE[X_E]], ed = x[ADMITTANCE[X_ED]], integral = x[ADMITTANCE[X_INT]];
    double u = k_p * e_f + k_j * integral, x2[2] = {e, ed}, y[2];
    dot_mv(as_mat(a[0]), x2, y);
    y[0] = y[0] + Bd[0] * u;
    y[1] = y[1] + Bd[1] * u;
    out[ADMITTANCE[X_E]] = y[0];
    out[ADMITTANCE[X_ED]] = y[1];
    out[ADMITTANCE[X_INT]] = integral + e_f * period;
    out[ADMITTANCE[X_EDD]] = (y[1] - ed) / period;
    Py_RETURN_TRUE;
}

static PyObject *feature_kinematics_k(Arg *a)
{
    Mat J_WC = as_mat(a[0]), J_C = as_mat(a[8]);
    double *v = a[1].d, *s = a[2].d, *Z = a[3].d, *A = a[4].d, f = a[5].x, cx = a[6].x, cy = a[7].x;
    int n = J_WC.cols, N = a[3].rows, m = 2 * N;
    for (int c = 0; c < n; c++)
        for (int r = 0; r < 3; r++) {
            J_C.d[6 * c + r] = AT(J_WC, 3 + r, c);
            J_C.d[6 * c + 3 + r] = AT(J_WC, r, c);
        }
    double L[12 * MAX_POINTS];
    interaction_matrix_(s, Z, N, f, cx, cy, L);
    dot_mm(mat(L, m, 6, 'C'), J_C, a[9].d);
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
    project_with_derivatives_(p, N, pdot, N, pddot, N, f, cx, cy, s_p, a[10].d, a[11].d);
    Py_RETURN_NONE;
}

/* J_sᵀJ_s and J_sᵀb into JtJ (n x n, row-major) and Jtb, as np.dot(J_s.T, ...) computes them. */
static void normal_equations(Mat J_s, const double *b, double *JtJ, double *Jtb)
{
    Mat Jt = transposed(J_s);
    dot_mm(Jt, J_s, JtJ);
    dot_mv(Jt, b, Jtb);
}

static PyObject *sliding_mode_law_k(Arg *a)
{
    const double *s = a[0].d, *s_r = a[1].d, *s_r_dot = a[2].d, *s_r_ddot = a[3].d, *xi1 = a[4].d, *xi2 = a[5].d;
    const double *xi1_dot = a[6].d, *s_dot = a[7].d, *Jdot = a[8].d, *k = a[10].d, *P = a[11].d;
    double *e_c = a[13].d, *r = a[14].d, *k_used = a[15].d, *b = a[16].d;
    long law = a[12].i;
    int m = a[0].rows;
    const double *lam = P + SLIDING[S_LAM] * m, *phi = P + SLIDING[S_PHI] * m, *h1 = P + SLIDING[S_H1] * m;
    const double *h2 = P + SLIDING[S_H2] * m, *gain = P + SLIDING[S_A] * m;
    double e_c_dot[2 * MAX_POINTS];
    for (int i = 0; i < m; i++) {
        e_c[i] = (s[i] - s_r[i]) - xi1[i];
        e_c_dot[i] = (s_dot[i] - s_r_dot[i]) - xi1_dot[i];
        r[i] = e_c_dot[i] + lam[i] * e_c[i];
        k_used[i] = law == LAW_STATIC ? gain[i] * fabs(r[i]) : k[i];
    }
    for (int i = 0; i < m; i++) {
        double v_cmd = s_r_ddot[i] - h1[i] * xi1_dot[i] - h2[i] * xi2[i] - lam[i] * e_c_dot[i];
        v_cmd = v_cmd - k_used[i] * np_sign(r[i]) - phi[i] * r[i];
        b[i] = v_cmd - Jdot[i];
    }
    normal_equations(as_mat(a[9]), b, a[17].d, a[18].d);
    Py_RETURN_NONE;
}

static PyObject *computed_torque_k(Arg *a)
{
    double *qdd = a[1].d, *Cv = a[2].d, *tau_g = a[3].d, *n_W = a[5].d, F_n = a[6].x, *tau = a[7].d;
    int n = a[7].rows;
    double Fn[3], Mq[MAX_JOINTS], JF[MAX_JOINTS];
    for (int i = 0; i < 3; i++) Fn[i] = F_n * n_W[i];
    dot_mv(as_mat(a[0]), qdd, Mq);
    dot_mv(transposed(as_mat(a[4])), Fn, JF);
    int ok = 1;
    for (int i = 0; i < n; i++) {
        tau[i] = Mq[i] + Cv[i] - tau_g[i] - JF[i];
        ok = ok && isfinite(tau[i]);
    }
    return PyBool_FromLong(ok);
}

static PyObject *update_gain_k(Arg *a)
{
    double *k = a[0].d, *r = a[1].d, *G = a[3].d, period = a[4].x, *k_next = a[5].d;
    long law = a[2].i;
    int m = a[0].rows;
    const double *decay = G + GAIN[G_DECAY] * m, *leak = G + GAIN[G_LEAK] * m, *gain = G + GAIN[G_A] * m;
    for (int i = 0; i < m; i++) {
        double ar = fabs(r[i]);
        if (law == LAW_LEAKAGE)
            k_next[i] = decay[i] * k[i] + leak[i] * ar;
        else if (law == LAW_INTEGRAL)
            k_next[i] = k[i] + gain[i] * ar * period;
        else
            k_next[i] = gain[i] * ar;
    }
    Py_RETURN_NONE;
}

static PyObject *pvfc_vision_k(Arg *a)
{
    double *s = a[0].d, *s_d = a[1].d, *s_d_dot = a[2].d, *s_d_ddot = a[3].d, *s_dot = a[4].d, *Jdot = a[5].d;
    double K_dv = a[6].x, K_pv = a[7].x, *e_s = a[9].d, *b = a[10].d;
    for (int i = 0; i < a[0].rows; i++) {
        e_s[i] = s[i] - s_d[i];
        double a_vision = s_d_ddot[i] - K_dv * (s_dot[i] - s_d_dot[i]) - K_pv * e_s[i];
        b[i] = a_vision - Jdot[i];
    }
    normal_equations(as_mat(a[8]), b, a[11].d, a[12].d);
    Py_RETURN_NONE;
}

static void cross(const double *a, const double *b, double *out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* The contact force on the tool in world: the weld's reaction less the tool's weight and inertia. */
static PyObject *contact_force_k(Arg *a)
{
    Mat X = as_mat(a[0]);
    double *f_reaction = a[1].d, *p_T = a[2].d, *w = a[3].d, *A = a[4].d, mass = a[5].x, *g = a[6].d, *f = a[8].d;
    double R[9], f_W[3], p_W[3], c1[3], c2[3], c3[3];
    for (int c = 0; c < 3; c++)
        for (int r = 0; r < 3; r++) R[3 * c + r] = AT(X, r, c); /* column-major, as RotationMatrix.matrix() is */
    Mat RW = mat(R, 3, 3, 'F');
    dot_mv(RW, f_reaction, f_W);
    dot_mv(RW, p_T, p_W);
    const double *alpha = A, *acc = A + 3;
    cross(alpha, p_W, c1);
    cross(w, p_W, c2);
    cross(w, c2, c3);
    for (int i = 0; i < 3; i++) {
        double a_cm = acc[i] + (c1[i] + c3[i]);
        f[i] = mass * (a_cm - g[i]) - f_W[i];
    }
    return PyFloat_FromDouble(ddot_(3, a[7].d, f));
}

static PyObject *adm_advance_k(Arg *a)
{
    double *xi = a[0].d, *dtau = a[1].d, *G = a[2].d, *T = a[3].d, *out = a[4].d;
    int m = a[3].cols, n = a[1].rows;
    int any_dtau = 0;
    for (int j = 0; j < n; j++) any_dtau = any_dtau || dtau[j] != 0.0;
    double dr[2 * MAX_POINTS];
    if (any_dtau)
        dot_mv(mat(G, m, n, 'C'), dtau, dr);
    else
        memset(dr, 0, sizeof(double) * (size_t)m);
    const double *a1 = T + ADM[T_A1] * m, *c12 = T + ADM[T_C12] * m, *g1 = T + ADM[T_G1] * m;
    const double *a2 = T + ADM[T_A2] * m, *g2 = T + ADM[T_G2] * m, *minus_h1 = T + ADM[T_MINUS_H1] * m;
    for (int i = 0; i < m; i++) {
        double x1 = a1[i] * xi[i] + c12[i] * xi[m + i] + g1[i] * dr[i];
        double x2 = a2[i] * xi[m + i] + g2[i] * dr[i];
        out[i] = x1;
        out[m + i] = x2;
        out[2 * m + i] = minus_h1[i] * x1 + x2;
    }
    Py_RETURN_NONE;
}

static PyObject *saturate_k(Arg *a)
{
    double *tau = a[0].d, *lo = a[1].d, *hi = a[2].d, fraction = a[3].x, *w = a[4].d, *out = a[5].d;
    for (int i = 0; i < a[0].rows; i++) {
        double x = np_minimum(np_maximum(tau[i], lo[i]), hi[i]);
        out[i] = fraction > 0.0 ? x + fraction * fabs(x) * w[i] : x;
    }
    Py_RETURN_NONE;
}

static PyObject *saturation_loss_k(Arg *a)
{
    double *tau = a[0].d, *lo = a[1].d, *hi = a[2].d, *out = a[3].d;
    for (int i = 0; i < a[0].rows; i++) out[i] = np_minimum(np_maximum(tau[i], lo[i]), hi[i]) - tau[i];
    Py_RETURN_NONE;
}

/* The signatures (parse()): argument names and meanings are those of drake_vsadmit/model/reference_kernels.py. */
KERNEL(all_finite, "v?")
KERNEL(project_with_derivatives, "CN,3 C?,3 C?,3 d d d o2N o2N o2N")
KERNEL(interaction_matrix, "v2N vN d d d W2N,6")
KERNEL(camera_measure, "F3,4 CN,3 d d d d d o2N oN")
KERNEL(translating_camera_features, "C3,3 v3 v3 v3 CN,3 d d d o2N o2N o2N oN")
KERNEL(desired_tool_position, "d vP o3 o3 o3")
KERNEL(reference_features, "C3,3 v3 v3 v3 v3 v3 CN,3 d d d d d d o6N+3")
KERNEL(admittance_step, "C2,2 v2 vX d d d d d oX")
KERNEL(feature_kinematics, "F6,n vn v2N vN v6 d d d X6,n W2N,n o2N o2N")
KERNEL(sliding_mode_law, "vm vm vm vm vm vm vm vm vm Cm,n vm CS,m i om om om om Wn,n on")
KERNEL(computed_torque, "An,n vn vn vn F3,n v3 d on")
KERNEL(update_gain, "vm vm i CG,m d om")
KERNEL(pvfc_vision, "vm vm vm vm vm vm d d Cm,n om om Wn,n on")
KERNEL(contact_force, "F3,4 v3 v3 v3 v6 d v3 v3 o3")
KERNEL(adm_advance, "v2m vn vmn CT,m W3,m")
KERNEL(saturate, "vn vn vn d vn on")
KERNEL(saturation_loss, "vn vn vn on")

#define K(name) {#name, (PyCFunction)(void (*)(void))k_##name, METH_FASTCALL, "drake_vsadmit.model.reference_kernels." #name ", compiled."}

static PyMethodDef methods[] = {
    K(all_finite), K(project_with_derivatives), K(interaction_matrix), K(camera_measure),
    K(translating_camera_features), K(desired_tool_position), K(reference_features), K(admittance_step),
    K(feature_kinematics), K(sliding_mode_law), K(computed_torque), K(update_gain), K(pvfc_vision),
    K(contact_force), K(adm_advance), K(saturate), K(saturation_loss), {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_kernels", "The blocks' per-tick mathematics in C (see drake_vsadmit.model.kernels).",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__kernels(void)
{
    import_array();
    if (import_blas() != 0 || import_layouts() != 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    if (PyModule_AddIntConstant(m, "MAX_POINTS", MAX_POINTS) || PyModule_AddIntConstant(m, "MAX_JOINTS", MAX_JOINTS)) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
