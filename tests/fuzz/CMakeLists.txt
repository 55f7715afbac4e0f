# One libFuzzer executable per *_fuzzer.cpp (only in a -DLEDVAE_FUZZERS=ON build; see scripts/fuzz.sh).
file(GLOB targets CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzzer.cpp)
foreach(source IN LISTS targets)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source} fuzz_input.cpp)
  target_compile_definitions(${name} PRIVATE LEDVAE_LIBFUZZER)
  target_link_libraries(${name} PRIVATE led_shape -fsanitize=fuzzer)
endforeach()
