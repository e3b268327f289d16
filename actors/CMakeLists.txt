# navrl_actors: env pool, actor process, dataset generator, evaluator (DESIGN.md §2).
add_library(navrl_actors STATIC
    actor_endpoints.cpp
    commands.cpp)
target_include_directories(navrl_actors PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(navrl_actors PUBLIC navrl_common PRIVATE navrl_warnings)
