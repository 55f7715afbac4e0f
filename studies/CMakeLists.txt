add_library(led_studies associate_study.cpp bench.cpp cli.cpp commands.cpp compare_study.cpp effect_maps.cpp edit.cpp encode.cpp evaluate.cpp true_factors.cpp
  model_commands.cpp normality_report.cpp normality_studies.cpp options.cpp populations.cpp prepare.cpp profile_study.cpp report.cpp
  study_command.cpp study_data.cpp traversal_study.cpp)
target_link_libraries(led_studies PUBLIC led_analysis led_encoder led_viz Boost::program_options)
add_executable(ledvae main.cpp)
target_link_libraries(ledvae PRIVATE led_studies)
