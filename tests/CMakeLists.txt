find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB LEDVAE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*/*/*_test.cpp)
add_executable(ledvae_tests ${LEDVAE_TEST_SOURCES} test_support.cpp)
target_include_directories(ledvae_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ledvae_tests PRIVATE led_studies GTest::gtest GTest::gtest_main VTK::IOImage VTK::CommonDataModel VTK::RenderingCore
  VTK::InteractionWidgets)
target_compile_definitions(ledvae_tests PRIVATE
  LEDVAE_SHARED_DIR="${LEDVAE_SHARED_DIR}" LEDVAE_BINARY="$<TARGET_FILE:ledvae>")
add_dependencies(ledvae_tests ledvae)
gtest_discover_tests(ledvae_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
