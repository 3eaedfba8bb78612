# Tests of sgalign/generator.
