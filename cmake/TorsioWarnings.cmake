# Strict warnings, per target (STYLE.md): never as global flags.
function(torsio_strict target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wstrict-prototypes -Wmissing-prototypes)
  if(TORSIO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
