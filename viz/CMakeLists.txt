find_package(X11 REQUIRED)
add_library(led_viz charts.cpp colour_maps.cpp display.cpp latent_editor.cpp mesh_scene.cpp render.cpp window_png.cpp)
target_link_libraries(led_viz PUBLIC led_io led_shape
  PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOImage VTK::RenderingCore VTK::RenderingOpenGL2
          VTK::RenderingAnnotation VTK::RenderingFreeType VTK::InteractionStyle VTK::InteractionWidgets VTK::ChartsCore VTK::ViewsContext2D
          VTK::RenderingContext2D VTK::RenderingContextOpenGL2 X11::X11)
vtk_module_autoinit(TARGETS led_viz MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType VTK::InteractionStyle
  VTK::RenderingContextOpenGL2)
