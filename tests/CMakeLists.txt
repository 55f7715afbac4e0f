find_package(GTest REQUIRED)
include(GoogleTest)
# The fuzz targets, replayed over their corpus by fuzz/corpus_replay_test.cpp (scripts/fuzz.sh fuzzes them).
file(GLOB LEDVAE_FUZZ_TARGETS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/*_fuzzer.cpp)
if(LEDVAE_ANALYSIS_ONLY)  # the analysis layers' own tests, without the application (no ledvae binary to run)
  file(GLOB LEDVAE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/analysis/*/*_test.cpp)
  list(FILTER LEDVAE_TEST_SOURCES EXCLUDE REGEX "model_directory_test")  # writes its model directories with workflows/prepare
  add_executable(ledvae_tests ${LEDVAE_TEST_SOURCES} fuzz/corpus_replay_test.cpp ${LEDVAE_FUZZ_TARGETS} fuzz/fuzz_input.cpp test_support.cpp)
  target_link_libraries(ledvae_tests PRIVATE led_shape led_stats led_synthetic GTest::gtest GTest::gtest_main VTK::IOImage VTK::CommonDataModel)
  target_compile_definitions(ledvae_tests PRIVATE LEDVAE_BINARY="")
else()
  file(GLOB LEDVAE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*/*/*_test.cpp)
  add_executable(ledvae_tests ${LEDVAE_TEST_SOURCES} ${LEDVAE_FUZZ_TARGETS} fuzz/fuzz_input.cpp test_support.cpp phantom_model.cpp encoder/tiny_model.cpp)
  target_link_libraries(ledvae_tests PRIVATE led_cli GTest::gtest GTest::gtest_main VTK::IOImage VTK::IOLegacy VTK::CommonDataModel VTK::RenderingCore
    VTK::InteractionWidgets)
  target_compile_definitions(ledvae_tests PRIVATE LEDVAE_BINARY="$<TARGET_FILE:ledvae>")
  add_dependencies(ledvae_tests ledvae)
endif()
target_include_directories(ledvae_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(ledvae_tests PRIVATE LEDVAE_SHARED_DIR="${LEDVAE_SHARED_DIR}" LEDVAE_FUZZ_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus")
# Suites whose fixture is expensive (a trained model, the phantom pipeline) run as one ctest entry each,
# so that the fixture is built once per process and shared by its tests; every other test is its own entry.
set(LEDVAE_SHARED_FIXTURE_SUITES TinyModel StudyPipeline ChangeStudy)
list(JOIN LEDVAE_SHARED_FIXTURE_SUITES ".*:" excluded)
# Per-test limits, scaled for slow builds (scripts/sanitize.sh: ASan + UBSan run the suite several times slower).
set(LEDVAE_TEST_TIMEOUT_SCALE 1 CACHE STRING "Multiplier of every test's time limit")
math(EXPR test_timeout "600 * ${LEDVAE_TEST_TIMEOUT_SCALE}")
math(EXPR suite_timeout "1200 * ${LEDVAE_TEST_TIMEOUT_SCALE}")
gtest_discover_tests(ledvae_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-${excluded}.*" PROPERTIES TIMEOUT ${test_timeout})
if(NOT LEDVAE_ANALYSIS_ONLY)
  foreach(suite IN LISTS LEDVAE_SHARED_FIXTURE_SUITES)
    add_test(NAME ${suite} COMMAND ledvae_tests --gtest_filter=${suite}.* --gtest_brief=0)
    set_tests_properties(${suite} PROPERTIES TIMEOUT ${suite_timeout})
  endforeach()
endif()
# The Python module's tests (tests/python, pytest), beside the command line they are compared with.
if(LEDVAE_PYTHON_MODULE_DIR AND NOT LEDVAE_ANALYSIS_ONLY)
  # An instrumented module (scripts/sanitize.sh) needs the sanitizer runtimes loaded first into python3.
  set(python_preload "")
  if(CMAKE_CXX_FLAGS MATCHES "sanitize=address")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so OUTPUT_VARIABLE ubsan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
    set(python_preload ";LD_PRELOAD=${asan_runtime}:${ubsan_runtime}")
  endif()
  add_test(NAME Python COMMAND ${LEDVAE_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python PROPERTIES TIMEOUT ${test_timeout} ENVIRONMENT
    "PYTHONPATH=${LEDVAE_PYTHON_MODULE_DIR};LEDVAE_BINARY=$<TARGET_FILE:ledvae>;LEDVAE_SHARED_DIR=${LEDVAE_SHARED_DIR};PYTHONDONTWRITEBYTECODE=1${python_preload}")
endif()
