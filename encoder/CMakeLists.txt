add_library(led_encoder train_world.cpp training_group.cpp linear_training.cpp train_settings.cpp training_records.cpp training_checkpoint.cpp training_data.cpp runtime.cpp network.cpp losses.cpp training_step.cpp trainer.cpp model_config.cpp torch_io.cpp trained_model.cpp benchmark.cpp variation_predictability.cpp validation_codes.cpp)
target_link_libraries(led_encoder PUBLIC led_shape ${TORCH_LIBRARIES})
target_compile_options(led_encoder PRIVATE ${TORCH_CXX_FLAGS} -Wno-unused-parameter)
target_precompile_headers(led_encoder PRIVATE pch.h)

# Data-parallel training (training_group.h) needs c10d's Gloo backend: Debian's LibTorch is built with it
# (libtorch_cpu links libgloo), and its headers include Gloo's own, from libgloo-dev.
find_path(LEDVAE_GLOO_HEADER gloo/config.h)
find_path(LEDVAE_C10D_GLOO_HEADER torch/csrc/distributed/c10d/ProcessGroupGloo.hpp HINTS ${TORCH_INCLUDE_DIRS})
if(LEDVAE_GLOO_HEADER AND LEDVAE_C10D_GLOO_HEADER)
  target_compile_definitions(led_encoder PRIVATE LEDVAE_HAVE_GLOO USE_C10D_GLOO)
  message(STATUS "ledvae: data-parallel training with c10d/Gloo")
else()
  message(WARNING "ledvae: no c10d/Gloo headers (libgloo-dev, LibTorch's distributed headers): train --world-size > 1 will be refused")
endif()

# The hand-written kernels of network.cpp share their work out with at::parallel_for, which LibTorch's headers
# define inline as `#pragma omp parallel`: compiled without OpenMP it runs every piece on the calling thread.
# LibTorch's own threads are GCC's libgomp, so the same runtime is used here; with another compiler (its own
# OpenMP runtime would be a second pool of threads) the kernels stay on one thread, with a warning.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  find_package(OpenMP REQUIRED COMPONENTS CXX)
  target_link_libraries(led_encoder PRIVATE OpenMP::OpenMP_CXX)
else()
  message(WARNING "ledvae: ${CMAKE_CXX_COMPILER_ID} is not GCC: the network's gather/convolution kernels will run on one thread "
                  "(LibTorch's threads are GCC's libgomp)")
endif()
