# navrl_learner: PPO, normalizers, VAE trainer, curriculum, checkpoints, metrics, learner
# process (DESIGN.md §2).
add_library(navrl_learner STATIC
    learner_endpoints.cpp
    vae_trainer.cpp
    vae_train_command.cpp
    bench_nets.cpp
    bench_e2e.cpp
    ppo.cpp
    experience.cpp
    episode_stats.cpp
    metrics.cpp
    actor_registry.cpp
    checkpoint.cpp
    depth_reservoir.cpp
    iteration_assembler.cpp
    iteration_report.cpp
    run_progress.cpp
    vae_finetune.cpp
    training_state.cpp
    experience_intake.cpp
    validation.cpp
    learner.cpp
    learner_command.cpp
    log_feed.cpp
    train_command.cpp
    seeds_report.cpp
    commands.cpp)
target_include_directories(navrl_learner PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(navrl_learner PUBLIC navrl_common PRIVATE navrl_warnings)
