# Cyclone DDS interoperability: a Cyclone DDS (C) peer built with idlc from idl/ as shipped
# reads and writes the topics of a real `navrl train` (interop_test.sh, idl/README.md).
# Without Cyclone DDS the test cannot run, and a skipped interop test would pass silently:
# configuring fails instead.
find_package(CycloneDDS CONFIG QUIET)
if(NOT CycloneDDS_FOUND)
  message(FATAL_ERROR
          "Cyclone DDS not found: the interop test (tests/interop) needs its C library and "
          "idlc. Run deploy/install-deps.sh (installs cyclonedds-dev and cyclonedds-tools), "
          "or configure with -DNAVRL_BUILD_TESTS=OFF.")
endif()

set(navrl_cyclone_idl_files)
foreach(name IN LISTS NAVRL_IDL_FILES)
  list(APPEND navrl_cyclone_idl_files ${PROJECT_SOURCE_DIR}/idl/${name}.idl)
endforeach()
idlc_generate(TARGET navrl_cyclone_idl FILES ${navrl_cyclone_idl_files})

add_executable(navrl_cyclone_peer cyclone_peer.c)
set_target_properties(navrl_cyclone_peer PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
target_compile_options(navrl_cyclone_peer PRIVATE -Wall -Wextra)
target_link_libraries(navrl_cyclone_peer PRIVATE navrl_cyclone_idl CycloneDDS::ddsc
                      OpenSSL::Crypto ZLIB::ZLIB m)

# A short `navrl train` (one actor) with the peer on its topics over UDP on loopback, in its
# own DDS domain; 10-20 s alone, the timeout allows for a loaded parallel ctest.
set(NAVRL_INTEROP_DOMAIN 61)
add_test(NAME interop_cyclone
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/interop_test.sh $<TARGET_FILE:navrl>
                 $<TARGET_FILE:navrl_cyclone_peer> ${NAVRL_INTEROP_DOMAIN})
set_tests_properties(interop_cyclone PROPERTIES TIMEOUT 240)
