# Benchmarks of sgalign/model.
