# navrl_common: configuration, DDS transport, weights codec, message layouts and the
# small utilities every process uses.

# The named DDS profiles are compiled in (DESIGN.md §10); editing the XML rebuilds this.
file(READ ${NAVRL_DEPLOY_DIR}/dds/local.xml NAVRL_LOCAL_XML)
file(READ ${NAVRL_DEPLOY_DIR}/dds/multihost.xml NAVRL_MULTIHOST_XML)
configure_file(dds/embedded_profiles.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_profiles.cpp
               @ONLY)
file(READ ${NAVRL_DEPLOY_DIR}/presets/fast.yaml NAVRL_PRESET_FAST)
file(READ ${NAVRL_DEPLOY_DIR}/presets/thesis.yaml NAVRL_PRESET_THESIS)
configure_file(config/embedded_presets.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_presets.cpp
               @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${NAVRL_DEPLOY_DIR}/dds/local.xml ${NAVRL_DEPLOY_DIR}/dds/multihost.xml
             ${NAVRL_DEPLOY_DIR}/presets/fast.yaml ${NAVRL_DEPLOY_DIR}/presets/thesis.yaml)

add_library(navrl_common STATIC
    config/fields.cpp
    config/config_io.cpp
    config/config.cpp
    config/resume.cpp
    config/depth_sensor_config.cpp
    dds/topics.cpp
    dds/participant.cpp
    dds/security.cpp
    dds/security_command.cpp
    dds/endpoint.cpp
    ${CMAKE_CURRENT_BINARY_DIR}/embedded_profiles.cpp
    ${CMAKE_CURRENT_BINARY_DIR}/embedded_presets.cpp
    messages/experience_layout.cpp
    messages/weights_codec.cpp
    messages/learner_identity.cpp
    messages/episode_outcome.cpp
    sim/task.cpp
    sim/quadrotor.cpp
    sim/mesh.cpp
    sim/layout.cpp
    sim/scene.cpp
    sim/occupancy.cpp
    sim/solvability.cpp
    sim/ode_world.cpp
    sim/first_order.cpp
    sysid/sysid.cpp
    sysid/sysid_log.cpp
    sim/depth_camera.cpp
    sim/depth_raster.cpp
    sim/depth_sensor.cpp
    nets/vae.cpp
    nets/actor_critic.cpp
    nets/policy.cpp
    nets/policy_inference.cpp
    nets/vae_inference.cpp
    nets/policy_file.cpp
    nets/running_stats.cpp
    nets/net_blob.cpp
    nets/depth_filter.cpp
    nets/vae_loss.cpp
    nets/encoder_inference.cpp
    nets/opencv_encoder.cpp
    nets/avx512_encoder.cpp
    nets/roofline.cpp
    nets/onnx_graph.cpp
    nets/onnx_export.cpp
    plot/plot.cpp
    data/depth_dataset.cpp
    util/hash.cpp
    util/json.cpp
    util/duration.cpp
    util/stop.cpp
    util/subprocess.cpp
    util/sections.cpp
    util/npz.cpp
    util/paths.cpp
    util/cpu_affinity.cpp
    util/heap.cpp
    dds/bench_dds.cpp
    log/experience_log.cpp
    log/log_commands.cpp
    log/recorder.cpp
    log/log_export.cpp
    cli/common_commands.cpp
    cli/app.cpp)
target_include_directories(navrl_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(navrl_common SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(navrl_common
    PUBLIC navrl_system_blas navrl_idl fastrtps fastcdr Eigen3::Eigen CLI11::CLI11 ${TORCH_LIBRARIES} opencv_core
    PRIVATE navrl_warnings SQLite::SQLite3 yaml-cpp OpenSSL::Crypto ZLIB::ZLIB Threads::Threads PkgConfig::ODE
            embree opencv_imgproc opencv_imgcodecs opencv_dnn Ceres::ceres ${HDF5_LIBRARIES})
