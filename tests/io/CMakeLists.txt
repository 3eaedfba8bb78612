# Tests of sgalign/io.
