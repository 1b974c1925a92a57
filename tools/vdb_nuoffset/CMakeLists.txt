add_executable(vdb_nuoffset main.cpp cli_common.cpp cmd_compensate.cpp cmd_simulate.cpp
  cmd_evaluate.cpp cmd_slice.cpp cmd_make_demo.cpp cmd_make_table.cpp cmd_job.cpp
  layer_output.cpp part_run.cpp cmd_serve.cpp cmd_submit.cpp)
target_link_libraries(vdb_nuoffset PRIVATE nuoffset_service nuoffset CLI11::CLI11 TBB::tbb nlohmann_json::nlohmann_json)
nuoffset_precompile_headers(vdb_nuoffset <openvdb/openvdb.h> <CLI/CLI.hpp> <nlohmann/json.hpp>)
# The CLI lives at build/vdb_nuoffset.
set_target_properties(vdb_nuoffset PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# MPI for `mpirun ... job` (optional: on when the top level found it).
target_sources(vdb_nuoffset PRIVATE job_ranks.cpp)
set_source_files_properties(job_ranks.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)  # no OpenVDB
if(MPI_CXX_FOUND)
  target_compile_definitions(vdb_nuoffset PRIVATE NUOFFSET_WITH_MPI)
  target_link_libraries(vdb_nuoffset PRIVATE MPI::MPI_CXX)
  message(STATUS "vdb_nuoffset: MPI found: mpirun ... job runs across ranks")
else()
  message(STATUS "vdb_nuoffset: MPI not found: job runs in one process")
endif()
