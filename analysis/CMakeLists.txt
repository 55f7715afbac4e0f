# The analysis layers, lowest first; each library links only the ones above it in this file.
#   core      errors, atomic files and staged folders, threads, progress, random streams, hashes, memory limits
#   geometry  mesh value type, graphs, Laplacians and eigenbases, normals, alignment, hierarchy, spirals
#   io        CSV, NPY, mesh readers and writers (PLY, OBJ, VTK, VTP), codes, genotypes (PLINK, VCF/BCF through
#             htslib, dosage CSV) and GWAS summary statistics
#   stats     the statistics users publish (normality, group tests, association, multiplicity)
#   shape     the method's shape model: template and regions, datasets and the coordinate cache,
#             local eigenprojections, PCA models, the model directory format
#   synthetic the phantom head and synthetic populations with known factors
add_library(led_core core/files.cpp core/interruption.cpp core/memory.cpp core/progress.cpp core/random.cpp core/hash.cpp core/process_group.cpp)
target_include_directories(led_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(led_core PUBLIC Threads::Threads PRIVATE PkgConfig::Nettle)
# `mpirun -n R ledvae study associate` splits the variants across ranks; a plain run never starts MPI.
option(LEDVAE_MPI "Build with MPI (OpenMPI) for distributed study associate" ON)
if(LEDVAE_MPI)
  find_package(MPI COMPONENTS C)
endif()
if(LEDVAE_MPI AND MPI_C_FOUND)
  target_link_libraries(led_core PRIVATE MPI::MPI_C)
  target_compile_definitions(led_core PRIVATE LEDVAE_WITH_MPI)
endif()

add_library(led_geometry geometry/alignment.cpp geometry/eigenbasis.cpp geometry/graph.cpp geometry/hierarchy.cpp
  geometry/laplacian.cpp geometry/normals.cpp geometry/spirals.cpp geometry/surface_index.cpp geometry/rigid_registration.cpp geometry/nicp.cpp geometry/normal_refinement.cpp geometry/feature_refinement.cpp geometry/smooth_field.cpp geometry/point_grid.cpp geometry/registration.cpp geometry/region_spirals.cpp)
target_include_directories(led_geometry PUBLIC ${SPECTRA_INCLUDE_DIR})
target_link_libraries(led_geometry PUBLIC led_core Eigen3::Eigen PRIVATE CGAL::CGAL)

add_library(led_io io/codes.cpp io/csv.cpp io/dosage_table.cpp io/genotype_files.cpp io/plink_bed.cpp io/sumstats.cpp io/vcf_source.cpp io/landmarks.cpp io/mesh_io.cpp io/npy.cpp io/obj.cpp io/ply.cpp io/stl.cpp io/vtk_legacy_check.cpp)
pkg_check_modules(HTSlib REQUIRED IMPORTED_TARGET htslib)
target_link_libraries(led_io PUBLIC led_geometry PRIVATE nlohmann_json::nlohmann_json PkgConfig::HTSlib VTK::CommonCore VTK::CommonDataModel VTK::IOLegacy VTK::IOXML)

add_library(led_stats stats/region_gwas.cpp stats/gwas_summary.cpp stats/canonical_correlation.cpp stats/f_tests.cpp stats/group_tests.cpp
  stats/disentanglement.cpp stats/generation_metrics.cpp stats/natural_spline.cpp stats/normative_model.cpp stats/retest_noise.cpp stats/multivariate_t.cpp stats/mahalanobis.cpp stats/moments.cpp stats/multiplicity.cpp stats/multivariate_normality.cpp stats/normality.cpp)
target_link_libraries(led_stats PUBLIC led_core led_geometry Eigen3::Eigen)  # generation_metrics.h includes geometry

add_library(led_shape shape/code_agreement.cpp shape/code_locality.cpp shape/coordinate_cache.cpp shape/eigenprojection_codes.cpp shape/dataset.cpp shape/local_eigenprojection.cpp shape/signed_distance.cpp shape/linear_readout.cpp shape/model_directory.cpp
  shape/pca_model.cpp shape/regions.cpp shape/shape_pca.cpp shape/template.cpp)
target_link_libraries(led_shape PUBLIC led_io led_geometry nlohmann_json::nlohmann_json)

add_library(led_synthetic synthetic/phantom.cpp synthetic/raw_scan.cpp synthetic/synthetic_population.cpp)
target_link_libraries(led_synthetic PUBLIC led_shape PRIVATE CGAL::CGAL)

# Everything below encoder/ and viz/ in one name.
add_library(led_analysis INTERFACE)
target_link_libraries(led_analysis INTERFACE led_core led_geometry led_io led_stats led_shape led_synthetic)
