# CMake hook for the `osqp` feature (see scripts/fetch_qdldl.sh): if the QDLDL sources were
# fetched into target/qdldl-src, make OSQP's FetchContent use them instead of cloning.
# Loaded as CMAKE_TOOLCHAIN_FILE through .cargo/config.toml; it sets nothing else.
set(_qdldl_dir "${CMAKE_CURRENT_LIST_DIR}/../target/qdldl-src/c/qdldl")
if(EXISTS "${_qdldl_dir}/CMakeLists.txt")
  set(FETCHCONTENT_SOURCE_DIR_QDLDL "${_qdldl_dir}" CACHE PATH "QDLDL sources (offline)")
endif()
