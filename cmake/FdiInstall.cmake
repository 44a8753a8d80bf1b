# Install the host (library, headers, `fdi`, plugins) and export the CMake package `fdi`, so an
# out-of-tree plugin builds with find_package(fdi) and fdi_add_plugin.
include(CMakePackageConfigHelpers)

install(TARGETS fdi_core fdi fdi_abi EXPORT fdiTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS fdi_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY framework/include/fdi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

set(FDI_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/fdi)
install(EXPORT fdiTargets NAMESPACE fdi:: DESTINATION ${FDI_CMAKE_DIR})
configure_package_config_file(cmake/fdiConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/fdiConfig.cmake
                              INSTALL_DESTINATION ${FDI_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/fdiConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/fdiConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/fdiConfigVersion.cmake cmake/FdiPlugin.cmake
              cmake/FdiTesting.cmake
        DESTINATION ${FDI_CMAKE_DIR})

# A pkg-config file beside the CMake package, relocatable: its prefix is found from its own folder.
file(RELATIVE_PATH FDI_PC_TO_PREFIX "/prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/prefix")
string(REGEX REPLACE "/$" "" FDI_PC_TO_PREFIX "${FDI_PC_TO_PREFIX}")
configure_file(cmake/fdi.pc.in ${CMAKE_CURRENT_BINARY_DIR}/fdi.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/fdi.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
