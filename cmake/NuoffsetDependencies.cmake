# Every dependency comes from a Debian package (see tools/scripts/setup.sh).
find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
# Debian ships FindOpenVDB.cmake (and FindBlosc etc.) in the OpenVDB cmake folder.
list(APPEND CMAKE_MODULE_PATH "/usr/lib/x86_64-linux-gnu/cmake/OpenVDB" "/usr/lib/cmake/OpenVDB")
find_package(OpenVDB REQUIRED COMPONENTS openvdb)
find_package(OpenMesh REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PNG REQUIRED)
# Clipper (libpolyclipping-dev): 2D clipping and offsets of layer sections (hatching).
find_package(PkgConfig REQUIRED)
pkg_check_modules(Polyclipping REQUIRED IMPORTED_TARGET polyclipping)
# lib3mf (lib3mf-dev, 1.8): 3MF toolpath meshes with their unit and metadata.
pkg_check_modules(Lib3mf REQUIRED IMPORTED_TARGET lib3MF)
# The service (vdb_nuoffset serve): cpp-httplib (libcpp-httplib-dev, with OpenSSL), its store
# on SQLite (libsqlite3-dev), SHA-256 checksums of results from OpenSSL's libcrypto.
pkg_check_modules(Httplib REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
