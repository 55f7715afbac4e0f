add_library(led_analysis alignment.cpp codes.cpp
  stats/association.cpp stats/canonical_correlation.cpp stats/f_tests.cpp stats/group_tests.cpp stats/mahalanobis.cpp stats/moments.cpp
  stats/multiplicity.cpp stats/multivariate_normality.cpp stats/normality.cpp
  coordinate_cache.cpp csv.cpp dataset.cpp dosage_table.cpp eigenbasis.cpp files.cpp graph.cpp laplacian.cpp
  hierarchy.cpp local_eigenprojection.cpp mesh_io.cpp normals.cpp npy.cpp obj.cpp pca_model.cpp phantom.cpp ply.cpp
  model_directory.cpp progress.cpp random.cpp spirals.cpp regions.cpp sha256.cpp synthetic_population.cpp template.cpp)
target_include_directories(led_analysis PUBLIC ${PROJECT_SOURCE_DIR} ${SPECTRA_INCLUDE_DIR})
target_link_libraries(led_analysis PUBLIC Eigen3::Eigen Threads::Threads nlohmann_json::nlohmann_json
  PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOLegacy VTK::IOXML CGAL::CGAL)
