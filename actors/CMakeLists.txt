# navrl_actors: env pool, actor process, dataset generator, evaluator (DESIGN.md §2).
add_library(navrl_actors STATIC
    actor_endpoints.cpp
    learner_follower.cpp
    env.cpp
    env_pool.cpp
    topdown.cpp
    sim_commands.cpp
    dataset_command.cpp
    actor.cpp
    evaluator.cpp
    eval_command.cpp
    check_layout_command.cpp
    sysid_command.cpp
    export_command.cpp
    ceres_planner.cpp
    commands.cpp)
target_include_directories(navrl_actors PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(navrl_actors PUBLIC navrl_common opencv_core PRIVATE navrl_warnings
                      opencv_imgproc opencv_imgcodecs opencv_dnn Ceres::ceres)
