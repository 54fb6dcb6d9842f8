# C types of the kernels in flows.py for Cython's pure-Python mode (the .py stays the one source of the logic).
cimport cython
from libc.stdint cimport int64_t

@cython.locals(flow=double, qh=int64_t, qt=int64_t, a=int64_t, k=int64_t, b=int64_t, push=double)
cdef double _augment(const int64_t[::1] indptr, const int64_t[::1] head, const int64_t[::1] rev, double[::1] res,
                     int64_t s, int64_t t, double limit, int64_t[::1] parent, int64_t[::1] queue) noexcept

@cython.locals(count=int64_t, t=int64_t, flow=double, qh=int64_t, qt=int64_t, a=int64_t, k=int64_t, b=int64_t)
cpdef int64_t _cuts_kernel(int64_t n, const int64_t[::1] indptr, const int64_t[::1] head, const int64_t[::1] rev,
                           const double[::1] cap, int64_t src, double limit, int64_t max_cuts, bint smallest,
                           bint cover, cython.uchar[:, ::1] sides, double[::1] values, cython.uchar[::1] covered,
                           double[::1] res, int64_t[::1] parent, int64_t[::1] queue) noexcept

@cython.locals(q=Py_ssize_t, a=int64_t)
cpdef void _pairs_kernel(int64_t n, const int64_t[::1] indptr, const int64_t[::1] head, const int64_t[::1] rev,
                         const double[::1] cap, const int64_t[::1] sources, const int64_t[::1] sinks,
                         const double[::1] limits, double[::1] values, cython.uchar[:, ::1] sides, double[::1] res,
                         int64_t[::1] parent, int64_t[::1] queue) noexcept

@cython.locals(k=Py_ssize_t, a=int64_t, b=int64_t, count=int64_t, r=int64_t)
cpdef int64_t _label_kernel(int64_t n, const int64_t[::1] u, const int64_t[::1] v, int64_t[::1] parent,
                            int64_t[::1] labels) noexcept

cdef inline void _swap(int64_t[::1] hnode, double[::1] hkey, int64_t[::1] pos, Py_ssize_t i, Py_ssize_t j) noexcept

@cython.locals(up=Py_ssize_t)
cdef void _sift_up(int64_t[::1] hnode, double[::1] hkey, int64_t[::1] pos, Py_ssize_t i) noexcept

@cython.locals(lo=Py_ssize_t)
cdef void _sift_down(int64_t[::1] hnode, double[::1] hkey, int64_t[::1] pos, Py_ssize_t i, Py_ssize_t size) noexcept

@cython.locals(r=Py_ssize_t, a=int64_t, s=int64_t, size=Py_ssize_t, u=int64_t, du=double, k=int64_t, b=int64_t,
               nd=double)
cpdef void _dijkstra_kernel(int64_t n, const int64_t[::1] indptr, const int64_t[::1] head, const double[::1] w,
                            const int64_t[::1] sources, double[:, ::1] dist, int64_t[:, ::1] pred,
                            int64_t[::1] hnode, double[::1] hkey, int64_t[::1] pos) noexcept
