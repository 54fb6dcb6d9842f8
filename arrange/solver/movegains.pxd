# C types of the kernels in movegains.py for Cython's pure-Python mode (the .py stays the one source of the logic).
cimport cython
from libc.stdint cimport int64_t

cdef inline int64_t _hit(double delta, double gain, int64_t kind, int64_t a, int64_t b, int64_t c, double[::1] g,
                         int64_t[:, ::1] rows, int64_t count) noexcept

@cython.locals(dx=double, dy=double)
cdef inline double _d(const double[:, ::1] pts, int64_t i, const double[:, ::1] place, int64_t q) noexcept

@cython.locals(n1=Py_ssize_t, n=Py_ssize_t, u=Py_ssize_t, v=Py_ssize_t, dx=double, dy=double, count=int64_t,
               run=Py_ssize_t, a=Py_ssize_t, b=Py_ssize_t, delta=double, rsum=double[::1], dsum=double[::1],
               j=Py_ssize_t, old=double, k=Py_ssize_t, x=Py_ssize_t, y=Py_ssize_t, e=int64_t, f=Py_ssize_t)
cpdef int64_t _gains_kernel(const double[:, ::1] tail, const double[:, ::1] head, double[:, ::1] d,
                            const double[:, ::1] place, const cython.uchar[:, ::1] may_end, const int64_t[::1] fin,
                            const int64_t[::1] items, const int64_t[::1] spots, const int64_t[::1] loose,
                            const int64_t[::1] free, double gain, double[::1] g, int64_t[:, ::1] rows) noexcept
