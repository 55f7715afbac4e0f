# The statistical studies, their figures and results folders, the report, the editor's model adapter
# and the demo that chains everything. Uses workflows/, encoder/, viz/ and analysis/, never cli/.
file(GLOB LEDVAE_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(led_studies ${LEDVAE_STUDY_SOURCES})
target_link_libraries(led_studies PUBLIC led_workflows led_viz)
# The patient report's 3D view inlines three.js r111 (Debian's libjs-three): three.min.js and OrbitControls.
set(LEDVAE_THREEJS_DIR "/usr/share/javascript/three" CACHE PATH "three.js folder (build/three.min.js, examples/js/controls/OrbitControls.js)")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/patient_report.cpp PROPERTIES COMPILE_DEFINITIONS "LEDVAE_THREEJS_DIR=\"${LEDVAE_THREEJS_DIR}\"")
