# GoogleTest unit tests mirror the source tree; integration tests start real processes.
include(GoogleTest)

add_executable(navrl_common_tests
    common/config/config_test.cpp
    common/messages/idl_roundtrip_test.cpp
    common/messages/weights_codec_test.cpp
    common/messages/experience_layout_test.cpp
    common/messages/episode_outcome_test.cpp
    common/dds/topics_test.cpp
    common/dds/endpoint_test.cpp
    common/sim/task_test.cpp
    common/sim/quadrotor_test.cpp
    common/sim/mesh_test.cpp
    common/sim/layout_test.cpp
    common/sim/solvability_test.cpp
    common/sim/depth_camera_test.cpp
    common/sim/depth_sensor_test.cpp
    common/sysid/sysid_test.cpp
    common/nets/vae_test.cpp
    common/nets/depth_filter_test.cpp
    common/nets/vae_loss_test.cpp
    common/nets/encoder_inference_test.cpp
    common/nets/running_stats_test.cpp
    common/util/sections_test.cpp
    common/util/json_test.cpp
    common/util/npz_test.cpp
    common/nets/onnx_graph_test.cpp
    common/log/experience_log_test.cpp
    common/data/depth_dataset_test.cpp)
target_link_libraries(navrl_common_tests PRIVATE navrl_common navrl_warnings GTest::gtest_main
                      SQLite::SQLite3 ${HDF5_LIBRARIES} opencv_dnn)
target_include_directories(navrl_common_tests SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(navrl_common_tests PRIVATE NAVRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(navrl_actors_tests actors/env_test.cpp actors/eval_test.cpp
    actors/learner_follower_test.cpp actors/export_test.cpp)
target_link_libraries(navrl_actors_tests PRIVATE navrl_actors navrl_warnings GTest::gtest_main)
target_compile_definitions(navrl_actors_tests PRIVATE NAVRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(navrl_actors_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
gtest_discover_tests(navrl_common_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

add_executable(navrl_learner_tests learner/vae_trainer_test.cpp learner/encoder_rendered_test.cpp
    learner/ppo_test.cpp learner/experience_test.cpp learner/depth_reservoir_test.cpp
    learner/checkpoint_test.cpp learner/iteration_assembler_test.cpp learner/run_progress_test.cpp
    learner/training_state_test.cpp learner/metrics_test.cpp
    learner/seeds_report_test.cpp)
target_link_libraries(navrl_learner_tests PRIVATE navrl_learner navrl_actors navrl_warnings
                      GTest::gtest_main)
target_include_directories(navrl_learner_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(navrl_learner_tests PRIVATE NAVRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(navrl_learner_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The actor side of the two-process transport test.
add_executable(navrl_test_actor_peer integration/actor_peer_main.cpp)
target_link_libraries(navrl_test_actor_peer PRIVATE navrl_actors navrl_warnings)

add_executable(navrl_integration_tests integration/dds_two_process_test.cpp)
target_link_libraries(navrl_integration_tests PRIVATE navrl_learner navrl_warnings GTest::gtest_main)
target_compile_definitions(navrl_integration_tests PRIVATE
    NAVRL_TEST_ACTOR_PEER="$<TARGET_FILE:navrl_test_actor_peer>")
add_dependencies(navrl_integration_tests navrl_test_actor_peer)
gtest_discover_tests(navrl_integration_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Training with real learner/actor/train processes (the navrl binary).
add_executable(navrl_training_tests integration/training_test.cpp
    integration/record_replay_test.cpp)
target_link_libraries(navrl_training_tests PRIVATE navrl_actors navrl_warnings GTest::gtest_main
                      SQLite::SQLite3)
target_compile_definitions(navrl_training_tests PRIVATE NAVRL_BINARY="$<TARGET_FILE:navrl>"
                           NAVRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(navrl_training_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(navrl_training_tests navrl)
gtest_discover_tests(navrl_training_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 400)

# DDS Security: certificates, permissions and secured runs with real processes.
add_executable(navrl_security_tests security/security_test.cpp)
target_link_libraries(navrl_security_tests PRIVATE navrl_common navrl_warnings GTest::gtest_main)
target_include_directories(navrl_security_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(navrl_security_tests PRIVATE NAVRL_BINARY="$<TARGET_FILE:navrl>")
add_dependencies(navrl_security_tests navrl)
gtest_discover_tests(navrl_security_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Learner, discovery server and actors on "hosts" made of network namespaces (needs root;
# the tests skip themselves otherwise). RUN_SERIAL: the faults are timed, and each test
# already runs five processes.
add_executable(navrl_multihost_tests multihost/multihost_test.cpp)
target_link_libraries(navrl_multihost_tests PRIVATE navrl_common navrl_warnings GTest::gtest_main)
target_include_directories(navrl_multihost_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(navrl_multihost_tests PRIVATE NAVRL_BINARY="$<TARGET_FILE:navrl>"
                           NAVRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(navrl_multihost_tests navrl)
gtest_discover_tests(navrl_multihost_tests DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# The navrl binary as a user runs it: --help of every subcommand, exit codes, bench dds.
add_test(NAME cli_smoke
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_smoke_test.sh $<TARGET_FILE:navrl>
                 ${PROJECT_SOURCE_DIR})
# ~2 min alone; several times that beside the multi-process tests of a parallel ctest.
set_tests_properties(cli_smoke PROPERTIES TIMEOUT 900)

# docker/compose.yaml, deploy/k8s/ and the Dockerfile: structure, ports, images, the
# configs and wrapper commands accepted by this navrl (no Docker engine or cluster needed).
add_test(NAME deploy_files
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/deploy/check_deploy_files.py
                 $<TARGET_FILE:navrl>)
set_tests_properties(deploy_files PROPERTIES TIMEOUT 120)

# Tests that need Debian's Python packages (python3-torch, -onnx, -opencv, -numpy) run
# Debian's interpreter, not whichever python3 comes first on PATH (e.g. a pyenv shim).
# Override with -DNAVRL_PYTHON3=...
set(NAVRL_PYTHON3 /usr/bin/python3 CACHE FILEPATH
    "Python with the Debian packages of install-deps.sh")

# navrl export: ONNX checker, model.yaml, samples.npz, the deployment example (deploy/example).
add_test(NAME onnx_export
         COMMAND ${NAVRL_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/deploy/check_onnx_export.py
                 $<TARGET_FILE:navrl> ${PROJECT_SOURCE_DIR})
set_tests_properties(onnx_export PROPERTIES TIMEOUT 300)

# Interoperability: a Cyclone DDS peer built from idl/ (tests/interop) and the Python package
# of deploy/python (tests/python).
add_subdirectory(interop)
add_subdirectory(python)
