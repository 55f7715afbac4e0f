# Workflows: the product's steps from files to files (synthetic data, prepare, train, encode, generate,
# evaluate, bench). They use analysis/ and encoder/, never viz/, studies/ or cli/.
file(GLOB LEDVAE_WORKFLOW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(led_workflows ${LEDVAE_WORKFLOW_SOURCES})
target_link_libraries(led_workflows PUBLIC led_analysis led_encoder)
