# LCM support for CMake. Debian's LCM 1.3.1 ships a pkg-config file but no CMake helpers, so this
# module provides:
#   LCM::lcm                 an imported target for liblcm (with the glib it needs);
#   LCM_GEN_EXECUTABLE       the lcm-gen program (only needed to generate types);
#   civnav_lcm_generate(TARGET <t> FILES <a.lcm>... [JAVA_JAR <jar-target>])
#     generates C++ headers at build time into <binary dir>/include/<package>/, hardens their
#     decoders (see civnavLcmGuard.cmake) and defines the INTERFACE library <t> that carries them;
#     with JAVA_JAR, also a jar of the types for LCM's Java tools when a JDK and lcm.jar are found.
# It is installed beside civnavConfig.cmake so that find_package(civnav) recreates LCM::lcm.
include_guard(GLOBAL)

if(NOT TARGET LCM::lcm)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(CIVNAV_GLIB REQUIRED IMPORTED_TARGET glib-2.0 gthread-2.0)
  find_path(LCM_INCLUDE_DIR lcm/lcm-cpp.hpp)
  find_library(LCM_LIBRARY lcm)
  if(NOT LCM_INCLUDE_DIR OR NOT LCM_LIBRARY)
    message(FATAL_ERROR "LCM not found (Debian: apt-get install liblcm-dev libglib2.0-dev)")
  endif()
  add_library(LCM::lcm UNKNOWN IMPORTED)
  set_target_properties(LCM::lcm PROPERTIES
    IMPORTED_LOCATION "${LCM_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${LCM_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES PkgConfig::CIVNAV_GLIB)
endif()

set(CIVNAV_LCM_GUARD_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/civnavLcmGuard.cmake)

function(civnav_lcm_generate)
  cmake_parse_arguments(A "" "TARGET;JAVA_JAR" "FILES" ${ARGN})
  find_program(LCM_GEN_EXECUTABLE lcm-gen REQUIRED)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/include)
  set(headers)
  foreach(f ${A_FILES})
    get_filename_component(abs ${f} ABSOLUTE)
    file(STRINGS ${abs} pkgline REGEX "^package[ \t]+[A-Za-z0-9_]+")
    string(REGEX REPLACE "^package[ \t]+([A-Za-z0-9_]+).*" "\\1" pkg "${pkgline}")
    get_filename_component(stem ${f} NAME_WE)
    set(h ${out}/${pkg}/${stem}.hpp)
    add_custom_command(OUTPUT ${h}
      COMMAND ${LCM_GEN_EXECUTABLE} --cpp --cpp-hpath ${out} ${abs}
      COMMAND ${CMAKE_COMMAND} -DHEADER=${h} -P ${CIVNAV_LCM_GUARD_SCRIPT}
      DEPENDS ${abs} ${CIVNAV_LCM_GUARD_SCRIPT}
      COMMENT "lcm-gen ${stem}.lcm (hardened decoder)" VERBATIM)
    list(APPEND headers ${h})
  endforeach()
  add_custom_target(${A_TARGET}_gen DEPENDS ${headers})
  add_library(${A_TARGET} INTERFACE)
  add_dependencies(${A_TARGET} ${A_TARGET}_gen)
  # SYSTEM: lcm-gen's code draws -Wpedantic warnings that are not ours to fix.
  target_include_directories(${A_TARGET} SYSTEM INTERFACE $<BUILD_INTERFACE:${out}>)
  target_link_libraries(${A_TARGET} INTERFACE LCM::lcm)
  set_property(TARGET ${A_TARGET} PROPERTY CIVNAV_LCM_HEADER_DIR ${out})

  if(A_JAVA_JAR)
    find_package(Java COMPONENTS Development QUIET)
    find_file(LCM_JAR lcm.jar PATHS /usr/share/java /usr/local/share/java)
    if(Java_FOUND AND LCM_JAR)
      set(jsrc ${CMAKE_CURRENT_BINARY_DIR}/java)
      set(jclasses ${CMAKE_CURRENT_BINARY_DIR}/java-classes)
      set(jar ${CMAKE_CURRENT_BINARY_DIR}/${A_JAVA_JAR}.jar)
      set(abs_files)
      foreach(f ${A_FILES})
        get_filename_component(abs ${f} ABSOLUTE)
        list(APPEND abs_files ${abs})
      endforeach()
      add_custom_command(OUTPUT ${jar}
        COMMAND ${CMAKE_COMMAND} -E rm -rf ${jsrc} ${jclasses}
        COMMAND ${CMAKE_COMMAND} -E make_directory ${jsrc} ${jclasses}
        COMMAND ${LCM_GEN_EXECUTABLE} --java --jpath ${jsrc} ${abs_files}
        COMMAND ${CMAKE_COMMAND} -DSRC=${jsrc} -DCLASSES=${jclasses} -DJAR=${jar}
                -DJAVAC=${Java_JAVAC_EXECUTABLE} -DJAR_TOOL=${Java_JAR_EXECUTABLE} -DCLASSPATH=${LCM_JAR}
                -P ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/civnavJavaJar.cmake
        DEPENDS ${abs_files}
        COMMENT "lcm-gen --java -> ${A_JAVA_JAR}.jar" VERBATIM)
      add_custom_target(${A_JAVA_JAR} ALL DEPENDS ${jar})
      set_property(TARGET ${A_JAVA_JAR} PROPERTY JAR_FILE ${jar})
    else()
      message(STATUS "civnav: no JDK or lcm.jar, the Java types jar is not built")
    endif()
  endif()
endfunction()
