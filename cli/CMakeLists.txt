# The command line: one registry of commands and study kinds (registry.cpp), option parsing onto the
# option structs of workflows/ and studies/, printing. Nothing links this library but the binary and
# the tests.
file(GLOB LEDVAE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM LEDVAE_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(led_cli ${LEDVAE_CLI_SOURCES})
target_link_libraries(led_cli PUBLIC led_studies Boost::program_options)
add_executable(ledvae main.cpp)
target_link_libraries(ledvae PRIVATE led_cli)
