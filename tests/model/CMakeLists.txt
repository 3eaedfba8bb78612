# Tests of sgalign/model.
