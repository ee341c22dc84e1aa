# Compiles the Java sources lcm-gen wrote in SRC against CLASSPATH and packs them into JAR.
file(GLOB_RECURSE sources ${SRC}/*.java)
execute_process(COMMAND ${JAVAC} -nowarn -source 8 -target 8 -cp ${CLASSPATH} -d ${CLASSES} ${sources}
  RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  execute_process(COMMAND ${JAVAC} -nowarn -cp ${CLASSPATH} -d ${CLASSES} ${sources} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "javac failed: ${err}")
  endif()
endif()
execute_process(COMMAND ${JAR_TOOL} cf ${JAR} -C ${CLASSES} . RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "jar failed")
endif()
