# Precompiled headers for the targets with many OpenVDB units. OpenVDB's core header costs
# every unit that includes it (through volume/level_set.h) seconds of parsing, CLI11 and
# GoogleTest a few more; a target parses them once. Off with -DNUOFFSET_PCH=OFF (and in the
# fuzz build, which has no OpenVDB units). Precompiling changes no generated code: the
# byte comparison (tools/scripts/compare_outputs.sh) holds across it.
option(NUOFFSET_PCH "Precompile OpenVDB's, CLI11's and GoogleTest's headers" ON)

# A precompiled header GCC cannot use (a definition or flag it was built with differs) is
# only a warning, and the unit silently parses everything again: make it an error.
set(NUOFFSET_PCH_CHECK $<$<CXX_COMPILER_ID:GNU>:-Werror=invalid-pch>)

# nuoffset_precompile_headers(TARGET HEADER...): TARGET's units get HEADER... first.
function(nuoffset_precompile_headers target)
  if(NUOFFSET_PCH)
    target_precompile_headers(${target} PRIVATE ${ARGN})
    target_compile_options(${target} PRIVATE ${NUOFFSET_PCH_CHECK})
  endif()
endfunction()

# nuoffset_reuse_precompiled_headers(TARGET FROM): TARGET's units use FROM's header (the
# same flags; definitions may differ only where FROM has none and the headers read none).
function(nuoffset_reuse_precompiled_headers target from)
  if(NUOFFSET_PCH)
    target_precompile_headers(${target} REUSE_FROM ${from})
    target_compile_options(${target} PRIVATE ${NUOFFSET_PCH_CHECK})
  endif()
endfunction()
