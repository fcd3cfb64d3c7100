/* Little-endian CDR words read from untrusted bytes, shared by the ros layer's C readers
 * (_stance_reader.c, _trajectory_reader.c) and the query answerer (_result_writer.c).
 * Each reads bytes by value, never through a cast pointer: the message buffer has no
 * alignment guarantee. The caller checks every offset against the buffer's size first. */
#ifndef ROBUST_EQUILIBRIUM_CDR_BYTES_H
#define ROBUST_EQUILIBRIUM_CDR_BYTES_H

#include <Python.h>
#include <stdint.h>
#include <string.h>

#define PAYLOAD 4  /* CDR alignment counts from the end of the 4-byte encapsulation */

/* the uint32 stored little endian at `in` */
static inline uint32_t get_u32(const unsigned char *in)
{
    return (uint32_t)in[0] | (uint32_t)in[1] << 8 | (uint32_t)in[2] << 16
           | (uint32_t)in[3] << 24;
}

/* the float64 stored little endian at `in` */
static inline double get_f64(const unsigned char *in)
{
    uint64_t bits = 0;
    double value;
    for (int i = 0; i < 8; ++i) bits |= (uint64_t)in[i] << (8 * i);
    memcpy(&value, &bits, 8);
    return value;
}

/* cdr._align: the next offset >= `offset` aligned to `size` from the payload start */
static inline Py_ssize_t align(Py_ssize_t offset, Py_ssize_t size)
{
    Py_ssize_t over = (offset - PAYLOAD) % size;
    return over ? offset + size - over : offset;
}

#endif
