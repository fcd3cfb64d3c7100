/*
 * _result_writer: the node's whole answer to a CoM query on a polygon model, in C99: the
 * ros layer's own extension module (robust_equilibrium_ros.ros._result_writer; its
 * Python face is ros/result_writer.py). It owns the ROS wire format of the result (the
 * PointCloud2 of msg_defs/EquilibriumResult.msg); the core's C files measure distances
 * (_distances.h) and know nothing of it.
 *
 *   answer_query(query, poses_offset, count, big_endian, head, fields, rows, pieces,
 *                aligned, region, tolerance, stance_sec, stance_nanosec[, stride])
 *   QueryAnswerer(rows, pieces, aligned, region, tolerance, stance_sec, stance_nanosec,
 *                 fields, frame_id, max_count)(message)
 *       the same answer for a whole serialized CoM query (a PoseArray) on one stance:
 *       the region checked and laid out once per stance, the message's header read
 *       here; None for any message that the Python path must look at.
 *
 * The module exports the layout it writes (POINT_STEP, POSE_BYTES, FIELD_OFFSETS,
 * STATUS_INVALID_COM), so that cdr.py's field table is built from these very numbers.
 * Every length, offset and value it reads is checked here again, so no input can make it
 * read or write out of bounds. No third-party library.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "../_arrays.h"
#include "../_distances.h"
#include "../_gil.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "_cdr_bytes.h"

/* a geometry_msgs/Pose of the query: position x y z, orientation x y z w (float64) */
#define POSE_BYTES 56
/* one CoM x y z (float64): the least stride between two; strides beyond STRIDE_LIMIT are
 * refused (no message spaces its CoMs a megabyte apart) */
#define COM_BYTES 24
#define STRIDE_LIMIT (1 << 20)
/* one result point (msg_defs/EquilibriumResult.msg): every member on an offset that is a
 * multiple of its size, so that a C++ reader can overlay the plain struct */
#define POINT_STEP 48
#define X_OFFSET 0                 /* float64 [m] */
#define Y_OFFSET 8                 /* float64 [m] */
#define Z_OFFSET 16                /* float64 [m] */
#define EQUILIBRIUM_OFFSET 24      /* uint8: 1 in robust equilibrium */
#define STATUS_OFFSET 25           /* uint8: the point's Status (0 answered) */
#define STANCE_SEC_OFFSET 28       /* uint32: the answering stance's stamp */
#define MARGIN_OFFSET 32           /* float64 [m]: signed distance to the region */
#define STANCE_NANOSEC_OFFSET 40   /* uint32 */
/* report_force_margin: the same point plus force_margin float64 [N] at byte 48 */
#define FORCE_MARGIN_OFFSET 48
#define POINT_STEP_WITH_FORCE_MARGIN 56
/* the point's status when a CoM coordinate is NaN or inf (engine.Status.INVALID_COM) */
#define STATUS_INVALID_COM 1

/* 1 on a little-endian host (folded at compile time): the wire's order is then memory
 * order, and a value is copied as is. Byte by byte instead, the compiler assembled each
 * float64 in a register and stored pairs of them through the stack, where the 16-byte
 * reload of two 8-byte stores stalled (store forwarding): ~30 % of the writer's time. */
static int host_little_endian(void)
{
    const uint16_t one = 1;
    unsigned char first;
    memcpy(&first, &one, 1);
    return first == 1;
}

static void put_u32(unsigned char *out, uint32_t value)
{
    if (host_little_endian()) {
        memcpy(out, &value, 4);
        return;
    }
    for (int i = 0; i < 4; ++i) out[i] = (unsigned char)(value >> (8 * i));
}

static void put_f64(unsigned char *out, double value)
{
    if (host_little_endian()) {
        memcpy(out, &value, 8);
        return;
    }
    uint64_t bits;
    memcpy(&bits, &value, 8);
    for (int i = 0; i < 8; ++i) out[i] = (unsigned char)(bits >> (8 * i));
}

/* A float64 stored little (or big) endian. */
static double get_f64_le(const unsigned char *in)
{
    double value;
    if (host_little_endian()) {
        memcpy(&value, in, 8);
        return value;
    }
    uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) bits |= (uint64_t)in[i] << (8 * i);
    memcpy(&value, &bits, 8);
    return value;
}

static double get_f64_be(const unsigned char *in)
{
    uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) bits |= (uint64_t)in[7 - i] << (8 * i);
    double value;
    memcpy(&value, &bits, 8);
    return value;
}

/* The count points at `cursor`: each CoM (x, y, z at `poses`, `stride` bytes apart),
 * its signed distance to the region (rows/pieces when region is REGION_POLYGON), the
 * verdict and the stance's stamp; a CoM with a NaN or inf coordinate gets
 * STATUS_INVALID_COM and margin NaN. With force_margins (count float64 [N], else NULL) the
 * points are POINT_STEP_WITH_FORCE_MARGIN bytes and carry force_margins[k] at
 * FORCE_MARGIN_OFFSET, NaN where the status is not 0 (the general path's rule). Touches no
 * Python object. Returns how many got STATUS_INVALID_COM. */
static Py_ssize_t write_points(const unsigned char *poses, Py_ssize_t stride, int big_endian,
                               Py_ssize_t count, int region, const Rows *columns, const double *pieces,
                               Py_ssize_t q, int aligned, double tolerance,
                               uint32_t stance_sec, uint32_t stance_nanosec,
                               const double *force_margins, unsigned char *cursor)
{
    Py_ssize_t invalid = 0;
    const Py_ssize_t step = force_margins != NULL ? POINT_STEP_WITH_FORCE_MARGIN : POINT_STEP;
    double xs[DISTANCE_BLOCK], ys[DISTANCE_BLOCK], margins[DISTANCE_BLOCK];
    int bad[DISTANCE_BLOCK];
    for (Py_ssize_t k = 0; k < count; k += DISTANCE_BLOCK) {
        const int block = count - k < DISTANCE_BLOCK ? (int)(count - k) : DISTANCE_BLOCK;
        for (int l = 0; l < block; ++l) {
            const unsigned char *pose = poses + stride * (k + l);
            unsigned char *point = cursor + step * (k + l);
            double x, y, z;
            if (big_endian) {
                x = get_f64_be(pose);
                y = get_f64_be(pose + 8);
                z = get_f64_be(pose + 16);
            } else {
                x = get_f64_le(pose);
                y = get_f64_le(pose + 8);
                z = get_f64_le(pose + 16);
            }
            put_f64(point + X_OFFSET, x);
            put_f64(point + Y_OFFSET, y);
            put_f64(point + Z_OFFSET, z);
            bad[l] = !(isfinite(x) && isfinite(y) && isfinite(z));
            xs[l] = bad[l] ? 0.0 : x;    /* measured, then replaced by NaN */
            ys[l] = bad[l] ? 0.0 : y;
        }
        if (region == REGION_POLYGON)
            block_distances(columns, pieces, q, aligned, xs, ys, block, margins);
        for (int l = 0; l < block; ++l) {
            unsigned char *point = cursor + step * (k + l);
            double margin = region == REGION_EMPTY ? -HUGE_VAL
                            : region == REGION_WHOLE_PLANE ? HUGE_VAL : margins[l];
            if (bad[l]) {
                point[STATUS_OFFSET] = STATUS_INVALID_COM;
                margin = NAN;
                invalid += 1;
            }
            point[EQUILIBRIUM_OFFSET] = margin >= -tolerance ? 1 : 0;
            put_u32(point + STANCE_SEC_OFFSET, stance_sec);
            put_f64(point + MARGIN_OFFSET, margin);
            put_u32(point + STANCE_NANOSEC_OFFSET, stance_nanosec);
            if (force_margins != NULL)
                put_f64(point + FORCE_MARGIN_OFFSET, bad[l] ? NAN : force_margins[k + l]);
        }
    }
    return invalid;
}

/* The serialized result cloud: `head` (the query's header bytes, encapsulation included),
 * padding to 4 (from the payload start, byte 4), height 1, width count, the `fields`
 * bytes, is_bigendian pad3 point_step row_step data_length, the write_points points,
 * is_dense. The caller has checked every length and the region; NULL with MemoryError. */
static PyObject *build_result(const unsigned char *head, Py_ssize_t head_length,
                              const unsigned char *fields, Py_ssize_t fields_length,
                              const unsigned char *poses, Py_ssize_t stride, int big_endian,
                              Py_ssize_t count, int region, const Rows *columns,
                              const double *pieces, Py_ssize_t q, int aligned,
                              double tolerance, uint32_t stance_sec, uint32_t stance_nanosec,
                              const double *force_margins, Py_ssize_t *invalid)
{
    const Py_ssize_t step = force_margins != NULL ? POINT_STEP_WITH_FORCE_MARGIN : POINT_STEP;
    Py_ssize_t pad = (4 - (head_length - 4) % 4) % 4;
    Py_ssize_t size = head_length + pad + 8 + fields_length + 16 + step * count + 1;
    PyObject *result = PyBytes_FromStringAndSize(NULL, size);
    if (result == NULL) return NULL;
    unsigned char *out = (unsigned char *)PyBytes_AS_STRING(result);
    memset(out, 0, (size_t)size);
    memcpy(out, head, (size_t)head_length);
    unsigned char *cursor = out + head_length + pad;
    put_u32(cursor, 1);
    put_u32(cursor + 4, (uint32_t)count);
    memcpy(cursor + 8, fields, (size_t)fields_length);
    cursor += 8 + fields_length;
    put_u32(cursor + 4, (uint32_t)step);
    put_u32(cursor + 8, (uint32_t)(step * count));
    put_u32(cursor + 12, (uint32_t)(step * count));
    cursor += 16;
    /* the bytes object is not shared yet and the caller holds the views (_gil.h) */
    PyThreadState *released = gil_release((double)count * (double)(columns->e > 0
                                                                   ? columns->e : 1));
    *invalid = write_points(poses, stride, big_endian, count, region, columns, pieces, q,
                            aligned, tolerance, stance_sec, stance_nanosec, force_margins,
                            cursor);
    gil_take(released);
    out[size - 1] = *invalid == 0 ? 1 : 0;
    return result;
}

static const char answer_doc[] =
"answer_query(query, poses_offset, count, big_endian, head, fields, rows, pieces,\n"
"             aligned, region, tolerance, stance_sec, stance_nanosec, stride=56,\n"
"             force_margins=None)\n"
"    -> (result, invalid)\n\n"
"The node's whole answer to a CoM query on a polygon model, in one call: read `count`\n"
"CoMs (x y z float64) from byte `poses_offset` of the buffer `query`, `stride` >= 24\n"
"bytes apart (the poses of a serialized PoseArray: POSE_BYTES; a Query's (n, 3) array: 24),\n"
"measure each CoM's signed distance to the region, and write the serialized result\n"
"PointCloud2: `head` (the query's header bytes, encapsulation included), padding, height\n"
"1, width count, the constant `fields` bytes, then the 48-byte points (x y z float64,\n"
"equilibrium uint8 @24, status uint8 @25, stance_sec uint32 @28, margin float64 @32,\n"
"stance_nanosec uint32 @40) and is_dense. region: 0 the rows/pieces, 1 empty (margin\n"
"-inf), 2 the whole plane (+inf). A CoM with a NaN or inf coordinate gets status 1,\n"
"margin NaN. equilibrium = margin >= -tolerance. invalid: how many got status 1.\n"
"force_margins: None, or a C-contiguous (count,) float64 array [N] (report_force_margin):\n"
"the points are then 56 bytes, force_margin float64 @48 = force_margins[k], NaN where the\n"
"status is not 0; `fields` must then list that field too.";

static PyObject *answer_query(PyObject *self, PyObject *args)
{
    PyObject *rows_object, *pieces_object;
    Py_buffer query, head, fields, rows_view, pieces_view;
    Py_ssize_t offset, count;
    int big_endian, aligned, region;
    double tolerance;
    unsigned long stance_sec, stance_nanosec;
    Py_ssize_t stride = POSE_BYTES;
    PyObject *force_object = Py_None;
    Py_buffer force_view;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*nnpy*y*OOpidkk|nO", &query, &offset, &count, &big_endian,
                          &head, &fields, &rows_object, &pieces_object, &aligned, &region,
                          &tolerance, &stance_sec, &stance_nanosec, &stride, &force_object))
        return NULL;
    PyObject *result = NULL;
    Py_ssize_t e = 0, q = 0;
    int have_rows = 0, have_pieces = 0, have_force = 0;
    const double *force_margins = NULL;
    /* count records of `stride` bytes, each starting with its CoM, inside the buffer */
    if (offset < 0 || count < 0 || stride < COM_BYTES || stride > STRIDE_LIMIT
        || offset > query.len || count > (query.len - offset) / stride) {
        PyErr_SetString(PyExc_ValueError, "query: the poses do not fit in the message");
        goto release;
    }
    if (region < REGION_POLYGON || region > REGION_WHOLE_PLANE || !(tolerance >= 0.0)
        || !isfinite(tolerance)) {
        PyErr_SetString(PyExc_ValueError, "region, tolerance: out of range");
        goto release;
    }
    if (head.len < 4 || fields.len % 4 != 0
        || count > (PY_SSIZE_T_MAX - 4096) / POINT_STEP_WITH_FORCE_MARGIN) {
        PyErr_SetString(PyExc_ValueError, "head, fields: not a header and a field list");
        goto release;
    }
    have_rows = array_view(rows_object, "rows", ARRAY_FLOAT64, 2, ARRAY_ANY, 3, 0, &rows_view, &e,
                           NULL);
    if (!have_rows) goto release;
    have_pieces = array_view(pieces_object, "pieces", ARRAY_FLOAT64, 2, ARRAY_ANY, 6, 0,
                             &pieces_view, &q, NULL);
    if (!have_pieces) goto release;
    if (force_object != Py_None) {
        /* one margin per CoM, float64, contiguous: anything else is refused here */
        have_force = array_view(force_object, "force_margins", ARRAY_FLOAT64, 1, count, 0, 0,
                                &force_view, NULL, NULL);
        if (!have_force) goto release;
        force_margins = (const double *)force_view.buf;
    }
    const double *rows = (const double *)rows_view.buf;
    const double *pieces = (const double *)pieces_view.buf;
    if (region == REGION_POLYGON && !check_region(rows, e, pieces, q, aligned)) goto release;
    Rows columns = {NULL, NULL, NULL, 0, 0};
    if (!rows_in_columns(rows, e, &columns)) goto release;
    {
        Py_ssize_t invalid = 0;
        PyObject *built = build_result((const unsigned char *)head.buf, head.len,
                                       (const unsigned char *)fields.buf, fields.len,
                                       (const unsigned char *)query.buf + offset, stride,
                                       big_endian, count, region, &columns, pieces, q,
                                       aligned, tolerance, (uint32_t)stance_sec,
                                       (uint32_t)stance_nanosec, force_margins, &invalid);
        free(columns.ax);
        if (built != NULL) result = Py_BuildValue("(Nn)", built, invalid);
    }
release:
    if (have_rows) PyBuffer_Release(&rows_view);
    if (have_pieces) PyBuffer_Release(&pieces_view);
    if (have_force) PyBuffer_Release(&force_view);
    PyBuffer_Release(&query);
    PyBuffer_Release(&head);
    PyBuffer_Release(&fields);
    return result;
}

/* ------------------------------------------------------------------ QueryAnswerer */
#define MAX_FRAME_ID 65536  /* cdr.py's bound: a longer string means garbage bytes */

typedef struct {
    PyObject_HEAD
    Rows columns;           /* the region's rows in columns; owns columns.ax */
    double *pieces;         /* (q, 6), a copy; NULL when q == 0 */
    Py_ssize_t q, max_count;
    int aligned, region;
    double tolerance;
    uint32_t stance_sec, stance_nanosec;
    PyObject *fields;       /* bytes: the result's PointField block */
    PyObject *frame_id;     /* bytes: the stance's frame_id, ASCII, no NUL */
} QueryAnswerer;

static void answerer_dealloc(QueryAnswerer *self)
{
    free(self->columns.ax);
    free(self->pieces);
    Py_XDECREF(self->fields);
    Py_XDECREF(self->frame_id);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyObject *answerer_new(PyTypeObject *type, PyObject *args, PyObject *kwargs)
{
    PyObject *rows_object, *pieces_object, *fields, *frame_id;
    int aligned, region;
    double tolerance;
    unsigned long stance_sec, stance_nanosec;
    Py_ssize_t max_count;
    static char *names[] = {"rows", "pieces", "aligned", "region", "tolerance", "stance_sec",
                            "stance_nanosec", "fields", "frame_id", "max_count", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOpidkkSSn:QueryAnswerer", names,
                                     &rows_object, &pieces_object, &aligned, &region,
                                     &tolerance, &stance_sec, &stance_nanosec, &fields,
                                     &frame_id, &max_count))
        return NULL;
    if (region < REGION_POLYGON || region > REGION_WHOLE_PLANE || !(tolerance >= 0.0)
        || !isfinite(tolerance)) {
        PyErr_SetString(PyExc_ValueError, "region, tolerance: out of range");
        return NULL;
    }
    if (stance_sec > UINT32_MAX || stance_nanosec > UINT32_MAX) {
        PyErr_SetString(PyExc_ValueError, "stance_sec, stance_nanosec: not uint32");
        return NULL;
    }
    if (PyBytes_GET_SIZE(fields) % 4 != 0) {
        PyErr_SetString(PyExc_ValueError, "fields: not a field list");
        return NULL;
    }
    const char *name = PyBytes_AS_STRING(frame_id);
    Py_ssize_t name_length = PyBytes_GET_SIZE(frame_id);
    int ascii = name_length < MAX_FRAME_ID;
    for (Py_ssize_t i = 0; i < name_length && ascii; ++i)
        ascii = name[i] != 0 && (unsigned char)name[i] <= 0x7f;
    if (!ascii) {
        PyErr_SetString(PyExc_ValueError, "frame_id: not an ASCII name without NUL");
        return NULL;
    }
    if (max_count < 0) {
        PyErr_SetString(PyExc_ValueError, "max_count: negative");
        return NULL;
    }
    /* no more CoMs than answer_query takes in one result */
    if (max_count > (PY_SSIZE_T_MAX - 4096) / POINT_STEP_WITH_FORCE_MARGIN)
        max_count = (PY_SSIZE_T_MAX - 4096) / POINT_STEP_WITH_FORCE_MARGIN;
    Py_buffer rows_view, pieces_view;
    Py_ssize_t e = 0, q = 0;
    if (!array_view(rows_object, "rows", ARRAY_FLOAT64, 2, ARRAY_ANY, 3, 0, &rows_view, &e,
                    NULL))
        return NULL;
    if (!array_view(pieces_object, "pieces", ARRAY_FLOAT64, 2, ARRAY_ANY, 6, 0, &pieces_view,
                    &q, NULL)) {
        PyBuffer_Release(&rows_view);
        return NULL;
    }
    QueryAnswerer *self = NULL;
    const double *rows = (const double *)rows_view.buf;
    const double *pieces = (const double *)pieces_view.buf;
    if (region == REGION_POLYGON && !check_region(rows, e, pieces, q, aligned)) goto release;
    self = (QueryAnswerer *)type->tp_alloc(type, 0);
    if (self == NULL) goto release;
    /* tp_alloc zeroes: a partly built answerer deallocates cleanly */
    if (!rows_in_columns(rows, e, &self->columns)) goto failed;
    if (q > 0) {
        self->pieces = (double *)malloc((size_t)(6 * q) * sizeof(double));
        if (self->pieces == NULL) {
            PyErr_NoMemory();
            goto failed;
        }
        memcpy(self->pieces, pieces, (size_t)(6 * q) * sizeof(double));
    }
    self->q = q;
    self->max_count = max_count;
    self->aligned = aligned;
    self->region = region;
    self->tolerance = tolerance;
    self->stance_sec = (uint32_t)stance_sec;
    self->stance_nanosec = (uint32_t)stance_nanosec;
    Py_INCREF(fields);
    self->fields = fields;
    Py_INCREF(frame_id);
    self->frame_id = frame_id;
    goto release;
failed:
    Py_CLEAR(self);
release:
    PyBuffer_Release(&rows_view);
    PyBuffer_Release(&pieces_view);
    return (PyObject *)self;
}

/* Where the poses of `in` (size bytes) lie when it is a CoM query this answerer answers:
 * little endian without encapsulation options, an ASCII frame_id with its NUL (the bytes
 * cdr.encode_header writes, as _stance_reader.locate_poses takes them) equal to the
 * stance's, 1 to max_count poses within the size. 0 otherwise. */
static int locate_query(const QueryAnswerer *self, const unsigned char *in, Py_ssize_t size,
                        Py_ssize_t *header_end, Py_ssize_t *offset, Py_ssize_t *count)
{
    if (size < PAYLOAD + 12 || in[0] != 0x00 || in[1] != 0x01 || in[2] || in[3]) return 0;
    uint32_t length = get_u32(in + PAYLOAD + 8);
    Py_ssize_t name_length = PyBytes_GET_SIZE(self->frame_id);
    /* the stance's frame_id is ASCII without NUL: equal bytes are an ASCII name */
    if ((Py_ssize_t)length != name_length + 1 || (Py_ssize_t)length > size - (PAYLOAD + 12))
        return 0;
    const unsigned char *name = in + PAYLOAD + 12;
    if (name[name_length] != 0
        || memcmp(name, PyBytes_AS_STRING(self->frame_id), (size_t)name_length) != 0)
        return 0;
    *header_end = PAYLOAD + 12 + (Py_ssize_t)length;
    Py_ssize_t count_at = align(*header_end, 4);
    if (count_at + 4 > size) return 0;
    uint32_t poses = get_u32(in + count_at);
    if (poses == 0 || (Py_ssize_t)poses > self->max_count) return 0;
    *offset = align(count_at + 4, 8);
    *count = (Py_ssize_t)poses;
    return *offset <= size && *count <= (size - *offset) / POSE_BYTES;
}

static PyObject *answerer_call(QueryAnswerer *self, PyObject *args, PyObject *kwargs)
{
    PyObject *message;
    static char *names[] = {"message", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O:QueryAnswerer", names, &message))
        return NULL;
    Py_buffer view;
    if (PyObject_GetBuffer(message, &view, PyBUF_SIMPLE) < 0) {
        PyErr_Clear();
        Py_RETURN_NONE;  /* not bytes: the Python path says what it is */
    }
    const unsigned char *in = (const unsigned char *)view.buf;
    Py_ssize_t header_end, offset, count, invalid = 0;
    PyObject *answer = NULL;
    if (!locate_query(self, in, view.len, &header_end, &offset, &count)) {
        Py_INCREF(Py_None);
        answer = Py_None;
    } else {
        PyObject *built = build_result(in, header_end,
                                       (const unsigned char *)PyBytes_AS_STRING(self->fields),
                                       PyBytes_GET_SIZE(self->fields), in + offset, POSE_BYTES,
                                       0, count, self->region, &self->columns, self->pieces,
                                       self->q, self->aligned, self->tolerance,
                                       self->stance_sec, self->stance_nanosec, NULL, &invalid);
        if (built != NULL) answer = Py_BuildValue("(Nnn)", built, count, invalid);
    }
    PyBuffer_Release(&view);
    return answer;
}

static const char answerer_doc[] =
"QueryAnswerer(rows, pieces, aligned, region, tolerance, stance_sec, stance_nanosec,\n"
"              fields, frame_id, max_count)\n\n"
"answer_query for whole serialized CoM queries (PoseArray) on one stance, the region\n"
"(rows, pieces, aligned, region as answer_query takes them) checked and laid out once.\n"
"frame_id: the stance's frame (ASCII bytes, no NUL); max_count: the most CoMs answered.\n\n"
"answerer(message) -> None or (result, count, invalid)\n"
"    answer_query(message, offset, count, False, message[:header_end], fields, ...)\n"
"    for a little-endian message (no encapsulation options) in the stance's frame with\n"
"    1..max_count poses; None for any other message (the Python path decides).";

static PyTypeObject QueryAnswererType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "robust_equilibrium_ros.ros._result_writer.QueryAnswerer",
    .tp_basicsize = sizeof(QueryAnswerer),
    .tp_dealloc = (destructor)answerer_dealloc,
    .tp_call = (ternaryfunc)answerer_call,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = answerer_doc,
    .tp_new = answerer_new,
};

static PyMethodDef writer_methods[] = {
    {"answer_query", answer_query, METH_VARARGS, answer_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef writer_module = {
    PyModuleDef_HEAD_INIT, "_result_writer",
    "The node's result cloud for a CoM query in one C call (see ros/result_writer.py).", -1,
    writer_methods, NULL, NULL, NULL, NULL,
};

/* the layout above as module constants: cdr.py's field table is built from them */
static int add_layout(PyObject *module)
{
    static const struct { const char *name; int offset; } fields[] = {
        {"x", X_OFFSET}, {"y", Y_OFFSET}, {"z", Z_OFFSET},
        {"equilibrium", EQUILIBRIUM_OFFSET}, {"status", STATUS_OFFSET},
        {"stance_sec", STANCE_SEC_OFFSET}, {"margin", MARGIN_OFFSET},
        {"stance_nanosec", STANCE_NANOSEC_OFFSET},
    };
    if (PyModule_AddIntConstant(module, "POINT_STEP", POINT_STEP) < 0
        || PyModule_AddIntConstant(module, "POSE_BYTES", POSE_BYTES) < 0
        || PyModule_AddIntConstant(module, "COM_BYTES", COM_BYTES) < 0
        || PyModule_AddIntConstant(module, "STATUS_INVALID_COM", STATUS_INVALID_COM) < 0
        || PyModule_AddIntConstant(module, "FORCE_MARGIN_OFFSET", FORCE_MARGIN_OFFSET) < 0
        || PyModule_AddIntConstant(module, "POINT_STEP_WITH_FORCE_MARGIN",
                                   POINT_STEP_WITH_FORCE_MARGIN) < 0)
        return 0;
    PyObject *offsets = PyDict_New();
    if (offsets == NULL) return 0;
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; ++i) {
        PyObject *value = PyLong_FromLong(fields[i].offset);
        if (value == NULL || PyDict_SetItemString(offsets, fields[i].name, value) < 0) {
            Py_XDECREF(value);
            Py_DECREF(offsets);
            return 0;
        }
        Py_DECREF(value);
    }
    if (PyModule_AddObject(module, "FIELD_OFFSETS", offsets) < 0) {
        Py_DECREF(offsets);
        return 0;
    }
    return 1;
}

PyMODINIT_FUNC PyInit__result_writer(void)
{
    if (PyType_Ready(&QueryAnswererType) < 0) return NULL;
    PyObject *module = PyModule_Create(&writer_module);
    if (module != NULL && !add_layout(module)) Py_CLEAR(module);
    if (module != NULL) {
        Py_INCREF(&QueryAnswererType);
        if (PyModule_AddObject(module, "QueryAnswerer", (PyObject *)&QueryAnswererType) < 0) {
            Py_DECREF(&QueryAnswererType);
            Py_CLEAR(module);
        }
    }
    return module;
}
