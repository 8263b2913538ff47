# What a compiler targets, read from its predefined macros: the instruction-set architecture
# (x86_64, or ARM with its version and profile), the float ABI and the floating-point unit.
# The package records this for the build that made it and checks a consumer's compiler
# against it (slowfeatConfig.cmake): names such as CMAKE_SYSTEM_PROCESSOR differ between
# toolchains for the same part ("arm", "cortex-m7"), the instructions do not.
#
#   slowfeat_describe_target(<out-prefix> COMPILER <c++> FLAGS <flags string>)
#     <out-prefix>_ISA       "x86_64" | "arm-v7-M" | ... | "unknown"
#     <out-prefix>_FLOAT_ABI "hard" | "soft" (ARM), "" otherwise
#     <out-prefix>_FP        __ARM_FP bit mask (4 single, 8 double precision; 0 none), ARM only
function(slowfeat_describe_target prefix)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "COMPILER;FLAGS" "")
  separate_arguments(flags UNIX_COMMAND "${arg_FLAGS}")
  execute_process(COMMAND "${arg_COMPILER}" ${flags} -dM -E -x c++ -
                  INPUT_FILE /dev/null OUTPUT_VARIABLE macros ERROR_QUIET RESULT_VARIABLE rc)
  set(isa unknown)
  set(abi "")
  set(fp 0)
  if(rc EQUAL 0)
    if(macros MATCHES "#define __x86_64__ 1")
      set(isa x86_64)
    elseif(macros MATCHES "#define __aarch64__ 1")
      set(isa aarch64)
    elseif(macros MATCHES "#define __ARM_ARCH ([0-9]+)")
      set(version ${CMAKE_MATCH_1})
      set(profile "")
      if(macros MATCHES "#define __ARM_ARCH_PROFILE ([0-9]+)")
        string(ASCII ${CMAKE_MATCH_1} profile)
      endif()
      set(isa "arm-v${version}-${profile}")
      set(abi soft)
      if(macros MATCHES "#define __ARM_PCS_VFP 1")
        set(abi hard)
      endif()
      if(macros MATCHES "#define __ARM_FP ([0-9]+)")
        set(fp ${CMAKE_MATCH_1})
      endif()
    endif()
  endif()
  set(${prefix}_ISA "${isa}" PARENT_SCOPE)
  set(${prefix}_FLOAT_ABI "${abi}" PARENT_SCOPE)
  set(${prefix}_FP "${fp}" PARENT_SCOPE)
endfunction()

# Sets <result> to "" when code built for the package's target runs on the consumer's, else
# to the reason it does not.
function(slowfeat_target_mismatch result pkg_isa pkg_abi pkg_fp isa abi fp)
  set(why "")
  if(NOT isa STREQUAL pkg_isa)
    set(why "this slowfeat package was built for ${pkg_isa}, the project's compiler targets ${isa}")
  elseif(NOT abi STREQUAL pkg_abi)
    set(why "this slowfeat package uses the ${pkg_abi}-float ABI, the project's compiler the ${abi}-float ABI (-mfloat-abi)")
  else()
    math(EXPR missing "${pkg_fp} & ~${fp}")
    if(NOT missing EQUAL 0)
      set(kinds "")
      if(missing GREATER_EQUAL 8)
        set(kinds "double-precision ")
      endif()
      set(why "this slowfeat package uses ${kinds}floating-point instructions (__ARM_FP ${pkg_fp}) that the project's target lacks (__ARM_FP ${fp}; a Cortex-M4's FPU is single precision only): build slowfeat for that processor")
    endif()
  endif()
  set(${result} "${why}" PARENT_SCOPE)
endfunction()
