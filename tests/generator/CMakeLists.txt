# Tests of sgalign/generator: the pieces (random streams, rooms, depth test, noise) and the
# generated tiny benchmark read back through the loaders of sgalign/io.
sgalign_test(generator_test
  SOURCES benchmark_generator_test.cpp subscenes_test.cpp noise_test.cpp room_layout_test.cpp capture_test.cpp
  DEPS sgalign_generator sgalign_dataset sgalign_io nlohmann_json::nlohmann_json)
# One tiny benchmark per binary and seed, shared by its test processes (tests/generator/generated_benchmark.h).
target_compile_definitions(generator_test PRIVATE SGALIGN_TINY_CACHE_DIR="${CMAKE_CURRENT_BINARY_DIR}/tiny-benchmarks")

# The `sgalign generate` and `sgalign stats` commands on the tiny preset.
if(TARGET sgalign)
  set(SGALIGN_CLI_TINY ${CMAKE_CURRENT_BINARY_DIR}/cli-tiny)
  add_test(NAME generator_cli_generates_tiny
           COMMAND $<TARGET_FILE:sgalign> generate --preset tiny --seed 3 --out ${SGALIGN_CLI_TINY} --overwrite)
  set_tests_properties(generator_cli_generates_tiny PROPERTIES FIXTURES_SETUP cli_tiny
    PASS_REGULAR_EXPRESSION "benchmark [^\n]*cli-tiny \\(preset tiny, seed 3\\).*test  rooms +2  scans +[0-9]+ ")
  add_test(NAME generator_cli_stats_reads_tiny
           COMMAND $<TARGET_FILE:sgalign> stats ${SGALIGN_CLI_TINY} --json ${SGALIGN_CLI_TINY}-stats.json)
  set_tests_properties(generator_cli_stats_reads_tiny PROPERTIES FIXTURES_REQUIRED cli_tiny
    PASS_REGULAR_EXPRESSION "preset tiny, seed 3.*\\| test \\| [0-9]+ \\|.*objects per scan: median.*Realism.*overlap histogram")
  # `sgalign eval` refuses the test split without --final and counts the final runs.
  add_test(NAME eval_cli_keeps_tuning_off_test
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/eval_discipline_test.sh $<TARGET_FILE:sgalign>
                   ${SGALIGN_CLI_TINY} ${PROJECT_SOURCE_DIR}/models/sgaligner.safetensors
                   ${PROJECT_SOURCE_DIR}/data/vocab/attributes-v1.txt)
  set_tests_properties(eval_cli_keeps_tuning_off_test PROPERTIES FIXTURES_REQUIRED cli_tiny
    RESOURCE_LOCK cli_tiny_test_ledger
    PASS_REGULAR_EXPRESSION "eval discipline: refused without --final")
  # `sgalign tune`: the noise-aware rule on every pass, a fixed point, validation only.
  add_test(NAME tune_cli_follows_its_rule_test
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tune_cli_test.sh $<TARGET_FILE:sgalign>
                   ${SGALIGN_CLI_TINY} ${PROJECT_SOURCE_DIR}/models/sgaligner.safetensors
                   ${PROJECT_SOURCE_DIR}/data/vocab/attributes-v1.txt)
  set_tests_properties(tune_cli_follows_its_rule_test PROPERTIES FIXTURES_REQUIRED cli_tiny
    RESOURCE_LOCK cli_tiny_test_ledger PASS_REGULAR_EXPRESSION "tune: the rule holds on every pass")
  add_test(NAME generator_cli_refuses_unknown_preset
           COMMAND $<TARGET_FILE:sgalign> generate --preset huge --out ${SGALIGN_CLI_TINY}-bad)
  set_tests_properties(generator_cli_refuses_unknown_preset PROPERTIES WILL_FAIL TRUE)
endif()
