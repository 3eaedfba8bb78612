# Tests of sgalign/dataset.
