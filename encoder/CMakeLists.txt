add_library(led_encoder linear_training.cpp train_settings.cpp training_records.cpp training_checkpoint.cpp training_data.cpp runtime.cpp network.cpp losses.cpp training_step.cpp trainer.cpp model_config.cpp torch_io.cpp trained_model.cpp benchmark.cpp variation_predictability.cpp validation_codes.cpp)
target_link_libraries(led_encoder PUBLIC led_shape ${TORCH_LIBRARIES})
target_compile_options(led_encoder PRIVATE ${TORCH_CXX_FLAGS} -Wno-unused-parameter)
target_precompile_headers(led_encoder PRIVATE pch.h)
