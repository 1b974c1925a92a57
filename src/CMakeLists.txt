# The library: light units first, then the OpenVDB-heavy ones (volume/), kept few.
add_library(nuoffset STATIC
  nuoffset/progress.cpp
  nuoffset/shape/cure_shape.cpp
  nuoffset/shape/galvo_shape.cpp
  nuoffset/shape/calibration_table.cpp
  nuoffset/shape/sampled_profiles.cpp
  nuoffset/detail/csv.cpp
  nuoffset/job/job_file.cpp
  nuoffset/job/schedule.cpp
  nuoffset/machine/machine_profile.cpp
  nuoffset/mesh/triangle_mesh.cpp
  nuoffset/mesh/read_mesh.cpp
  nuoffset/mesh/validate_mesh.cpp
  nuoffset/mesh/place_mesh.cpp
  nuoffset/mesh/write_stl.cpp
  nuoffset/mesh/primitives.cpp
  nuoffset/io/atomic_file.cpp
  nuoffset/io/write_vdb.cpp
  nuoffset/report/metrics.cpp
  nuoffset/report/report.cpp
  nuoffset/report/evaluation_report.cpp
  nuoffset/report/image.cpp
  nuoffset/report/accuracy_map.cpp
  nuoffset/io/write_png.cpp
  nuoffset/volume/mesh_volume.cpp
  nuoffset/volume/erode.cpp
  nuoffset/volume/renormalize.cpp
  nuoffset/pipeline/compensate.cpp
  nuoffset/pipeline/simulate.cpp
  nuoffset/pipeline/evaluate.cpp
  nuoffset/volume/probe.cpp
  nuoffset/volume/slice.cpp
  nuoffset/layers/contour.cpp
  nuoffset/layers/slice_layers.cpp
  nuoffset/layers/cli_file.cpp
  nuoffset/layers/svg.cpp
  nuoffset/mesh/surface_samples.cpp
  nuoffset/io/read_vdb.cpp
)
target_include_directories(nuoffset PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(nuoffset
  PUBLIC NUOFFSET_VERSION="${PROJECT_VERSION}"
  PRIVATE NUOFFSET_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
target_link_libraries(nuoffset
  PUBLIC OpenVDB::openvdb TBB::tbb
  PRIVATE OpenMeshCore nlohmann_json::nlohmann_json PNG::PNG Threads::Threads)
# OpenMesh's headers trip GCC 12's -Wmaybe-uninitialized; the warning is not ours.
set_source_files_properties(nuoffset/mesh/read_mesh.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
