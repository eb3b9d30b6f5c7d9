# The libraries behind galvaplan's KKT solver (optimal_control/src/kkt_ldlt.hpp): SuiteSparse's
# LDL and AMD (libsuitesparse-dev) and MUMPS' sequential C interface (libmumps-seq-dev, which
# Debian's Ipopt already links). Used by the build and by the installed package, which needs
# them for the link of the static libraries only.
if(NOT TARGET galvaplan::kkt_libraries)
  find_path(GALVAPLAN_LDL_INCLUDE_DIR ldl.h PATH_SUFFIXES suitesparse REQUIRED)
  find_library(GALVAPLAN_LDL_LIBRARY ldl REQUIRED)
  find_library(GALVAPLAN_AMD_LIBRARY amd REQUIRED)
  find_path(GALVAPLAN_DMUMPS_INCLUDE_DIR dmumps_c.h REQUIRED)
  find_library(GALVAPLAN_DMUMPS_LIBRARY dmumps_seq REQUIRED)
  add_library(galvaplan::kkt_libraries INTERFACE IMPORTED)
  set_target_properties(galvaplan::kkt_libraries PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${GALVAPLAN_LDL_INCLUDE_DIR};${GALVAPLAN_DMUMPS_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES
      "${GALVAPLAN_LDL_LIBRARY};${GALVAPLAN_AMD_LIBRARY};${GALVAPLAN_DMUMPS_LIBRARY}")
endif()
