add_library(led_studies bench.cpp cli.cpp commands.cpp encode.cpp evaluate.cpp model_commands.cpp options.cpp populations.cpp prepare.cpp)
target_link_libraries(led_studies PUBLIC led_analysis led_encoder led_viz Boost::program_options)
add_executable(ledvae main.cpp)
target_link_libraries(ledvae PRIVATE led_studies)
