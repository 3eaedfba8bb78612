# Benchmarks of sgalign/preprocess.
