# DDS message types (DESIGN.md §8, idl/README.md), compiled by fastddsgen at build time into
# navrl_idl.
set(NAVRL_IDL_FILES
    experience_chunk
    depth_frame
    weights
    episode_end
    actor_status
    control)
# tests/interop compiles the same files with Cyclone DDS' idlc.
set(NAVRL_IDL_FILES ${NAVRL_IDL_FILES} PARENT_SCOPE)

set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(gen_sources)
foreach(name IN LISTS NAVRL_IDL_FILES)
  set(idl ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl)
  set(outputs ${gen_dir}/${name}.cxx ${gen_dir}/${name}.h
              ${gen_dir}/${name}PubSubTypes.cxx ${gen_dir}/${name}PubSubTypes.h)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
    COMMAND ${NAVRL_FASTDDSGEN} -replace -d ${gen_dir} ${idl}
    DEPENDS ${idl}
    COMMENT "fastddsgen ${name}.idl"
    VERBATIM)
  list(APPEND gen_sources ${gen_dir}/${name}.cxx ${gen_dir}/${name}PubSubTypes.cxx)
endforeach()

add_library(navrl_idl STATIC ${gen_sources})
# Consumers include "experience_chunk.h" etc.; generated code is not ours to warn about.
target_include_directories(navrl_idl SYSTEM PUBLIC ${gen_dir})
target_link_libraries(navrl_idl PUBLIC fastrtps fastcdr)
