/*
 * _stance_reader: the node's stance message in (and a query's header), its support
 * polygon out, in C99: the ros layer's second extension module
 * (robust_equilibrium_ros.ros._stance_reader; its Python face is ros/stance_reader.py). Like _result_writer.c it knows the ROS wire
 * format (plain CDR behind the 4-byte encapsulation header, cdr.py's docstring); the core
 * knows nothing of it.
 *
 *   read_contacts(data, previous)
 *       a serialized geometry_msgs/PoseArray (the stance on ~/contacts) -> its header,
 *       its poses and the contact frames the core's one-call build takes (points,
 *       normals = each orientation's z axis, tangents = its x axis), and whether the poses
 *       equal `previous` (the active stance's), the frames' bytes (the model cache's key of
 *       the stance) and the lowest point's height, or None: anything this fast path does not
 *       take (big endian, a frame_id that is not ASCII or whose length says 0, no pose,
 *       a NaN or inf, a (nearly) zero quaternion, truncated bytes) goes to cdr.py and
 *       conversions.py, which raise the errors the node logs. Where it answers, it
 *       answers what they answer, bit for bit (test_ros_stance_reader.py: the same
 *       floating-point operations in the same order).
 *   read_stance(data, previous, seen, source, now, window, capacity)
 *       the node's stance intake in one call: its twin filter (engine.TwinFilter's
 *       is_twin on its table `seen`), then read_contacts.
 *   locate_poses(data)
 *       cdr.locate_poses of a CoM query (a PoseArray too): its header and where its
 *       poses lie, or None for what that leaves to cdr.py (the same header rules).
 *   polygon_stamped(head, vertices, height)
 *       a serialized geometry_msgs/PolygonStamped: `head` (a serialized header, as
 *       cdr.encode_header writes it), the (v, 2) float64 vertices [m] at `height` [m] as
 *       float32 Point32s (round to nearest, as rclpy and cdr.encode_polygon_stamped).
 *
 * Nothing here trusts its input: every length and offset is checked against the buffer.
 * No third-party library.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "../_arrays.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "_cdr_bytes.h"

#define POSE_DOUBLES 7      /* position x y z, orientation x y z w */
#define MAX_FRAME_ID 65536  /* cdr.py's bound: a longer string means garbage bytes */
#define MAX_CONTACTS 4096   /* more goes the Python way (no stance has that many) */
#define MIN_QUATERNION_NORM 1e-6  /* conversions.py's _MIN_QUATERNION_NORM */

static void put_u32(unsigned char *out, uint32_t value)
{
    for (int i = 0; i < 4; ++i) out[i] = (unsigned char)(value >> (8 * i));
}

/* conversions.unit_quaternions' usual branch and contact_frames, for one pose: q scaled
 * by its largest |component|, divided by its norm, then the z and x columns of its
 * rotation, n = (2(xz + yw), 2(yz - xw), 1 - 2(xx + yy)), t1 = (1 - 2(yy + zz),
 * 2(xy + zw), 2(xz - yw)), each operation numpy's in numpy's order. 0 when the
 * quaternion is (nearly) zero (the Python path raises then). */
static int contact_frame(const double *pose, double *normal, double *tangent)
{
    double q[4], scale = 0.0;
    for (int i = 0; i < 4; ++i) {
        double a = fabs(pose[3 + i]);
        if (a > scale) scale = a;
    }
    if (!(scale > 0.0)) return 0;
    for (int i = 0; i < 4; ++i) q[i] = pose[3 + i] / scale;
    /* conversions._norms' order of the sum */
    double norm = sqrt((q[0] * q[0] + q[2] * q[2]) + (q[1] * q[1] + q[3] * q[3]));
    if (!(norm * scale > MIN_QUATERNION_NORM)) return 0;
    for (int i = 0; i < 4; ++i) q[i] = q[i] / norm;
    double x = q[0], y = q[1], z = q[2], w = q[3];
    normal[0] = 2.0 * (x * z + y * w);
    normal[1] = 2.0 * (y * z - x * w);
    normal[2] = 1.0 - 2.0 * (x * x + y * y);
    tangent[0] = 1.0 - 2.0 * (y * y + z * z);
    tangent[1] = 2.0 * (x * y + z * w);
    tangent[2] = 2.0 * (x * z - y * w);
    return 1;
}

/* ------------------------------------------------------------------ read_contacts() */
static const char read_contacts_doc[] =
"read_contacts(data, previous) -> None or (sec, nanosec, frame_id, header, same,\n"
"    values, frames, lowest)\n\n"
"A little-endian serialized PoseArray: its stamp, frame_id, its header's bytes\n"
"(encapsulation included), whether its poses equal `previous` (None, a\n"
"C-contiguous float64 buffer of poses, or the values bytearray of an earlier answer),\n"
"a bytearray of float64: poses (k, 7) |\n"
"points (k, 3) | normals (k, 3) | tangents (k, 3), the bytes of its last three\n"
"tables (the model cache's stance key) and the lowest point's z [m]. None for\n"
"anything cdr.py and conversions.py should see.";

/* 1 when the k poses equal the float64 buffer `previous` (== per value, numpy's
 * array_equal), 0 when not, -1 with a ValueError when `previous` is no such buffer */
static int same_poses(PyObject *previous, const double *poses, Py_ssize_t k)
{
    Py_buffer view;
    int same;
    if (previous == Py_None) return 0;
    if (PyByteArray_CheckExact(previous)) {
        /* an earlier answer's values (16 float64 per pose, the poses first): its poses */
        const Py_ssize_t size = PyByteArray_GET_SIZE(previous);
        const double *old = (const double *)PyByteArray_AS_STRING(previous);
        same = size == (Py_ssize_t)(k * 16 * sizeof(double))
               && (uintptr_t)old % sizeof(double) == 0;
        for (Py_ssize_t i = 0; same && i < k * POSE_DOUBLES; ++i) same = old[i] == poses[i];
        return same;
    }
    if (!array_view(previous, "previous", ARRAY_FLOAT64, 2, ARRAY_ANY, POSE_DOUBLES, 0,
                    &view, NULL, NULL))
        return -1;
    same = view.len == (Py_ssize_t)(k * POSE_DOUBLES * sizeof(double));
    const double *old = (const double *)view.buf;
    for (Py_ssize_t i = 0; same && i < k * POSE_DOUBLES; ++i) same = old[i] == poses[i];
    PyBuffer_Release(&view);
    return same;
}

/* the pose count's offset and the frame_id's length, or 0 when the header is not one this
 * path reads (cdr.py decides what it is) */
static int read_header(const unsigned char *in, Py_ssize_t size, Py_ssize_t *count_at,
                       uint32_t *length)
{
    /* little endian, no encapsulation options: the bytes cdr.encode_header writes */
    if (size < PAYLOAD + 12 || in[0] != 0x00 || in[1] != 0x01 || in[2] || in[3]) return 0;
    *length = get_u32(in + PAYLOAD + 8);
    /* 0 (some writers' empty string) is re-encoded by cdr.py; the string's bytes must be
     * what cdr.encode_header writes back (ASCII, a NUL at the end) */
    if (*length == 0 || *length > MAX_FRAME_ID
        || (Py_ssize_t)*length > size - (PAYLOAD + 12))
        return 0;
    const unsigned char *name = in + PAYLOAD + 12;
    for (uint32_t i = 0; i + 1 < *length; ++i)
        if (name[i] > 0x7f) return 0;
    if (name[*length - 1] != 0) return 0;
    *count_at = align(PAYLOAD + 12 + (Py_ssize_t)*length, 4);
    return 1;
}

/* the k poses at `in` into values (poses | points | normals | tangents); 0 when a value is
 * NaN or inf or a quaternion (nearly) zero */
static int read_poses(const unsigned char *in, Py_ssize_t k, double *values)
{
    double *points = values + POSE_DOUBLES * k, *normals = points + 3 * k;
    double *tangents = normals + 3 * k;
    for (Py_ssize_t i = 0; i < POSE_DOUBLES * k; ++i) {
        values[i] = get_f64(in + 8 * i);
        if (!isfinite(values[i])) return 0;
    }
    for (Py_ssize_t i = 0; i < k; ++i) {
        const double *pose = values + POSE_DOUBLES * i;
        memcpy(points + 3 * i, pose, 3 * sizeof(double));
        if (!contact_frame(pose, normals + 3 * i, tangents + 3 * i)) return 0;
    }
    return 1;
}

static PyObject *read_message(PyObject *data, PyObject *previous);

static PyObject *read_contacts(PyObject *self, PyObject *args)
{
    PyObject *data, *previous;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO:read_contacts", &data, &previous)) return NULL;
    return read_message(data, previous);
}

/* read_contacts' answer for `data` (a new reference, Py_None to fall back, NULL with an
 * error: a bad `previous`) */
static PyObject *read_message(PyObject *data, PyObject *previous)
{
    PyObject *values = NULL, *answer = NULL;
    Py_buffer view;
    if (PyObject_GetBuffer(data, &view, PyBUF_SIMPLE) < 0) {
        PyErr_Clear();      /* not bytes: cdr.py says so */
        Py_RETURN_NONE;
    }
    const unsigned char *in = (const unsigned char *)view.buf;
    Py_ssize_t size = view.len, count_at, poses_at;
    uint32_t length;
    if (!read_header(in, size, &count_at, &length) || count_at + 4 > size) goto fallback;
    uint32_t count = get_u32(in + count_at);
    poses_at = align(count_at + 4, 8);
    if (count == 0 || count > MAX_CONTACTS
        || poses_at + (Py_ssize_t)count * POSE_DOUBLES * 8 > size)
        goto fallback;
    Py_ssize_t k = (Py_ssize_t)count;
    values = PyByteArray_FromStringAndSize(NULL, (Py_ssize_t)(16 * k * sizeof(double)));
    if (values == NULL) goto done;
    double *out = (double *)PyByteArray_AS_STRING(values);
    if (!read_poses(in + poses_at, k, out)) goto fallback;
    int same = same_poses(previous, out, k);
    if (same < 0) goto done;
    /* numpy's min of the points' z (a NaN cannot be there: read_poses refused it) */
    const double *points = out + POSE_DOUBLES * k;
    double lowest = points[2];
    for (Py_ssize_t i = 1; i < k; ++i)
        if (points[3 * i + 2] < lowest) lowest = points[3 * i + 2];
    /* (sec, nanosec, frame_id, header bytes, same, values, frames, lowest): the items
     * made one by one (no format string parsed on every new stance) */
    PyObject *items[8] = {
        PyLong_FromLong((long)(int32_t)get_u32(in + PAYLOAD)),
        PyLong_FromUnsignedLong((unsigned long)get_u32(in + PAYLOAD + 4)),
        PyUnicode_DecodeASCII((const char *)in + PAYLOAD + 12, (Py_ssize_t)length - 1,
                              "strict"),
        PyBytes_FromStringAndSize((const char *)in, (Py_ssize_t)(PAYLOAD + 12 + length)),
        PyBool_FromLong(same), values,
        PyBytes_FromStringAndSize((const char *)points, (Py_ssize_t)(9 * k * sizeof(double))),
        PyFloat_FromDouble(lowest)};
    values = NULL;                              /* its reference goes to items[5] */
    int made = 1;
    for (int i = 0; i < 8; ++i) made = made && items[i] != NULL;
    if (made) answer = PyTuple_New(8);
    if (answer != NULL) {
        for (int i = 0; i < 8; ++i) PyTuple_SET_ITEM(answer, i, items[i]);
    } else {
        for (int i = 0; i < 8; ++i) Py_XDECREF(items[i]);
    }
    goto done;
fallback:
    answer = Py_None;
    Py_INCREF(answer);
done:
    Py_XDECREF(values);
    PyBuffer_Release(&view);
    return answer;
}

/* ------------------------------------------------------------------ read_stance() */
static const char read_stance_doc[] =
"read_stance(data, previous, seen, source, now, window, capacity) -> TWIN, None or\n"
"    read_contacts' answer\n\n"
"The node's stance intake in one call: engine.TwinFilter.is_twin(data, source, now) on\n"
"its table `seen` (a dict: message bytes -> (source, arrival [s]), oldest first; the\n"
"same pruning by `capacity` and `window` [s], the same updates), then, when the message\n"
"is no twin, read_contacts(data, previous). `data` must be bytes. TWIN (this module's\n"
"constant) for a twin.";

static PyObject *twin_marker;   /* the TWIN constant */

/* TwinFilter.is_twin on `seen`: 1 a twin, 0 not (seen updated), -1 with an error */
static int twin_check(PyObject *seen, PyObject *data, PyObject *source, double now,
                      double window, Py_ssize_t capacity)
{
    Py_ssize_t excess = PyDict_GET_SIZE(seen) - capacity, position = 0;
    PyObject *key, *value, *stale = NULL;
    /* the oldest first: those beyond the capacity or the window, in one pass */
    while (PyDict_Next(seen, &position, &key, &value)) {
        if (!PyTuple_CheckExact(value) || PyTuple_GET_SIZE(value) != 2) {
            PyErr_SetString(PyExc_TypeError, "seen: values must be (source, time) tuples");
            goto failed;
        }
        /* a float or an int, as TwinFilter takes them (no __float__: no Python code runs
         * while the dict is walked) */
        PyObject *time = PyTuple_GET_ITEM(value, 1);
        if (!PyFloat_CheckExact(time) && !PyLong_CheckExact(time)) {
            PyErr_SetString(PyExc_TypeError, "seen: values must be (source, time) tuples");
            goto failed;
        }
        const double at = PyFloat_CheckExact(time) ? PyFloat_AS_DOUBLE(time)
                                                   : PyLong_AsDouble(time);
        if (at == -1.0 && PyErr_Occurred()) goto failed;
        if (excess < 0 && now - at <= window) break;
        --excess;
        if (stale == NULL && (stale = PyList_New(0)) == NULL) goto failed;
        if (PyList_Append(stale, key) < 0) goto failed;
    }
    for (Py_ssize_t i = 0; stale != NULL && i < PyList_GET_SIZE(stale); ++i)
        if (PyDict_DelItem(seen, PyList_GET_ITEM(stale, i)) < 0) goto failed;
    Py_CLEAR(stale);
    PyObject *earlier = PyDict_GetItemWithError(seen, data);       /* borrowed */
    if (earlier == NULL && PyErr_Occurred()) return -1;
    if (earlier != NULL) {
        if (!PyTuple_CheckExact(earlier) || PyTuple_GET_SIZE(earlier) != 2) {
            PyErr_SetString(PyExc_TypeError, "seen: values must be (source, time) tuples");
            return -1;
        }
        const int other = PyObject_RichCompareBool(PyTuple_GET_ITEM(earlier, 0), source,
                                                   Py_NE);
        if (other < 0 || PyDict_DelItem(seen, data) < 0) return -1;
        if (other) return 1;
    }
    PyObject *at = PyFloat_FromDouble(now);
    PyObject *entry = at == NULL ? NULL : PyTuple_Pack(2, source, at);
    Py_XDECREF(at);
    const int stored = entry != NULL && PyDict_SetItem(seen, data, entry) == 0;
    Py_XDECREF(entry);
    return stored ? 0 : -1;
failed:
    Py_XDECREF(stale);
    return -1;
}

static PyObject *read_stance(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 7) {
        PyErr_Format(PyExc_TypeError, "read_stance() takes exactly 7 arguments (%zd given)",
                     nargs);
        return NULL;
    }
    PyObject *data = args[0], *previous = args[1], *seen = args[2], *source = args[3];
    if (!PyBytes_CheckExact(data) || !PyDict_CheckExact(seen)) {
        PyErr_SetString(PyExc_TypeError, "data, seen: expected bytes and a dict");
        return NULL;
    }
    const double now = PyFloat_AsDouble(args[4]), window = PyFloat_AsDouble(args[5]);
    const Py_ssize_t capacity = PyLong_AsSsize_t(args[6]);
    if (PyErr_Occurred()) return NULL;
    /* a bad `previous` is refused before the message counts as seen (its twin through
     * the other subscription would otherwise be dropped as handled) */
    if (previous != Py_None && !PyByteArray_CheckExact(previous)) {
        Py_buffer view;
        if (!array_view(previous, "previous", ARRAY_FLOAT64, 2, ARRAY_ANY, POSE_DOUBLES, 0,
                        &view, NULL, NULL))
            return NULL;
        PyBuffer_Release(&view);
    }
    const int twin = twin_check(seen, data, source, now, window, capacity);
    if (twin < 0) return NULL;
    if (twin) {
        Py_INCREF(twin_marker);
        return twin_marker;
    }
    return read_message(data, previous);
}

/* ------------------------------------------------------------------ locate_poses() */
static const char locate_poses_doc[] =
"locate_poses(data) -> None or (sec, nanosec, frame_id, header_end, offset, count)\n\n"
"cdr.locate_poses for a little-endian serialized PoseArray (a CoM query): its stamp,\n"
"frame_id, the end of its header, the byte offset of its first pose and the pose count\n"
"(offset and count checked against the size). None for anything cdr.py should see.";

static PyObject *locate_poses(PyObject *self, PyObject *args)
{
    PyObject *data, *answer = NULL;
    Py_buffer view;
    (void)self;
    if (!PyArg_ParseTuple(args, "O:locate_poses", &data)) return NULL;
    if (PyObject_GetBuffer(data, &view, PyBUF_SIMPLE) < 0) {
        PyErr_Clear();
        Py_RETURN_NONE;
    }
    const unsigned char *in = (const unsigned char *)view.buf;
    Py_ssize_t size = view.len, count_at, offset;
    uint32_t length, count = 0;
    int ok = read_header(in, size, &count_at, &length) && count_at + 4 <= size;
    if (ok) {
        count = get_u32(in + count_at);
        /* cdr.locate_poses: the poses 8-aligned after the count, when there are any */
        offset = count ? align(count_at + 4, 8) : count_at + 4;
        ok = offset + (Py_ssize_t)count * POSE_DOUBLES * 8 <= size;
    }
    if (ok)
        answer = Py_BuildValue("(lkNnnk)", (long)(int32_t)get_u32(in + PAYLOAD),
                               (unsigned long)get_u32(in + PAYLOAD + 4),
                               PyUnicode_DecodeASCII((const char *)in + PAYLOAD + 12,
                                                     (Py_ssize_t)length - 1, "strict"),
                               (Py_ssize_t)(PAYLOAD + 12 + length), offset,
                               (unsigned long)count);
    else {
        answer = Py_None;
        Py_INCREF(answer);
    }
    PyBuffer_Release(&view);
    return answer;
}

/* ------------------------------------------------------------------ polygon_stamped() */
/* the serialized PolygonStamped of the serialized header `head` (a bytes object, both
 * callers check) and the v vertices (x, y) float64 at `xy` (any alignment) at `height`;
 * NULL with a ValueError when `head` is shorter than the encapsulation header, or on no
 * memory */
static PyObject *polygon_message(PyObject *head, const unsigned char *xy, Py_ssize_t v,
                                 double height)
{
    const Py_ssize_t length = PyBytes_GET_SIZE(head);
    if (length < PAYLOAD) {
        PyErr_SetString(PyExc_ValueError, "head: shorter than the encapsulation header");
        return NULL;
    }
    Py_ssize_t count_at = align(length, 4);
    PyObject *answer = PyBytes_FromStringAndSize(NULL, count_at + 4 + 12 * v);
    if (answer == NULL) return NULL;
    unsigned char *out = (unsigned char *)PyBytes_AS_STRING(answer);
    memcpy(out, PyBytes_AS_STRING(head), (size_t)length);
    memset(out + length, 0, (size_t)(count_at - length));
    put_u32(out + count_at, (uint32_t)v);
    float z = (float)height;
    for (Py_ssize_t i = 0; i < v; ++i) {
        double corner[2];
        memcpy(corner, xy + 16 * i, sizeof corner);
        float point[3] = {(float)corner[0], (float)corner[1], z};
        uint32_t bits[3];
        memcpy(bits, point, sizeof(bits));
        for (int j = 0; j < 3; ++j) put_u32(out + count_at + 4 + 12 * i + 4 * j, bits[j]);
    }
    return answer;
}

static const char polygon_stamped_doc[] =
"polygon_stamped(head, vertices, height) -> bytes\n\n"
"A serialized PolygonStamped: the serialized header `head`, then the (v, 2) float64\n"
"C-contiguous `vertices` [m] at `height` [m] as float32 Point32s.";

static PyObject *polygon_stamped(PyObject *self, PyObject *args)
{
    PyObject *head, *vertices, *answer = NULL;
    double height;
    Py_buffer corners;
    Py_ssize_t v;
    (void)self;
    if (!PyArg_ParseTuple(args, "SOd:polygon_stamped", &head, &vertices, &height))
        return NULL;
    if (!array_view(vertices, "vertices", ARRAY_FLOAT64, 2, ARRAY_ANY, 2, 0, &corners, &v,
                    NULL))
        return NULL;
    if (v > (Py_ssize_t)UINT32_MAX / 12)
        PyErr_SetString(PyExc_ValueError, "vertices: too many for one message");
    else
        answer = polygon_message(head, (const unsigned char *)corners.buf, v, height);
    PyBuffer_Release(&corners);
    return answer;
}

static const char polygon_stamped_values_doc[] =
"polygon_stamped_values(head, values, start, count, height) -> bytes\n\n"
"polygon_stamped(head, vertices, height) with the (count, 2) vertices read as the\n"
"float64 values [start, start + 2 count) of the buffer `values` (a polygon's tables).";

/* METH_FASTCALL: a new stance's polygon goes through here (no format string to parse) */
static PyObject *polygon_stamped_values(PyObject *self, PyObject *const *args,
                                        Py_ssize_t nargs)
{
    PyObject *answer = NULL;
    Py_buffer table;
    (void)self;
    if (nargs != 5) {
        PyErr_Format(PyExc_TypeError,
                     "polygon_stamped_values() takes exactly 5 arguments (%zd given)", nargs);
        return NULL;
    }
    PyObject *head = args[0], *values = args[1];
    if (!PyBytes_Check(head)) {
        PyErr_SetString(PyExc_TypeError, "head: expected bytes");
        return NULL;
    }
    const Py_ssize_t start = PyNumber_AsSsize_t(args[2], PyExc_OverflowError);
    if (start == -1 && PyErr_Occurred()) return NULL;
    const Py_ssize_t v = PyNumber_AsSsize_t(args[3], PyExc_OverflowError);
    if (v == -1 && PyErr_Occurred()) return NULL;
    const double height = PyFloat_AsDouble(args[4]);
    if (height == -1.0 && PyErr_Occurred()) return NULL;
    if (PyObject_GetBuffer(values, &table, PyBUF_SIMPLE) < 0) return NULL;
    if (start < 0 || v < 0 || v > (Py_ssize_t)UINT32_MAX / 12
        || start > table.len / (Py_ssize_t)sizeof(double)
        || 2 * v > table.len / (Py_ssize_t)sizeof(double) - start) {
        PyErr_SetString(PyExc_ValueError, "start, count: outside the buffer values");
    } else {
        answer = polygon_message(head, (const unsigned char *)table.buf + 8 * start, v,
                                 height);
    }
    PyBuffer_Release(&table);
    return answer;
}

static PyMethodDef reader_methods[] = {
    {"read_stance", (PyCFunction)(void (*)(void))read_stance, METH_FASTCALL, read_stance_doc},
    {"polygon_stamped_values", (PyCFunction)(void (*)(void))polygon_stamped_values,
     METH_FASTCALL, polygon_stamped_values_doc},
    {"read_contacts", read_contacts, METH_VARARGS, read_contacts_doc},
    {"locate_poses", locate_poses, METH_VARARGS, locate_poses_doc},
    {"polygon_stamped", polygon_stamped, METH_VARARGS, polygon_stamped_doc},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef reader_module = {
    PyModuleDef_HEAD_INIT, "_stance_reader",
    "The node's stance message in and its support polygon out (ros/stance_reader.py).",
    -1, reader_methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__stance_reader(void)
{
    PyObject *module = PyModule_Create(&reader_module);
    if (module == NULL) return NULL;
    if (PyModule_AddIntConstant(module, "MAX_CONTACTS", MAX_CONTACTS) < 0) {
        Py_DECREF(module);
        return NULL;
    }
    /* read_stance's answer for a twin: a unique object (compared by identity) */
    if (twin_marker == NULL
        && (twin_marker = PyObject_CallNoArgs((PyObject *)&PyBaseObject_Type)) == NULL) {
        Py_DECREF(module);
        return NULL;
    }
    Py_INCREF(twin_marker);
    if (PyModule_AddObject(module, "TWIN", twin_marker) < 0) {
        Py_DECREF(twin_marker);
        Py_DECREF(module);
        return NULL;
    }
    return module;
}
