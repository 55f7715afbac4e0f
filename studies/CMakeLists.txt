# The statistical studies, their figures and results folders, the report, the editor's model adapter
# and the demo that chains everything. Uses workflows/, encoder/, viz/ and analysis/, never cli/.
file(GLOB LEDVAE_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(led_studies ${LEDVAE_STUDY_SOURCES})
target_link_libraries(led_studies PUBLIC led_workflows led_viz)
