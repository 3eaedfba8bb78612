# Tests of sgalign/io: every reader and writer on real files in a temporary folder, and the
# committed fixtures under tests/data/rscan and tests/data/io. Every test here carries the label
# "io" (`ctest -L io`); those of the `sgalign inspect` command also "cli" (they need the whole
# command-line tool, which the sanitized CI step does not build).
set_property(DIRECTORY PROPERTY LABELS io)

sgalign_test(io_test
  SOURCES scene_json_test.cpp ply_test.cpp npy_test.cpp rscan_test.cpp labelled_cloud_test.cpp
          load_any_test.cpp class_names_test.cpp node_link_test.cpp
  DEPS sgalign_io)

# The `sgalign inspect` command on the committed fixtures.
if(TARGET sgalign)
  set(SGALIGN_IO_DATA ${SGALIGN_SOURCE_ROOT}/tests/data)
  add_test(NAME io_inspect_reads_3dssg_fixture
           COMMAND $<TARGET_FILE:sgalign> inspect ${SGALIGN_IO_DATA}/rscan/objects.json)
  set_tests_properties(io_inspect_reads_3dssg_fixture PROPERTIES PASS_REGULAR_EXPRESSION
    "3dssg, 2 scenes.*scene 7f30f36c-42f9-27ed-87c6-23ceb65f1f9b: 3 objects, 10 points, 4 relationships, 9 attribute words, colour yes.*labels \\(3 distinct\\): chair 1, floor 1, table 1")

  add_test(NAME io_inspect_prints_json_for_labelled_ply_and_data_npy
           COMMAND $<TARGET_FILE:sgalign> inspect --json
                   ${SGALIGN_IO_DATA}/rscan/7f30f36c-42f9-27ed-87c6-23ceb65f1f9b/labels.instances.align.annotated.v2.ply
                   ${SGALIGN_IO_DATA}/rscan/7f30f368-42f9-27ed-852b-e6cfc067acea/data.npy)
  set_tests_properties(io_inspect_prints_json_for_labelled_ply_and_data_npy PROPERTIES
    PASS_REGULAR_EXPRESSION "\"format\": \"labelled-ply\".*\"objects\": 4,.*\"format\": \"data-npy\".*\"objects\": 2,")

  add_test(NAME io_inspect_names_data_npy_objects_by_class
           COMMAND $<TARGET_FILE:sgalign> inspect ${SGALIGN_IO_DATA}/io/class-fallbacks.npy)
  set_tests_properties(io_inspect_names_data_npy_objects_by_class PROPERTIES PASS_REGULAR_EXPRESSION
    "labels \\(4 distinct\\): books 1, chair 1, object-77 1, refridgerator 1")

  add_test(NAME io_inspect_names_the_truncated_file
           COMMAND $<TARGET_FILE:sgalign> inspect ${SGALIGN_IO_DATA}/io/truncated.ply)
  set_tests_properties(io_inspect_names_the_truncated_file PROPERTIES PASS_REGULAR_EXPRESSION
    "inspect: [^\n]*truncated.ply: truncated binary body: expected 1200 bytes of vertex data, found 800")

  add_test(NAME io_inspect_exits_1_on_a_bad_file
           COMMAND $<TARGET_FILE:sgalign> inspect ${SGALIGN_IO_DATA}/rscan/objects.json
                   ${SGALIGN_IO_DATA}/io/truncated.ply)
  set_tests_properties(io_inspect_exits_1_on_a_bad_file PROPERTIES WILL_FAIL TRUE)
  add_test(NAME io_inspect_shows_where_graph_only_objects_are
           COMMAND $<TARGET_FILE:sgalign> inspect ${SGALIGN_IO_DATA}/io/node-link-example.json)
  set_tests_properties(io_inspect_shows_where_graph_only_objects_are PROPERTIES PASS_REGULAR_EXPRESSION
    "node-link, 1 scene.*scene office-graph: 4 objects, 0 points, 5 relationships.*graph only: 2 objects with a centroid, 2 objects with a box.*table 3: at \\(1.500, 1.200, 0.400\\), box 1.200 x 0.800 x 0.800 m")
  set_tests_properties(io_inspect_reads_3dssg_fixture
    io_inspect_prints_json_for_labelled_ply_and_data_npy io_inspect_names_the_truncated_file
    io_inspect_exits_1_on_a_bad_file io_inspect_names_data_npy_objects_by_class
    io_inspect_shows_where_graph_only_objects_are
    PROPERTIES LABELS cli)
endif()
