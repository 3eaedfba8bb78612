# Tests of sgalign/preprocess.
