# Warnings for all project targets, and the "Sanitize" build type (ASan + UBSan).
# -Wno-restrict: GCC 12 reports a false -Wrestrict inside std::string's operator+ at -O2 (GCC bug
# 105329); it fires on ordinary "literal" + std::string code.
set(CRYOATLAS_WARNINGS -Wall -Wextra -Wpedantic -Wno-deprecated-declarations -Wno-restrict)

set(CMAKE_CXX_FLAGS_SANITIZE
    "-O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
    CACHE STRING "Flags for the Sanitize build type" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined" CACHE STRING "" FORCE)
mark_as_advanced(CMAKE_CXX_FLAGS_SANITIZE CMAKE_EXE_LINKER_FLAGS_SANITIZE
                 CMAKE_SHARED_LINKER_FLAGS_SANITIZE)

# cryoatlas_module(NAME SOURCES...) makes the static library cryoatlas_NAME with the alias
# cryoatlas::NAME, the repository root as its public include directory, and the project warnings.
function(cryoatlas_module name)
    add_library(cryoatlas_${name} STATIC ${ARGN})
    add_library(cryoatlas::${name} ALIAS cryoatlas_${name})
    target_include_directories(cryoatlas_${name} PUBLIC ${PROJECT_SOURCE_DIR})
    target_compile_options(cryoatlas_${name} PRIVATE ${CRYOATLAS_WARNINGS})
endfunction()
