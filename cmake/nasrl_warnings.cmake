# Strict warnings for everything this repository compiles itself (tests, examples, benchmarks).
function(nasrl_strict_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  # GCC 12 reports a false "iteration ... invokes undefined behavior" inside Eigen's GEMV
  # kernels once they are inlined into our code; the loop bound it reasons about is unreachable.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wno-aggressive-loop-optimizations)
  endif()
endfunction()

function(nasrl_native target)
  if(NASRL_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
    # With AVX-512 enabled, GCC 12 warns about uninitialised lanes inside its own
    # avx512fintrin.h when Eigen's packet code is inlined (a known false positive).
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      target_compile_options(${target} PRIVATE -Wno-uninitialized -Wno-maybe-uninitialized)
    endif()
  endif()
endfunction()
