/*
 * _trajectory_reader: the node's CoM trajectories in (~/query_trajectory), in C99: a ros
 * layer extension module (robust_equilibrium_ros.ros._trajectory_reader; its Python face
 * is ros/trajectory_reader.py). It knows the ROS wire format (plain CDR behind the 4-byte
 * encapsulation header, cdr.py's docstring); the core knows nothing of it.
 *
 *   read_trajectory(data)
 *       a serialized trajectory_msgs/MultiDOFJointTrajectory -> its header, its joint
 *       names and, per point, transforms[0].translation (the CoM [m], NaN without a
 *       transform) and accelerations[0].linear (the CoM acceleration [m/s^2], 0 without
 *       one): what cdr.decode_multidof_trajectory answers, value for value (the same
 *       bytes copied, no arithmetic). None for anything it leaves to that function:
 *       big-endian bytes, encapsulation options, a frame_id that is empty, not ASCII or
 *       not NUL-terminated, a joint name that is not ASCII, and every malformed message
 *       (truncated bytes, lengths that do not fit), for which cdr.py raises the CdrError
 *       the node logs. test_ros_trajectory_reader.py holds it to cdr.py on hostile bytes.
 *
 * Layout (cdr.decode_multidof_trajectory's docstring): Header; string[] joint_names;
 * MultiDOFJointTrajectoryPoint[] points, each Transform[] transforms (7 float64),
 * Twist[] velocities (6 float64), Twist[] accelerations (6 float64), Duration
 * time_from_start (int32, uint32). Every primitive aligned to its size from the payload
 * start; a sequence's elements 8-aligned after its length when there are any.
 *
 * Nothing here trusts its input: every length and offset is checked against the buffer
 * in 64-bit arithmetic before a byte is read. No third-party library.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "_cdr_bytes.h"

#define MAX_STRING 65536     /* cdr.py's _MAX_FRAME_ID: a longer string means garbage */
#define TRANSFORM_BYTES 56   /* translation x y z, rotation x y z w */
#define TWIST_BYTES 48       /* linear x y z, angular x y z */
#define MIN_POINT_BYTES 20   /* cdr._MIN_POINT_BYTES: three lengths and a Duration */

/* cdr._read_u32: the uint32 at the next 4-aligned offset; 0 when truncated */
static int read_u32(const unsigned char *in, Py_ssize_t size, Py_ssize_t *offset,
                    uint32_t *value)
{
    Py_ssize_t at = align(*offset, 4);
    if (at + 4 > size) return 0;
    *value = get_u32(in + at);
    *offset = at + 4;
    return 1;
}

/* A string as cdr._read_string reads it, accepted only when its bytes (all but the last,
 * which cdr.py drops unread) are ASCII: its start and length - 1 in *text, *chars; 0 for
 * anything cdr.py decides (too long, truncated, not ASCII). */
static int read_ascii(const unsigned char *in, Py_ssize_t size, Py_ssize_t *offset,
                      Py_ssize_t *text, Py_ssize_t *chars)
{
    uint32_t length;
    if (!read_u32(in, size, offset, &length)) return 0;
    *text = *offset;
    *chars = 0;
    if (length == 0) return 1;                  /* some writers' empty string */
    if (length > MAX_STRING || (Py_ssize_t)length > size - *offset) return 0;
    for (uint32_t i = 0; i + 1 < length; ++i)
        if (in[*offset + i] > 0x7f) return 0;
    *chars = (Py_ssize_t)length - 1;
    *offset += length;
    return 1;
}

/* One sequence of a point (cdr._point_sequence): its length, then, when not empty, its
 * elements of `element` bytes 8-aligned; the first three float64 of the first element
 * into out (when out is not NULL). 0 when the bytes cannot hold it. */
static int read_sequence(const unsigned char *in, Py_ssize_t size, Py_ssize_t *offset,
                         Py_ssize_t element, double *out)
{
    uint32_t length;
    if (!read_u32(in, size, offset, &length)) return 0;
    if (length == 0) return 1;
    Py_ssize_t at = align(*offset, 8);
    /* (size - at) >= 0 here: at <= *offset + 4 <= size + 4, checked below */
    if (at > size || (uint64_t)length * (uint64_t)element > (uint64_t)(size - at)) return 0;
    if (out != NULL)
        for (int c = 0; c < 3; ++c) out[c] = get_f64(in + at + 8 * c);
    *offset = at + (Py_ssize_t)length * element;
    return 1;
}

/* the header this path reads: little endian, no encapsulation options, a non-empty ASCII
 * frame_id ending in NUL (the bytes cdr.encode_header writes back); its length, or 0 */
static uint32_t read_header(const unsigned char *in, Py_ssize_t size)
{
    if (size < PAYLOAD + 12 || in[0] != 0x00 || in[1] != 0x01 || in[2] || in[3]) return 0;
    uint32_t length = get_u32(in + PAYLOAD + 8);
    if (length == 0 || length > MAX_STRING || (Py_ssize_t)length > size - (PAYLOAD + 12))
        return 0;
    const unsigned char *name = in + PAYLOAD + 12;
    for (uint32_t i = 0; i + 1 < length; ++i)
        if (name[i] > 0x7f) return 0;
    return name[length - 1] == 0 ? length : 0;
}

/* The joint names (a tuple of str) from *offset, or Py_None (a new reference either way)
 * when cdr.py must read them; NULL with an exception when out of memory. */
static PyObject *read_names(const unsigned char *in, Py_ssize_t size, Py_ssize_t *offset)
{
    uint32_t count;
    if (!read_u32(in, size, offset, &count)) Py_RETURN_NONE;
    if ((uint64_t)count * 4 > (uint64_t)(size - *offset)) Py_RETURN_NONE;
    PyObject *names = PyTuple_New((Py_ssize_t)count);
    if (names == NULL) return NULL;
    for (uint32_t i = 0; i < count; ++i) {
        Py_ssize_t text, chars;
        if (!read_ascii(in, size, offset, &text, &chars)) {
            Py_DECREF(names);
            Py_RETURN_NONE;
        }
        PyObject *name = PyUnicode_DecodeASCII((const char *)in + text, chars, "strict");
        if (name == NULL) {
            Py_DECREF(names);
            return NULL;
        }
        PyTuple_SET_ITEM(names, (Py_ssize_t)i, name);
    }
    return names;
}

/* The points from *offset into values (coms (n, 3) | accelerations (n, 3)); 0 when the
 * bytes cannot hold them (cdr.py raises then). */
static int read_points(const unsigned char *in, Py_ssize_t size, Py_ssize_t offset,
                       Py_ssize_t count, double *values)
{
    double *coms = values, *accelerations = values + 3 * count;
    for (Py_ssize_t i = 0; i < count; ++i) {
        coms[3 * i] = coms[3 * i + 1] = coms[3 * i + 2] = NAN;
        accelerations[3 * i] = accelerations[3 * i + 1] = accelerations[3 * i + 2] = 0.0;
        if (!read_sequence(in, size, &offset, TRANSFORM_BYTES, coms + 3 * i)
            || !read_sequence(in, size, &offset, TWIST_BYTES, NULL)
            || !read_sequence(in, size, &offset, TWIST_BYTES, accelerations + 3 * i))
            return 0;
        offset = align(offset, 4);              /* time_from_start: int32, uint32 */
        if (offset + 8 > size) return 0;
        offset += 8;
    }
    return 1;
}

static const char read_trajectory_doc[] =
"read_trajectory(data) -> None or (sec, nanosec, frame_id, header_end, joint_names,\n"
"    values)\n\n"
"A little-endian serialized MultiDOFJointTrajectory: its stamp, frame_id, the end of its\n"
"header, its joint names (a tuple of str) and a bytearray of float64: the CoMs (n, 3)\n"
"[m] (transforms[0].translation, NaN without a transform), then the accelerations\n"
"(n, 3) [m/s^2] (accelerations[0].linear, 0 without one). None for anything\n"
"cdr.decode_multidof_trajectory should see (it raises what is wrong).";

static PyObject *read_trajectory(PyObject *self, PyObject *args)
{
    PyObject *data, *names = NULL, *values = NULL, *answer = NULL;
    Py_buffer view;
    (void)self;
    if (!PyArg_ParseTuple(args, "O:read_trajectory", &data)) return NULL;
    if (PyObject_GetBuffer(data, &view, PyBUF_SIMPLE) < 0) {
        PyErr_Clear();      /* not bytes: cdr.py says so */
        Py_RETURN_NONE;
    }
    const unsigned char *in = (const unsigned char *)view.buf;
    const Py_ssize_t size = view.len;
    const uint32_t length = read_header(in, size);
    if (length == 0) goto fallback;
    const Py_ssize_t header_end = PAYLOAD + 12 + (Py_ssize_t)length;
    Py_ssize_t offset = header_end;
    names = read_names(in, size, &offset);
    if (names == NULL) goto done;
    if (names == Py_None) goto fallback;
    uint32_t count;
    if (!read_u32(in, size, &offset, &count)
        || (uint64_t)count * MIN_POINT_BYTES > (uint64_t)(size - offset))
        goto fallback;
    values = PyByteArray_FromStringAndSize(NULL, (Py_ssize_t)(6 * (size_t)count
                                                              * sizeof(double)));
    if (values == NULL) goto done;
    if (!read_points(in, size, offset, (Py_ssize_t)count,
                     (double *)PyByteArray_AS_STRING(values)))
        goto fallback;
    answer = Py_BuildValue("(lkNnOO)", (long)(int32_t)get_u32(in + PAYLOAD),
                           (unsigned long)get_u32(in + PAYLOAD + 4),
                           PyUnicode_DecodeASCII((const char *)in + PAYLOAD + 12,
                                                 (Py_ssize_t)length - 1, "strict"),
                           header_end, names, values);
    goto done;
fallback:
    answer = Py_None;
    Py_INCREF(answer);
done:
    Py_XDECREF(names);
    Py_XDECREF(values);
    PyBuffer_Release(&view);
    return answer;
}

static PyMethodDef reader_methods[] = {
    {"read_trajectory", read_trajectory, METH_VARARGS, read_trajectory_doc},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef reader_module = {
    PyModuleDef_HEAD_INIT, "_trajectory_reader",
    "The node's CoM trajectories in (ros/trajectory_reader.py).",
    -1, reader_methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__trajectory_reader(void)
{
    return PyModule_Create(&reader_module);
}
