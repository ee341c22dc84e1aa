# The message set of the whole tool chain (LCM package civnav). Generated C++ headers land in
# <build>/lcmtypes/include/civnav/<type>.hpp and are installed to include/civnav/.
file(GLOB CIVNAV_LCM_FILES ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
civnav_lcm_generate(TARGET civnav_lcmtypes FILES ${CIVNAV_LCM_FILES} JAVA_JAR civnav_lcmtypes_jar)
add_library(civnav::lcmtypes ALIAS civnav_lcmtypes)
set_target_properties(civnav_lcmtypes PROPERTIES EXPORT_NAME lcmtypes)
target_include_directories(civnav_lcmtypes INTERFACE $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
install(TARGETS civnav_lcmtypes EXPORT civnavTargets)
install(DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CIVNAV_LCM_FILES} DESTINATION ${CMAKE_INSTALL_DATADIR}/civnav/lcmtypes)
if(TARGET civnav_lcmtypes_jar)
  get_property(jar TARGET civnav_lcmtypes_jar PROPERTY JAR_FILE)
  install(FILES ${jar} DESTINATION ${CMAKE_INSTALL_DATADIR}/java)
endif()

# The jar holds every type, for lcm-spy and the other Java tools.
if(TARGET civnav_lcmtypes_jar AND CIVNAV_BUILD_TESTS)
  add_test(NAME lcmtypes.JarHoldsEveryType
    COMMAND ${CMAKE_COMMAND} -DJAR_TOOL=${Java_JAR_EXECUTABLE} -DJAR=${jar}
            "-DLCM_FILES=${CIVNAV_LCM_FILES}" -P ${PROJECT_SOURCE_DIR}/cmake/civnavCheckJar.cmake)
endif()
