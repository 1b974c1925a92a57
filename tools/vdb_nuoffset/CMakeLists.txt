add_executable(vdb_nuoffset main.cpp cli_common.cpp cmd_compensate.cpp cmd_simulate.cpp
  cmd_evaluate.cpp cmd_slice.cpp cmd_make_demo.cpp cmd_make_table.cpp cmd_job.cpp
  layer_output.cpp part_run.cpp cmd_serve.cpp cmd_submit.cpp)
target_link_libraries(vdb_nuoffset PRIVATE nuoffset_service nuoffset CLI11::CLI11 TBB::tbb nlohmann_json::nlohmann_json)
# The CLI lives at build/vdb_nuoffset.
set_target_properties(vdb_nuoffset PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
