set(SPT_GOLDEN_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../golden)

add_executable(format_tests container_tests.cpp cp_codec_tests.cpp golden_tests.cpp)
target_link_libraries(format_tests PRIVATE spt_format GTest::gtest_main)
target_compile_definitions(format_tests PRIVATE SPT_GOLDEN_DIR="${SPT_GOLDEN_DIR}")
target_include_directories(format_tests PRIVATE ${CMAKE_SOURCE_DIR}/format/src)  # the writer's spline sharing
gtest_discover_tests(format_tests DISCOVERY_TIMEOUT 60)

# Writes tests/golden/*.spt (run by hand when a new format version adds golden files).
add_executable(spt_golden_gen golden_gen.cpp)
target_link_libraries(spt_golden_gen PRIVATE spt_format GTest::gtest)

if(TARGET splinetree-inspect)
  add_test(NAME format.inspect_json_schema
           COMMAND ${SPLINETREE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/validate_inspect.py
                   $<TARGET_FILE:splinetree-inspect> ${CMAKE_CURRENT_SOURCE_DIR}/../../schemas
                   ${SPT_GOLDEN_DIR}/v1.0-full.spt ${SPT_GOLDEN_DIR}/v1.0-packed.spt
                   ${SPT_GOLDEN_DIR}/v1.0-minimal.spt ${SPT_GOLDEN_DIR}/v1.3-future-ancillary.spt
                   ${SPT_GOLDEN_DIR}/v1.1-shared.spt)
endif()

# libFuzzer runs of the container reader (tools/fuzz), ~20 s each, only with SPLINETREE_FUZZ.
if(TARGET fuzz_deserialize)
  set(work ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus_work)
  file(MAKE_DIRECTORY ${work}/raw ${work}/fixed)
  foreach(mode raw fixed)
    add_test(NAME fuzz.deserialize_${mode}
             COMMAND $<TARGET_FILE:fuzz_deserialize> -max_total_time=20 -rss_limit_mb=2048 -timeout=10
                     -print_final_stats=1 ${work}/${mode} ${SPT_FUZZ_CORPUS})
    set_tests_properties(fuzz.deserialize_${mode} PROPERTIES TIMEOUT 120)
  endforeach()
  set_tests_properties(fuzz.deserialize_fixed PROPERTIES ENVIRONMENT SPT_FUZZ_FIX_CHECKSUMS=1)
endif()
