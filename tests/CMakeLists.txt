find_package(GTest REQUIRED)
include(GoogleTest)

add_library(nuoffset_test_helpers STATIC helpers/oracle.cpp helpers/mesh_checks.cpp)
target_include_directories(nuoffset_test_helpers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(nuoffset_test_helpers PUBLIC nuoffset GTest::gtest)
# The folders as the helpers' own definitions, not the target's: the test executables
# reuse the target's precompiled header, which GCC takes only where every definition it
# was built with is defined alike.
set_source_files_properties(helpers/oracle.cpp helpers/mesh_checks.cpp PROPERTIES
  COMPILE_DEFINITIONS "NUOFFSET_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\";NUOFFSET_TEST_SCRATCH=\"${CMAKE_BINARY_DIR}/test_scratch\"")
nuoffset_precompile_headers(nuoffset_test_helpers <openvdb/openvdb.h> <gtest/gtest.h>)

# One executable per source folder, mirroring src/.
function(nuoffset_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE nuoffset_test_helpers GTest::gtest GTest::gtest_main)
  nuoffset_reuse_precompiled_headers(${name} nuoffset_test_helpers)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

nuoffset_test(test_volume volume/test_erode_oracle.cpp volume/test_dilate_oracle.cpp
  volume/test_voxelize.cpp volume/test_cover_balls.cpp volume/test_erode_brute.cpp
  volume/test_probe.cpp volume/test_extract.cpp volume/test_split_beyond_bound.cpp
  volume/test_feature_voxels.cpp volume/test_samples_off_zero.cpp)
nuoffset_test(test_shape shape/test_galvo_shape.cpp shape/test_calibration_table.cpp
  shape/test_sampled_profiles.cpp)
nuoffset_test(test_machine machine/test_machine_profile.cpp)
target_link_libraries(test_machine PRIVATE nlohmann_json::nlohmann_json)
nuoffset_test(test_mesh mesh/test_mesh_io.cpp mesh/test_primitives.cpp mesh/test_repair_mesh.cpp
              mesh/test_simplify_mesh.cpp mesh/test_stl_stream.cpp
              mesh/test_write_3mf.cpp)
nuoffset_test(test_pipeline pipeline/test_compensate.cpp pipeline/test_evaluate.cpp
  pipeline/test_cure_models.cpp pipeline/test_compensate_tiles.cpp)
nuoffset_test(test_cli cli/test_cli.cpp cli/test_cli_simulate.cpp cli/test_cli_robust.cpp
  cli/test_cli_job.cpp cli/test_cli_layers.cpp cli/test_cli_3mf.cpp cli/test_cli_tiles.cpp
  cli/test_cli_mpi.cpp)
target_link_libraries(test_cli PRIVATE nlohmann_json::nlohmann_json PNG::PNG)
target_compile_definitions(test_cli PRIVATE NUOFFSET_CLI="$<TARGET_FILE:vdb_nuoffset>"
  NUOFFSET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_cli vdb_nuoffset)
if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
  target_compile_definitions(test_cli PRIVATE NUOFFSET_MPIRUN="${MPIEXEC_EXECUTABLE}")
endif()
nuoffset_test(test_layers layers/test_slice.cpp layers/test_slc_file.cpp layers/test_hatch.cpp
  layers/test_layer_sink.cpp)
nuoffset_test(test_job job/test_job_file.cpp)

# Issue 15's stress test, a sample of it (the benchmark runs the whole matrix): one run per
# shared part, toolpath and predicted part, each written only if valid; skipped (77) when
# ../shared/models is absent.
if(TARGET bench_mesh_validity)
  add_test(NAME pipeline.mesh_validity_sample
    COMMAND bench_mesh_validity --sample --models ${PROJECT_SOURCE_DIR}/../shared/models/parts)
  # COST: the longest test (seconds, 0adfe41), started first on a run with no cost data.
  set_tests_properties(pipeline.mesh_validity_sample PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77
    COST 210)
  # The default mesher (sharp features, the bound a tenth of a voxel) on the part whose
  # merged cells crossed: refused twice in 8 runs while one split of crossing cells was all
  # there was (a split made a new crossing next to the old one).
  add_test(NAME pipeline.mesh_validity_bounded_screw
    COMMAND bench_mesh_validity --parts prusa_M3x10_screw --voxels 0.004 --sharp-features
            --max-deviation 0.1 --no-predicted --models ${PROJECT_SOURCE_DIR}/../shared/models/parts)
  set_tests_properties(pipeline.mesh_validity_bounded_screw PROPERTIES TIMEOUT 600
    SKIP_RETURN_CODE 77 COST 30)
  # The same mesher on the parts it refused in the long stress at 0.005 in (2026-12-24), but
  # the Menger sponge (40 s a run): fandisk at the -x edge at 30 degrees (a crossing pair at
  # the mesher's own points, undone by the quad's other diagonal) and the calibration cube at
  # the centre (zero-area caps on slivers along concave edges).
  add_test(NAME pipeline.mesh_validity_bounded_fandisk_xyz
    COMMAND bench_mesh_validity --parts fandisk,xyz_calibration_cube_20mm --voxels 0.005
            --sharp-features --max-deviation 0.1 --no-predicted
            --models ${PROJECT_SOURCE_DIR}/../shared/models/parts)
  set_tests_properties(pipeline.mesh_validity_bounded_fandisk_xyz PROPERTIES TIMEOUT 600
    SKIP_RETURN_CODE 77 COST 80)
  # The tray bottom, a wall thinner than the voxels at 0.006 in, all 8 placements with its
  # predicted parts: at the -x edge, 0 degrees, the predicted part was refused (sheets a float
  # apart on the wall's middle plane: zero-area needles and crossing pairs the repair could
  # not remove) until the mesher's samples were kept off the zero (SamplesOffZero).
  add_test(NAME pipeline.mesh_validity_thin_tray
    COMMAND bench_mesh_validity --parts tray_bottom_1002 --voxels 0.006
            --models ${PROJECT_SOURCE_DIR}/../shared/models/parts)
  set_tests_properties(pipeline.mesh_validity_thin_tray PROPERTIES TIMEOUT 600
    SKIP_RETURN_CODE 77 COST 45)
endif()

# The house check (tools/scripts/check_architecture.py) on the tree and on planted violations.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME tools.check_architecture
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_check_architecture.py
          ${PROJECT_SOURCE_DIR})

# The offset service: unit tests of its pieces, then a real server driven over HTTP by
# Debian's Python (urllib; selenium for the browser test): API, faults, load, browser.
nuoffset_test(test_service service/test_job_store.cpp service/test_durable_files.cpp)
target_link_libraries(test_service PRIVATE nuoffset_service)
find_program(NUOFFSET_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT NUOFFSET_DEBIAN_PYTHON3)
  set(NUOFFSET_DEBIAN_PYTHON3 ${Python3_EXECUTABLE})
endif()
foreach(suite api faults load browser)
  add_test(NAME service.${suite}
    COMMAND ${NUOFFSET_DEBIAN_PYTHON3} -u ${CMAKE_CURRENT_SOURCE_DIR}/service/test_${suite}.py -v
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/service)
  set_tests_properties(service.${suite} PROPERTIES TIMEOUT 900
    ENVIRONMENT "NUOFFSET_CLI=$<TARGET_FILE:vdb_nuoffset>;NUOFFSET_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
# The load test runs its jobs two at a time on both cores; keep it apart from the rest.
set_tests_properties(service.load PROPERTIES RUN_SERIAL TRUE)

# The longest tests' costs, for a first run's schedule (after the discovered tests).
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/ctest_costs.cmake)
