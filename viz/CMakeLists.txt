find_package(X11 REQUIRED)
add_library(led_viz colour_maps.cpp display.cpp render.cpp)
target_link_libraries(led_viz PUBLIC led_analysis
  PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOImage VTK::RenderingCore VTK::RenderingOpenGL2
          VTK::RenderingAnnotation VTK::RenderingFreeType VTK::InteractionStyle X11::X11)
vtk_module_autoinit(TARGETS led_viz MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType VTK::InteractionStyle)
