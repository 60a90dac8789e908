/* empty: lets the cffi binding preprocess the public headers into a cdef */
