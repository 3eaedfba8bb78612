# Tests of sgalign/io: every reader and writer on real files in a temporary folder, and the
# committed fixtures under tests/data/rscan and tests/data/io.
sgalign_test(io_test
  SOURCES scene_json_test.cpp ply_test.cpp npy_test.cpp rscan_test.cpp labelled_cloud_test.cpp
          load_any_test.cpp
  DEPS sgalign_io)
