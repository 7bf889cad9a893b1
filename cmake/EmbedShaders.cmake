# Embeds GLSL files into the binary at build time: no shader is looked up on disk at run time.
# bodhi_embed_shaders(TARGET tgt NAMESPACE ns SOURCES a.glsl b.glsl ...) adds a generated .cpp to tgt
# that defines `std::string_view ns::shaderSource(std::string_view fileName)`.
set(_BODHI_EMBED_SCRIPT "${CMAKE_CURRENT_LIST_DIR}/EmbedShadersRun.cmake")

function(bodhi_embed_shaders)
  cmake_parse_arguments(ARG "" "TARGET;NAMESPACE" "SOURCES" ${ARGN})
  set(out "${CMAKE_CURRENT_BINARY_DIR}/${ARG_TARGET}_shaders.cpp")
  set(abs)
  foreach(s ${ARG_SOURCES})
    get_filename_component(a "${s}" ABSOLUTE)
    list(APPEND abs "${a}")
  endforeach()
  # The file list travels in a file: a separator on the command line would meet the shell.
  set(listFile "${CMAKE_CURRENT_BINARY_DIR}/${ARG_TARGET}_shaders.list")
  file(WRITE "${listFile}" "${abs}")
  add_custom_command(OUTPUT "${out}"
    COMMAND ${CMAKE_COMMAND} "-DOUT=${out}" "-DNS=${ARG_NAMESPACE}" "-DLIST=${listFile}"
            -P "${_BODHI_EMBED_SCRIPT}"
    DEPENDS ${abs} "${_BODHI_EMBED_SCRIPT}"
    COMMENT "Embedding shaders into ${ARG_TARGET}")
  target_sources(${ARG_TARGET} PRIVATE "${out}")
endfunction()
