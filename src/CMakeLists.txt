# The library, module by module in the layer order of the README's Architecture section.
# The OpenVDB-heavy units (tools/ headers) are few: volume/voxelize and volume/voxelize_region
# (MeshToVolume), volume/extract (VolumeToMesh), volume/renormalize, volume/kernel/leaf_driver,
# volume/dilate.
add_library(nuoffset STATIC
  # core
  nuoffset/progress.cpp
  nuoffset/units.cpp
  nuoffset/atomic_file.cpp
  nuoffset/memory.cpp
  nuoffset/weighted_stats.cpp
  nuoffset/detail/csv.cpp
  # mesh
  nuoffset/mesh/triangle_mesh.cpp
  nuoffset/mesh/read_mesh.cpp
  nuoffset/mesh/read_stl.cpp
  nuoffset/mesh/read_ply.cpp
  nuoffset/mesh/read_obj.cpp
  nuoffset/mesh/read_off.cpp
  nuoffset/mesh/validate_mesh.cpp
  nuoffset/mesh/repair_mesh.cpp
  nuoffset/mesh/simplify_mesh.cpp
  nuoffset/mesh/detail/repair_zero_area.cpp
  nuoffset/mesh/write_stl.cpp
  nuoffset/mesh/stl_stream.cpp
  nuoffset/mesh/write_3mf.cpp
  nuoffset/mesh/primitives.cpp
  nuoffset/mesh/surface_samples.cpp
  # shape
  nuoffset/shape/cure_shape.cpp
  nuoffset/shape/galvo_shape.cpp
  nuoffset/shape/calibration_table.cpp
  nuoffset/shape/sampled_profiles.cpp
  # machine
  nuoffset/machine/machine_profile.cpp
  nuoffset/machine/place_on_platform.cpp
  # volume
  nuoffset/volume/level_set.cpp
  nuoffset/volume/voxelize.cpp
  nuoffset/volume/voxelize_region.cpp
  nuoffset/volume/kernel/triangle_subset.cpp
  nuoffset/volume/kernel/column_parity.cpp
  nuoffset/volume/morphology.cpp
  nuoffset/volume/kernel/leaf_driver.cpp
  nuoffset/volume/erode.cpp
  nuoffset/volume/dilate.cpp
  nuoffset/volume/compensation_field.cpp
  nuoffset/volume/renormalize.cpp
  nuoffset/volume/samples_off_zero.cpp
  nuoffset/volume/extract.cpp
  nuoffset/volume/simplify_within_bound.cpp
  nuoffset/volume/kernel/feature_voxels.cpp
  nuoffset/volume/kernel/split_beyond_bound.cpp
  nuoffset/volume/kernel/mesh_crossings.cpp
  nuoffset/volume/kernel/place_vertices.cpp
  nuoffset/volume/probe.cpp
  # layers, io
  nuoffset/layers/contour.cpp
  nuoffset/layers/slice_level_set.cpp
  nuoffset/layers/slice_layers.cpp
  nuoffset/layers/layer_sink.cpp
  nuoffset/layers/layer_spool.cpp
  nuoffset/layers/hatch.cpp
  nuoffset/layers/cli_file.cpp
  nuoffset/layers/slc_file.cpp
  nuoffset/layers/svg.cpp
  nuoffset/io/image.cpp
  nuoffset/io/write_png.cpp
  nuoffset/io/write_vdb.cpp
  nuoffset/io/read_vdb.cpp
  # pipeline
  nuoffset/pipeline/memory_estimate.cpp
  nuoffset/pipeline/compensate.cpp
  nuoffset/pipeline/compensate_tiles.cpp
  nuoffset/pipeline/detail/tile_work.cpp
  nuoffset/pipeline/simulate.cpp
  nuoffset/pipeline/evaluate.cpp
  # report, job
  nuoffset/report/metrics.cpp
  nuoffset/report/report.cpp
  nuoffset/report/evaluation_report.cpp
  nuoffset/report/accuracy_map.cpp
  nuoffset/job/job_file.cpp
  nuoffset/job/schedule.cpp
)
target_include_directories(nuoffset PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(nuoffset
  PUBLIC NUOFFSET_VERSION="${PROJECT_VERSION}"
  PRIVATE NUOFFSET_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
target_link_libraries(nuoffset
  PUBLIC OpenVDB::openvdb TBB::tbb nlohmann_json::nlohmann_json
  PRIVATE OpenMeshCore PNG::PNG Threads::Threads PkgConfig::Polyclipping PkgConfig::Lib3mf)
nuoffset_precompile_headers(nuoffset <openvdb/openvdb.h> <nlohmann/json.hpp>)
# The units that include neither header skip it: loading the precompiled header costs more
# than they take to compile. (A unit missing here only pays that; one here that comes to
# include OpenVDB only parses it again.)
set_source_files_properties(
  nuoffset/progress.cpp nuoffset/units.cpp nuoffset/atomic_file.cpp nuoffset/memory.cpp
  nuoffset/weighted_stats.cpp nuoffset/detail/csv.cpp
  nuoffset/mesh/triangle_mesh.cpp nuoffset/mesh/read_mesh.cpp nuoffset/mesh/read_stl.cpp
  nuoffset/mesh/read_ply.cpp nuoffset/mesh/read_obj.cpp nuoffset/mesh/read_off.cpp
  nuoffset/mesh/validate_mesh.cpp nuoffset/mesh/repair_mesh.cpp nuoffset/mesh/simplify_mesh.cpp
  nuoffset/mesh/detail/repair_zero_area.cpp nuoffset/mesh/write_stl.cpp
  nuoffset/mesh/stl_stream.cpp nuoffset/mesh/write_3mf.cpp nuoffset/mesh/primitives.cpp
  nuoffset/mesh/surface_samples.cpp
  nuoffset/shape/cure_shape.cpp nuoffset/shape/galvo_shape.cpp
  nuoffset/shape/calibration_table.cpp nuoffset/shape/sampled_profiles.cpp
  nuoffset/machine/place_on_platform.cpp nuoffset/volume/kernel/column_parity.cpp
  nuoffset/layers/contour.cpp nuoffset/layers/layer_sink.cpp nuoffset/layers/layer_spool.cpp
  nuoffset/layers/hatch.cpp nuoffset/layers/cli_file.cpp nuoffset/layers/slc_file.cpp
  nuoffset/layers/svg.cpp nuoffset/io/image.cpp nuoffset/io/write_png.cpp
  nuoffset/job/schedule.cpp
  PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
# OpenMesh's headers trip GCC 12's -Wmaybe-uninitialized; the warning is not ours.
set_source_files_properties(nuoffset/mesh/read_stl.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)

# service: the offset service (vdb_nuoffset serve) and its client. Its own library, so the
# core library does not link the HTTP and SQLite packages.
add_library(nuoffset_service STATIC
  nuoffset/service/job_store.cpp
  nuoffset/service/durable_files.cpp
  nuoffset/service/token_file.cpp
  nuoffset/service/child_process.cpp
  nuoffset/service/job_queue.cpp
  nuoffset/service/submission.cpp
  nuoffset/service/server.cpp
  nuoffset/service/client.cpp
)
target_link_libraries(nuoffset_service
  PUBLIC nuoffset
  PRIVATE PkgConfig::Httplib SQLite::SQLite3 OpenSSL::Crypto Threads::Threads)
