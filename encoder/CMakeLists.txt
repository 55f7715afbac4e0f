add_library(led_encoder runtime.cpp)
target_link_libraries(led_encoder PUBLIC led_analysis PRIVATE ${TORCH_LIBRARIES})
target_compile_options(led_encoder PRIVATE ${TORCH_CXX_FLAGS} -Wno-unused-parameter)
target_precompile_headers(led_encoder PRIVATE pch.h)
